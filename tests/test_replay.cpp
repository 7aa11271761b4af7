// Replay (replay/replay.h): a window of a kicked run re-run from its checkpoint reproduces the kick at the
// same step with every state hash matching and traces its region; a what-if variant from the same
// checkpoint does not kick; a hash that differs from the run's is told apart from a nondeterministic replay.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "engine/scene/scene.h"
#include "io/io_error.h"
#include "replay/replay.h"
#include "run/run_case.h"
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
  const nlohmann::json summary =
      ks::run_case(scene, {.out_dir = run, .case_name = "dam", .threads = 2}).summary;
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
  // The kick's region traced from 50 steps before it: something in it was out of bounds by the kick.
  const nlohmann::json& trace = report["trace"];
  CHECK(fs::exists(folder / "trace.h5"));
  CHECK(trace["steps"][0] == onset - 50);
  CHECK(trace["particles"].get<int>() >= report["event"]["where"]["particle_count"].get<int>());
  REQUIRE(trace["first_out_of_bounds"].is_object());
  CHECK(trace["first_out_of_bounds"]["step"].get<long>() <= onset);
  CHECK(trace["peaks"].contains("node_acceleration"));
  // trace.xdmf: one spatial collection (particles and nodes) per stage of every traced step.
  CHECK(trace["xdmf"] == "trace.xdmf");
  const std::string xdmf = ks_test::read_text(folder / "trace.xdmf");
  std::size_t members = 0;
  for (std::size_t at = xdmf.find("CollectionType=\"Spatial\""); at != std::string::npos;
       at = xdmf.find("CollectionType=\"Spatial\"", at + 1))
    ++members;
  CHECK(members == 4 * (trace["steps"][1].get<std::size_t>() - trace["steps"][0].get<std::size_t>() + 1));
  // replay.log: the replay's lines, with the kick again; its warnings by kind in replay.json.
  CHECK(ks_test::read_text(folder / "replay.log").find("[warning] step " + std::to_string(onset)) !=
        std::string::npos);
  CHECK(report["outputs"]["log"] == "replay.log");
  CHECK(report["warnings"]["by_kind"]["kick_detector.kick"].get<int>() >= 1);

  // The same window replayed again gives the same files, byte for byte (nothing in them is a timestamp).
  auto text = [](const fs::path& file) {
    std::ifstream in(file);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  const std::string series = text(folder / "series.csv"), events = text(folder / "events.jsonl"),
                    written = text(folder / "replay.json"), traced = text(folder / "trace.h5"),
                    index = text(folder / "trace.xdmf");
  ks::replay(request);
  CHECK(text(folder / "series.csv") == series);
  CHECK(text(folder / "events.jsonl") == events);
  CHECK(text(folder / "replay.json") == written);
  CHECK(text(folder / "trace.h5") == traced);
  CHECK(text(folder / "trace.xdmf") == index);

  // What if the step had been the CFL one from the same state on?
  ks::ReplayRequest what_if = request;
  what_if.overrides = {"solver.dt=cfl"};
  const nlohmann::json changed = ks::replay(what_if);
  CHECK(changed["kick_reproduced"] == false);
  CHECK(changed["first_kick"].is_null());
  CHECK(changed["status"] == "completed");
  CHECK_FALSE(changed["hash_check"]["first_mismatch"].is_null());  // it went another way

  // A variant that keeps other particle arrays: FLIP has no affine matrix, which is dropped.
  what_if.overrides = {"solver.transfer=flip"};
  const nlohmann::json flip = ks::replay(what_if);
  CHECK(flip["conformed_arrays"] == nlohmann::json{"affine: dropped"});
  CHECK(flip["verdict"].is_string());
  CHECK_FALSE(flip["probe_differences"].empty());
  CHECK(flip["event_counts"]["run"].contains("kick_detector"));

  // A run whose series says another hash at one step (as if made by another build): two replays agree
  // stage by stage, so the finding blames the run, at that step.
  {
    std::ifstream in(run / "series.csv");
    std::string all(std::istreambuf_iterator<char>(in), {});
    std::string row = std::to_string(onset - 10) + ",";  // the row's start, after the newline before it
    row.insert(row.begin(), '\n');
    const std::size_t at = all.find(row), end = all.find('\n', at + 1);
    REQUIRE(at != std::string::npos);
    all.replace(end - 16, 16, "0123456789abcdef");
    std::ofstream(run / "series.csv") << all;
  }
  const nlohmann::json doctored = ks::replay(request);
  const nlohmann::json& mismatch = doctored["hash_check"]["first_mismatch"];
  REQUIRE(mismatch.is_object());
  CHECK(mismatch["step"] == onset - 10);
  CHECK(mismatch["finding"].get<std::string>().find("two replays agree") == 0);
  CHECK_FALSE(mismatch.contains("diverging_stage"));

  ks::ReplayRequest too_early;
  too_early.run_dir = run, too_early.from = 10, too_early.to = 50;
  CHECK_THROWS_AS(ks::replay(too_early), ks::IoError);  // no checkpoint at or before step 10
  fs::remove_all(run);
}
