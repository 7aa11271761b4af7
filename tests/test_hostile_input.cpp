// Hostile but fair input (docs/scenes.md "Limits", docs/cli.md "Exit codes"): every value a user can give
// is either run or refused as bad input naming its JSON path, with exit code 2 and nothing written; none
// crashes, hangs or allocates without bound, and no output path leaves --out.
#include <sys/wait.h>

#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "engine/core/errors.h"
#include "engine/scene/scene.h"
#include "engine/simulation/simulation.h"
#include "io/checkpoint_hdf5.h"
#include "support.h"
#include "sweep/sweep_matrix.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using ks_test::case_path;
using ks_test::shell_quoted;
using ks_test::TemporaryFolder;

struct Outcome {
  int exit_code;
  std::string output;  // stdout and stderr together
};

// `kickscope ARGS` through the shell, its output in a file beside `folder`'s contents.
Outcome kickscope(const fs::path& folder, const std::string& args) {
  const fs::path log = folder / "console.log";
  const std::string command = "timeout 120 " + shell_quoted(KICKSCOPE_BINARY) + " " + args + " > " +
                              shell_quoted(log.string()) + " 2>&1";
  const int status = std::system(command.c_str());
  REQUIRE(WIFEXITED(status));
  return {WEXITSTATUS(status), ks_test::read_text(log)};
}

json dam_break() {
  std::ifstream in(case_path("dam_break"));
  return json::parse(in);
}

fs::path write_json(const fs::path& file, const json& value) {
  std::ofstream(file) << value.dump();
  return file;
}

// The path parse_scene refuses `document` at; "(accepted)" when it takes it.
std::string refused_at(const json& document, const std::vector<std::string>& overrides = {}) {
  try {
    ks::parse_scene(document, overrides, "test");
  } catch (const ks::SceneError& error) {
    return error.path();
  }
  return "(accepted)";
}

// A short run with checkpoints every 20 steps (column_oscillation: 2 x 20 cells), by the binary under
// test, so that its replays and resumes read the checkpoints it writes.
fs::path short_run(const fs::path& dir) {
  const std::string command =
      shell_quoted(KICKSCOPE_BINARY) + " run " + shell_quoted(case_path("column_oscillation")) + " --out " +
      shell_quoted(dir.string()) +
      " --set output.checkpoint_interval=20 --set output.frame_interval=0 --end-time 0.01"
      " --threads 1 > /dev/null 2>&1";
  REQUIRE(std::system(command.c_str()) == 0);
  return dir;
}

}  // namespace

TEST_CASE("an expectation whose name leaves --out is refused, and nothing outside it is cleared",
          "[hostile][check]") {
  TemporaryFolder folder("kickscope-hostile-check");
  fs::create_directories(folder.path / "victim");
  std::ofstream(folder.path / "victim" / "keep") << "keep";
  const json expectation = {{"case", case_path("column_oscillation")},
                            {"set", {{"end_time", 0.002}, {"output.frame_interval", 0}}},
                            {"expect", {{"status", "completed"}}}};
  for (const json& name : {json("../../victim"), json(".."), json("/tmp"), json("a/b"), json("")}) {
    json bad = expectation;
    bad["name"] = name;
    const fs::path file = write_json(folder.path / "bad.json", bad);
    const Outcome outcome =
        kickscope(folder.path, "check " + shell_quoted(file.string()) + " --out " +
                                   shell_quoted((folder.path / "check" / "out").string()));
    INFO(name << ": " << outcome.output);
    CHECK(outcome.exit_code == 2);
    CHECK_THAT(outcome.output, Catch::Contains("bad.json: name: expected a folder name"));
    CHECK(fs::exists(folder.path / "victim" / "keep"));
  }
  for (const char* key : {"name", "tier", "description"}) {
    json bad = expectation;
    bad[key] = 7;
    const fs::path file = write_json(folder.path / "typed.json", bad);
    const Outcome outcome = kickscope(folder.path, "check " + shell_quoted(file.string()) + " --out " +
                                                       shell_quoted((folder.path / "out").string()));
    INFO(outcome.output);
    CHECK(outcome.exit_code == 2);
    CHECK_THAT(outcome.output, Catch::Contains(std::string("typed.json: ") + key + ": expected a string"));
  }
}

TEST_CASE("a replay region inverted or outside the domain is refused at once", "[hostile][replay]") {
  TemporaryFolder folder("kickscope-hostile-region");
  const fs::path run = short_run(folder.path / "run");
  for (const char* region : {"0.03,0.1,0.01,0.05", "5,5,6,6", "-1,0,0.01,0.1", "0,0,nan,0.1"}) {
    const Outcome outcome =
        kickscope(folder.path, "replay " + shell_quoted(run.string()) + " --from 40 --to 60 --region " + region);
    INFO(region << ": " << outcome.output);
    CHECK(outcome.exit_code == 2);
    CHECK_THAT(outcome.output, Catch::Contains("--region: expected min <= max within the domain"));
  }
}

TEST_CASE("a full disk leaves no unreadable checkpoint, and the run exits 1 with one error line", "[hostile][io]") {
  TemporaryFolder folder("kickscope-hostile-full");
  // A file size limit as a full disk: writes past 1.2 MB fail (EFBIG); a checkpoint of the dam break is
  // 1.3 MB. First the checkpoints meet it, then (checkpoints off) the frames.
  for (const char* outputs : {"--set output.checkpoint_interval=50 --set output.frame_interval=0",
                              "--set output.checkpoint_interval=0 --set output.frame_interval=0.001"}) {
    const fs::path out = folder.path / "run";
    fs::remove_all(out);
    const std::string command = "sh -c " + shell_quoted("trap '' XFSZ; ulimit -f 1200; exec " +
                                                        shell_quoted(KICKSCOPE_BINARY) + " \"$@\"") +
                                " kickscope run " + shell_quoted(case_path("dam_break")) + " --out " +
                                shell_quoted(out.string()) + " --end-time 0.3 " + outputs;
    const fs::path log = folder.path / "console.log";
    const int status = std::system((command + " > " + shell_quoted(log.string()) + " 2>&1").c_str());
    const std::string output = ks_test::read_text(log);
    INFO(outputs << ": " << output);
    REQUIRE(WIFEXITED(status));
    CHECK(WEXITSTATUS(status) == 1);
    // One error line (beside the run's info line that it started), not a cascade or a crash's output.
    std::size_t errors = 0;
    for (std::size_t at = output.find("[error]"); at != std::string::npos; at = output.find("[error]", at + 1))
      ++errors;
    CHECK(errors == 1);
    CHECK_THAT(output, Catch::Contains("[error] ") && Catch::Contains("File too large"));
    for (const fs::path& file : ks::list_checkpoints(out / "checkpoints")) {
      INFO(file);
      CHECK_NOTHROW(ks::read_checkpoint<2>(file));
    }
  }
}

TEST_CASE("scenes that would make no particles, or too many, are refused naming the body", "[hostile][scene]") {
  json scene = dam_break();
  for (const int per_cell : {1159, 46341, 2147483647}) {
    INFO(per_cell);
    CHECK(refused_at(scene, {"bodies[0].particles_per_cell=" + std::to_string(per_cell)}) == "bodies[0]");
  }
  CHECK(refused_at(scene, {"bodies[0].max=[0.604,0.4]"}) == "bodies[0]");  // thinner than h / 2
  CHECK(refused_at(scene, {"domain.cell_size=1e-5"}) == "domain.cell_size");  // 2e10 nodes
  CHECK(refused_at(scene, {"domain.cell_size=1e300"}) == "domain.cell_size");  // 0 cells
  // 1e-30 / 1e300 underflows to exactly 0 cells, a whole number, with the body inside the domain.
  CHECK(refused_at(scene, {"domain.size=[1e-30,1e-30]", "domain.cell_size=1e300", "bodies[0].min=[0,0]",
                           "bodies[0].max=[1e-30,1e-30]"}) == "domain.cell_size");
}

TEST_CASE("a time step or frame interval that cannot advance the clock is refused", "[hostile][scene]") {
  const json scene = dam_break();
  auto first_step_refused_at = [&](const std::vector<std::string>& overrides) {
    try {
      ks::Simulation<2> sim(ks::parse_scene(scene, overrides, "test"));
    } catch (const ks::SceneError& error) {
      return error.path();
    }
    return std::string("(accepted)");
  };
  CHECK(first_step_refused_at({"materials.water.K=1e308"}) == "solver.dt");  // c = inf: dt = 0
  CHECK(first_step_refused_at({"solver.cfl=1e-308"}) == "solver.dt");
  CHECK(refused_at(scene, {"solver.dt=1e-300"}) == "solver.dt");
  CHECK(refused_at(scene, {"output.frame_interval=1e-300"}) == "output.frame_interval");
  CHECK(first_step_refused_at({}) == "(accepted)");
}

TEST_CASE("a CFL number above 1 is accepted with a warning", "[hostile][scene]") {
  const ks::Scene scene = ks::parse_scene(dam_break(), {"solver.cfl=1.5"}, "test");
  CHECK(scene.solver.cfl == 1.5);
  REQUIRE(scene.warnings.size() == 1);
  CHECK_THAT(scene.warnings.front(), Catch::Contains("solver.cfl 1.5 is above 1, the explicit step's"));
  CHECK(ks::parse_scene(dam_break(), {}, "test").warnings.empty());
  // Under the implicit integrator the number is on the flow speed, and the warning says so.
  const ks::Scene implicit =
      ks::parse_scene(dam_break(), {"solver.cfl=1.5", "solver.integrator=implicit_pressure"}, "test");
  REQUIRE(implicit.warnings.size() == 1);
  CHECK_THAT(implicit.warnings.front(), Catch::Contains("more than a cell in a step"));
  TemporaryFolder folder("kickscope-hostile-cfl");
  const Outcome outcome =
      kickscope(folder.path, "run " + shell_quoted(case_path("dam_break")) + " --out " +
                                 shell_quoted((folder.path / "run").string()) +
                                 " --end-time 0.002 --set solver.cfl=1.5 --set output.frame_interval=0");
  CHECK(outcome.exit_code == 0);
  CHECK_THAT(outcome.output, Catch::Contains("[warning] solver.cfl 1.5 is above 1"));
}

TEST_CASE("deep nesting and long --set paths are refused, not a crash", "[hostile][scene]") {
  TemporaryFolder folder("kickscope-hostile-deep");
  const std::string deep = std::string(80000, '[') + std::string(80000, ']');
  std::ofstream(folder.path / "deep.json") << R"({"name": )" << deep << "}";
  CHECK_THROWS_WITH(ks::load_scene(folder.path / "deep.json"), Catch::Contains("nested at most 64 levels"));
  CHECK_THAT(refused_at(dam_break(), {"description=" + deep}), Catch::StartsWith("--set description: [0]"));
  CHECK(refused_at(dam_break(), {std::string(30000, 'a') + "=1"}) == "--set");
  // A run's own summary with the deep value inside its metrics, which compare copies and compares.
  const fs::path run = short_run(folder.path / "run");
  std::string summary = ks_test::read_text(run / "summary.json");
  const std::size_t metrics = summary.find("\"metrics\": {");
  REQUIRE(metrics != std::string::npos);
  summary.insert(metrics + std::string("\"metrics\": {").size(), "\"deep\": " + deep + ", ");
  std::ofstream(run / "summary.json", std::ios::trunc) << summary;
  const Outcome outcome = kickscope(folder.path, "compare " + shell_quoted(run.string()) + " --no-plots");
  INFO(outcome.output.substr(0, 300));
  CHECK(outcome.exit_code == 2);
  CHECK_THAT(outcome.output, Catch::Contains("nested at most 64 levels"));
}

TEST_CASE("a sweep matrix of too many combinations is refused before any is made", "[hostile][sweep]") {
  TemporaryFolder folder("kickscope-hostile-sweep");
  json axes = json::array();
  for (const char* path : {"solver.cfl", "solver.flip_fraction", "solver.packing_correction", "end_time",
                           "probes.kick.acceleration_g", "probes.kick.speed_factor"}) {
    json values = json::array();
    for (int v = 1; v <= 30; ++v) values.push_back(v / 100.0);
    axes.push_back({{"path", path}, {"values", values}});
  }
  const fs::path file = write_json(folder.path / "matrix.json", {{"case", case_path("dam_break")}, {"axes", axes}});
  CHECK_THROWS_WITH(ks::load_sweep_matrix(file), Catch::StartsWith("axes: expected at most 10000 combinations"));
}

TEST_CASE("overlapping bodies and a key given twice are refused", "[hostile][scene]") {
  json scene = dam_break();
  scene["bodies"].push_back(scene["bodies"][0]);
  CHECK(refused_at(scene) == "bodies[1]");
  scene["bodies"][1]["min"] = {0.0, 0.0};
  scene["bodies"][1]["max"] = {0.6, 0.4};  // side by side: accepted
  CHECK(refused_at(scene) == "(accepted)");
  TemporaryFolder folder("kickscope-hostile-keys");
  std::ofstream(folder.path / "twice.json")
      << R"({"name": "a", "domain": {"size": [1, 1], "cell_size": 0.1, "cell_size": 0.05}})";
  try {
    ks::load_scene(folder.path / "twice.json");
    FAIL("accepted");
  } catch (const ks::SceneError& error) {
    CHECK(error.path() == (folder.path / "twice.json").string() + ": domain.cell_size");
    CHECK(error.expected() == "each key once in an object");
  }
}

TEST_CASE("bad command lines exit 2 with a message, and write nothing", "[hostile][cli]") {
  TemporaryFolder folder("kickscope-hostile-cli");
  const fs::path out = folder.path / "out";
  const std::string run = "run " + shell_quoted(case_path("dam_break")) + " --out " + shell_quoted(out.string());
  const std::vector<std::pair<std::string, std::string>> cases = {
      {run + " --set \"$(printf 'name=\\377')\"", "--set: expected path=value in UTF-8"},
      {run + " --set \"$(printf 'description=\\303')\"", "--set: expected path=value in UTF-8"},
      {"run " + shell_quoted(KICKSCOPE_SOURCE_DIR "/cases") + " --out " + shell_quoted(out.string()),
       "expected a readable JSON file, found a directory"},
      {run + " --end-time ''", "end_time: expected a number > 0"},
      {run + " --policy ''", "probes.policy: expected one of"},
  };
  for (const auto& [args, message] : cases) {
    const Outcome outcome = kickscope(folder.path, args);
    INFO(args << ": " << outcome.output);
    CHECK(outcome.exit_code == 2);
    CHECK_THAT(outcome.output, Catch::Contains(message));
    CHECK_FALSE(fs::exists(out));
  }
  const fs::path two = folder.path / "two.json";
  json scene = dam_break();
  scene["materials"]["oil"] = {{"density", 900}, {"K", 1e4}};
  scene["bodies"].push_back(scene["bodies"][0]);
  scene["bodies"][1]["material"] = "oil";
  scene["bodies"][1]["min"] = {0.0, 0.0};
  scene["bodies"][1]["max"] = {0.2, 0.2};
  write_json(two, scene);
  const Outcome materials =
      kickscope(folder.path, "run " + shell_quoted(two.string()) + " --out " + shell_quoted(out.string()));
  CHECK(materials.exit_code == 2);
  CHECK_THAT(materials.output, Catch::Contains("bodies[1].material: expected the material of bodies[0]"));
  CHECK_FALSE(fs::exists(out));

  const fs::path runs = short_run(folder.path / "run");
  for (const char* option : {"--lead -1000", "--trace-steps -1", "--margin -1"}) {
    const Outcome outcome =
        kickscope(folder.path, "replay " + shell_quoted(runs.string()) + " --event 0 " + option);
    INFO(option << ": " << outcome.output);
    CHECK(outcome.exit_code == 2);
    // The option is refused itself (before the event is looked for), with its bound, not a 300-digit one.
    CHECK_THAT(outcome.output,
               Catch::StartsWith(std::string(option).substr(0, std::string(option).find(' '))));
    CHECK(outcome.output.size() < 200);
  }
}

TEST_CASE("a resume whose end time is before the checkpoint is refused and keeps the summary",
          "[hostile][cli]") {
  TemporaryFolder folder("kickscope-hostile-resume");
  const fs::path run = short_run(folder.path / "run");
  const std::string summary = ks_test::read_text(run / "summary.json");
  const Outcome outcome =
      kickscope(folder.path, "run --resume " + shell_quoted(run.string()) + " --end-time 0.001");
  INFO(outcome.output);
  CHECK(outcome.exit_code == 2);
  CHECK_THAT(outcome.output, Catch::Contains("end_time: expected a time after the checkpoint's"));
  CHECK(ks_test::read_text(run / "summary.json") == summary);
}

TEST_CASE("a replay of a run whose series cannot be read fails instead of comparing nothing",
          "[hostile][replay]") {
  TemporaryFolder folder("kickscope-hostile-series");
  const fs::path run = short_run(folder.path / "run");
  std::ofstream(run / "series.csv", std::ios::trunc) << "garbage\n";
  // From a checkpoint the run keeps (the ring holds the newest five: steps 40 to 120).
  const Outcome outcome =
      kickscope(folder.path, "replay " + shell_quoted(run.string()) + " --from 40 --to 60");
  INFO(outcome.output);
  CHECK(outcome.exit_code == 1);
  CHECK_THAT(outcome.output, !Catch::Contains("all equal"));
  CHECK_THAT(outcome.output, Catch::Contains("series.csv: not a run's series"));
}
