// kickscope render (reports/render.h): frame PNGs, the GIF, a picture at each kick and the plots, checked
// as files (signatures and sizes); a kick's step has its frame in frames.h5; bad input is refused.
#include <sys/wait.h>

#include <catch2/catch.hpp>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "engine/scene/scene.h"
#include "image_files.h"
#include "io/frames_hdf5.h"
#include "reports/render.h"
#include "reports/report_error.h"
#include "run/run_case.h"
#include "support.h"

namespace fs = std::filesystem;
using nlohmann::json;

TEST_CASE("render draws every frame, the GIF, each kick with its frame, and the plots, as valid images",
          "[render]") {
  const fs::path run = fs::temp_directory_path() / ks_test::unique_name("kickscope-render-run");
  fs::remove_all(run);
  {
    ks_test::SingleThread one_thread;
    // dt 13 x the stable one: kicks at steps 4 and 5, a blow-up at step 5 (README, labelled runs).
    const ks::Scene scene =
        ks::load_scene(ks_test::case_path("dam_break"),
                       {"solver.dt=0.002", "output.frame_interval=0.004", "output.checkpoint_interval=0"});
    ks::run_case(scene, {.out_dir = run, .case_name = "dam_break", .threads = 1});
  }
  std::vector<std::int64_t> kick_steps;
  {
    std::ifstream in(run / "events.jsonl");
    for (std::string line; std::getline(in, line);)
      if (const json event = json::parse(line); event["level"] == "kick") kick_steps.push_back(event["step"]);
  }
  REQUIRE(kick_steps.size() >= 2);
  const ks::FrameReader reader(run / "frames.h5");
  for (const std::int64_t step : kick_steps)
    CHECK(std::binary_search(reader.steps().begin(), reader.steps().end(), step));
  CHECK(reader.read(reader.steps().front()).fields.count("mass") == 1);

  const ks::RenderOutcome outcome = ks::render_run(run, {true});
  CHECK(outcome.frames == static_cast<int>(reader.steps().size()));
  CHECK(outcome.kick_pictures.size() == kick_steps.size());
  CHECK(outcome.notes.empty());
  // The box is 480 px wide; margins (16 each side), the colour bar's gap, bar and labels (14 + 16 + 78).
  const ks_test::ImageSize frame = ks_test::png_size(run / "render/frames/frame-000000000.png");
  CHECK(frame.width == 16 + 480 + 14 + 16 + 78);
  CHECK(frame.height > 300);
  for (const std::int64_t step : reader.steps()) {
    char name[64];
    std::snprintf(name, sizeof name, "frame-%09lld.png", static_cast<long long>(step));
    CHECK(ks_test::png_size(run / "render/frames" / name) == frame);
  }
  for (const std::string& kick : outcome.kick_pictures)
    CHECK(ks_test::png_size(run / "render" / kick) == frame);
  CHECK(ks_test::gif_size(run / "render/run.gif") == frame);
  CHECK(outcome.plots == std::vector<std::string>{"energy.png", "pressure_depth.png"});
  CHECK(ks_test::png_size(run / "render/energy.png").width > 400);
  CHECK(ks_test::png_size(run / "render/pressure_depth.png").width > 400);
  fs::remove_all(run);
}

TEST_CASE("render refuses a folder without summary.json and a run without frames", "[render]") {
  const fs::path dir = fs::temp_directory_path() / ks_test::unique_name("kickscope-render-bad");
  fs::remove_all(dir);
  fs::create_directories(dir / "empty");
  REQUIRE_THROWS_AS(ks::render_run(dir / "empty", {false}), ks::ReportInputError);
  {
    ks_test::SingleThread one_thread;
    const ks::Scene scene =
        ks::load_scene(ks_test::case_path("dam_break"),
                       {"end_time=0.004", "output.frame_interval=0", "output.checkpoint_interval=0"});
    ks::run_case(scene, {.out_dir = dir / "no_frames", .case_name = "dam_break", .threads = 1});
  }
  REQUIRE_THROWS_WITH(ks::render_run(dir / "no_frames", {false}), Catch::Contains("no frames.h5"));
  // The command: exit code 2, nothing drawn.
  const std::string command = std::string(KICKSCOPE_BINARY) + " render " + (dir / "no_frames").string() +
                              " 2> " + (dir / "console.log").string();
  const int status = std::system(command.c_str());
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 2);
  CHECK_FALSE(fs::exists(dir / "no_frames" / "render"));
  fs::remove_all(dir);
}
