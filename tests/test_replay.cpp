// Replay (replay/replay.h): a window of a kicked run re-run from its checkpoint reproduces the kick at the
// same step with every state hash matching; a what-if variant from the same checkpoint does not kick.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "core/errors.h"
#include "replay/replay.h"
#include "run/run_case.h"
#include "scene/scene.h"
#include "support.h"

namespace fs = std::filesystem;

TEST_CASE(
    "a replay of a kick's window reproduces it bit for bit, and a what-if with the CFL step does not kick",
    "[replay]") {
  const fs::path run = fs::temp_directory_path() / ks_test::unique_name("kickscope-replay-run");
  fs::remove_all(run);
  // dt four times the stable one: the kick at step 1777, checkpoints every 250 steps.
  const ks::Scene scene = ks::load_scene(
      ks_test::case_path("dam_break"),
      {"solver.dt=0.00062", "output.checkpoint_interval=250", "output.frame_interval=0", "end_time=2"});
  const nlohmann::json summary = ks::run_case(scene, {run, "dam", 2, false, {}}).summary;
  REQUIRE(summary["first_kick"].is_object());
  const long onset = summary["first_kick"]["step"];
  int kick_line = -1;
  {
    std::ifstream in(run / "events.jsonl");
    int line = 0;
    for (std::string text; std::getline(in, text); ++line)
      if (kick_line < 0 && nlohmann::json::parse(text)["level"] == "kick") kick_line = line;
  }
  REQUIRE(kick_line >= 0);

  ks::ReplayRequest request;
  request.run_dir = run, request.event = kick_line;
  request.threads = 1;  // the run used two: the replay must not care
  const nlohmann::json report = ks::replay(request);
  CHECK(report["checkpoint"] == "checkpoint-000001500.h5");  // the newest at least 200 steps before
  CHECK(report["hash_check"]["first_mismatch"].is_null());
  CHECK(report["hash_check"]["steps_compared"].get<long>() >= onset - 1500);
  CHECK(report["kick_reproduced"] == true);
  CHECK(report["first_kick"]["step"] == onset);
  const fs::path folder = run / ("replay-event-" + std::to_string(kick_line));
  CHECK(fs::exists(folder / "replay.json"));

  // The same window replayed again gives the same files, byte for byte (nothing in them is a timestamp).
  auto text = [](const fs::path& file) {
    std::ifstream in(file);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  const std::string series = text(folder / "series.csv"), events = text(folder / "events.jsonl"),
                    written = text(folder / "replay.json");
  ks::replay(request);
  CHECK(text(folder / "series.csv") == series);
  CHECK(text(folder / "events.jsonl") == events);
  CHECK(text(folder / "replay.json") == written);

  // What if the step had been the CFL one from the same state on?
  ks::ReplayRequest what_if = request;
  what_if.overrides = {"solver.dt=cfl"};
  const nlohmann::json changed = ks::replay(what_if);
  CHECK(changed["kick_reproduced"] == false);
  CHECK(changed["first_kick"].is_null());
  CHECK(changed["status"] == "completed");
  CHECK_FALSE(changed["hash_check"]["first_mismatch"].is_null());  // it went another way

  ks::ReplayRequest too_early;
  too_early.run_dir = run, too_early.from = 10, too_early.to = 50;
  CHECK_THROWS_AS(ks::replay(too_early), ks::IoError);  // no checkpoint at or before step 10
  fs::remove_all(run);
}
