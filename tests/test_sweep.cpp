// kickscope sweep (reports/sweep/): matrix validation with the scenes' error rules, a small sweep on two
// jobs whose runs are the runs `kickscope run` makes, resuming (finished runs reused, crashed or changed
// ones run again), an interrupted sweep finished by its rerun, the same sweep under MPI, and the index's
// count of runs that completed with a kick.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "engine/core/errors.h"
#include "run/run_case.h"
#include "support.h"
#include "sweep/sweep_index.h"
#include "sweep/sweep_matrix.h"

extern char** environ;

namespace {

namespace fs = std::filesystem;
using ks_test::read_text;
using ks_test::shell_quoted;
using ks_test::TemporaryFolder;
using nlohmann::json;

// A matrix on the reference case, very short runs without frames or checkpoints.
json small_matrix(double end_time) {
  return {{"case", ks_test::case_path("dam_break")},
          {"set", {{"end_time", end_time}, {"output.frame_interval", 0}, {"output.checkpoint_interval", 0}}},
          {"axes",
           {{{"path", "solver.transfer"}, {"values", {"apic", "flip"}}},
            {{"path", "solver.kernel"}, {"values", {"bspline2", "gimp"}}}}},
          {"exclude", {{{"solver.transfer", "flip"}, {"solver.kernel", "gimp"}}}}};
}

fs::path write_matrix(const fs::path& folder, const json& matrix) {
  const fs::path file = folder / "matrix.json";
  std::ofstream(file) << matrix.dump(2);
  return file;
}

struct CommandResult {
  int exit_code;
  std::string output;
};

// `PREFIX kickscope sweep MATRIX --out OUT ARGS` through the shell, its console output beside OUT.
CommandResult sweep(const fs::path& matrix, const fs::path& out, const std::string& args,
                    const std::string& prefix = "") {
  const fs::path log = out.parent_path() / "sweep-console.log";
  const std::string command = prefix + shell_quoted(KICKSCOPE_BINARY) + " sweep " +
                              shell_quoted(matrix.string()) + " --out " + shell_quoted(out.string()) + " " +
                              args + " > " + shell_quoted(log.string()) + " 2>&1";
  const int status = std::system(command.c_str());
  REQUIRE(WIFEXITED(status));
  return {WEXITSTATUS(status), read_text(log)};
}

json read_json(const fs::path& file) {
  return json::parse(read_text(file));
}

std::size_t count_reused(const json& index) {
  std::size_t reused = 0;
  for (const json& run : index["runs"]) reused += run["reused"].get<bool>();
  return reused;
}

// The SceneError path load_sweep_matrix gives for `matrix`.
std::string refusal_path(const json& matrix) {
  TemporaryFolder folder("kickscope-sweep-refused");
  try {
    ks::load_sweep_matrix(write_matrix(folder.path, matrix));
  } catch (const ks::SceneError& error) {
    return error.path();
  }
  return "(accepted)";
}

// `BINARY sweep MATRIX --out OUT --jobs 1` in the background, its stdout to /dev/null.
pid_t start_sweep(const std::string& binary, const fs::path& matrix, const fs::path& out) {
  const std::vector<std::string> args = {binary,   "sweep", matrix.string(), "--out", out.string(),
                                         "--jobs", "1"};
  std::vector<char*> argv;
  for (const std::string& arg : args) argv.push_back(const_cast<char*>(arg.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  pid_t pid = 0;
  const int error = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  REQUIRE(error == 0);
  return pid;
}

std::size_t finished_runs(const fs::path& out) {
  std::size_t n = 0;
  if (fs::exists(out / "runs"))
    for (const auto& run : fs::directory_iterator(out / "runs")) n += fs::exists(run.path() / "summary.json");
  return n;
}

void wait_for_a_finished_run(const fs::path& out) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (finished_runs(out) == 0 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
}

}  // namespace

TEST_CASE("a bad sweep matrix is refused with the JSON path of the bad field", "[sweep]") {
  json unknown = small_matrix(0.01);
  unknown["axis"] = json::array();
  CHECK(refusal_path(unknown) == "axis");
  json empty_axis = small_matrix(0.01);
  empty_axis["axes"][1]["values"] = json::array();
  CHECK(refusal_path(empty_axis) == "axes[1].values");
  json repeated = small_matrix(0.01);
  repeated["axes"][1]["values"] = {"gimp", "gimp"};
  CHECK(refusal_path(repeated) == "axes[1].values[1]");
  json stray_exclude = small_matrix(0.01);
  stray_exclude["exclude"][0]["solver.scheme"] = "usf";
  CHECK(refusal_path(stray_exclude) == "exclude[0].solver.scheme");
  json missing_case = small_matrix(0.01);
  missing_case["case"] = "no_such_case.json";
  CHECK(refusal_path(missing_case) == "case");
  // A value every scene refuses is found before any run starts, in the combination that has it.
  json bad_value = small_matrix(0.01);
  bad_value["axes"].push_back({{"path", "materials.water.K"}, {"values", {15000, -1}}});
  CHECK(refusal_path(bad_value) ==
        "run 1_transfer-apic_kernel-bspline2_K--1 (--set end_time=0.01 --set "
        "output.checkpoint_interval=0 --set output.frame_interval=0 --set "
        "solver.transfer=\"apic\" --set solver.kernel=\"bspline2\" --set "
        "materials.water.K=-1): materials.water.K");
}

TEST_CASE("kickscope sweep with a bad matrix exits 2 and writes nothing", "[sweep]") {
  TemporaryFolder folder("kickscope-sweep-cli-refused");
  json matrix = small_matrix(0.01);
  matrix["set"]["solver.cfl"] = -7;
  const fs::path out = folder.path / "out";
  const CommandResult result = sweep(write_matrix(folder.path, matrix), out, "--jobs 2");
  INFO(result.output);
  CHECK(result.exit_code == 2);
  CHECK(result.output.find("solver.cfl: expected a number > 0") != std::string::npos);
  CHECK_FALSE(fs::exists(out));
}

TEST_CASE("a sweep on two jobs runs every combination as kickscope run would, and a rerun reuses them",
          "[sweep]") {
  TemporaryFolder folder("kickscope-sweep-small");
  json matrix = small_matrix(0.01);
  // A run that blows up (dt 13 x the stable one) is a finding: the sweep goes on and exits 0.
  matrix["axes"][0]["values"].push_back("pic");
  matrix["exclude"].push_back({{"solver.transfer", "pic"}, {"solver.kernel", "gimp"}});
  matrix["set"]["solver.dt"] = 0.0005;
  const fs::path file = write_matrix(folder.path, matrix), out = folder.path / "out";
  const CommandResult first = sweep(file, out, "--jobs 2");
  INFO(first.output);
  REQUIRE(first.exit_code == 0);
  const json index = read_json(out / "sweep.json");
  REQUIRE(index["runs"].size() == 4);
  CHECK(index["counts"]["excluded"] == 2);
  CHECK(index["execution"]["jobs"] == 2);
  for (const json& run : index["runs"]) {
    INFO(run.dump());
    CHECK(run["status"] == "completed");
    CHECK(run["reused"] == false);
    const json summary = read_json(out / run["summary"].get<std::string>());
    CHECK(ks::scene_key(summary["scene"]) == run["key"]);
    CHECK(summary["scene"]["solver"]["transfer"] == run["variant"]["solver.transfer"]);
    CHECK(summary["threads"] == 1);
  }
  // Its end is kickscope compare's report of the four runs.
  const json report = read_json(out / "report.json");
  CHECK(report["format"] == "kickscope-report");
  CHECK(report["runs"].size() == 4);
  CHECK(fs::exists(out / "report.md"));
  // The first run is the one `kickscope run` makes with the same --set values: same state hash.
  const json& run0 = index["runs"][0];
  CHECK(run0["name"] == "0_transfer-apic_kernel-bspline2");
  TemporaryFolder direct("kickscope-sweep-direct");
  const ks::Scene scene =
      ks::load_scene(ks_test::case_path("dam_break"),
                     {"end_time=0.01", "output.frame_interval=0", "output.checkpoint_interval=0",
                      "solver.dt=0.0005", "solver.transfer=apic", "solver.kernel=bspline2"});
  CHECK(
      ks::run_case(scene, {.out_dir = direct.path, .case_name = "dam", .threads = 1}).summary["state_hash"] ==
      read_json(out / run0["summary"].get<std::string>())["state_hash"]);

  // Rerun: nothing to do, every summary left as it was.
  const std::string kept = read_text(out / run0["summary"].get<std::string>());
  const CommandResult second = sweep(file, out, "--jobs 2");
  REQUIRE(second.exit_code == 0);
  const json reused = read_json(out / "sweep.json");
  CHECK(count_reused(reused) == 4);
  CHECK(reused["runs"][0]["wall_seconds"] == run0["wall_seconds"]);  // what the first sweep measured
  CHECK(read_text(out / run0["summary"].get<std::string>()) == kept);

  // A run that crashed (summary cut short) and one whose scene changed since (another key) run again.
  const fs::path crashed = out / index["runs"][1]["summary"].get<std::string>();
  const std::string whole = read_text(crashed);
  std::ofstream(crashed) << whole.substr(0, whole.size() / 2);
  json changed = read_json(out / index["runs"][2]["summary"].get<std::string>());
  changed["scene"]["end_time"] = 0.02;
  std::ofstream(out / index["runs"][2]["summary"].get<std::string>()) << changed.dump();
  const CommandResult third = sweep(file, out, "--jobs 2");
  REQUIRE(third.exit_code == 0);
  const json rerun = read_json(out / "sweep.json");
  CHECK(rerun["runs"][0]["reused"] == true);
  CHECK(rerun["runs"][1]["reused"] == false);
  CHECK(rerun["runs"][2]["reused"] == false);
  CHECK(rerun["runs"][3]["reused"] == true);
  CHECK(rerun["counts"]["completed"] == 4);
  CHECK(read_json(crashed)["state_hash"] ==
        read_json(out / "runs" / rerun["runs"][1]["name"].get<std::string>() / "summary.json")["state_hash"]);
}

TEST_CASE("the index and the closing line count the completed runs that had a kick on the way", "[sweep]") {
  TemporaryFolder folder("kickscope-sweep-kick-count");
  const ks::SweepMatrix matrix = ks::load_sweep_matrix(write_matrix(folder.path, small_matrix(0.01)));
  REQUIRE(matrix.runs.size() == 3);
  const fs::path out = folder.path / "out";
  // Finished summaries as `kickscope run` leaves them, the first run's with a first kick.
  for (std::size_t r = 0; r < matrix.runs.size(); ++r) {
    const ks::SweepRun& run = matrix.runs[r];
    const json summary = {{"scene", ks::load_scene(matrix.case_file, run.overrides).resolved},
                          {"status", "completed"},
                          {"first_kick", r == 0 ? json{{"step", 12}, {"time", 0.006}} : json()}};
    fs::create_directories(out / "runs" / run.name);
    std::ofstream(out / "runs" / run.name / "summary.json") << summary.dump();
  }
  ks::SweepIndex index(matrix, out, {{"mode", "local"}});
  CHECK(index.to_run().empty());
  index.write(true);
  const json written = read_json(out / "sweep.json");
  CHECK(written["counts"]["completed"] == 3);
  CHECK(written["counts"]["completed_with_kick"] == 1);
  CHECK(written["runs"][0]["first_kick_step"] == 12);
  CHECK(written["runs"][1]["first_kick_step"].is_null());
  CHECK_THAT(index.closing_line(), Catch::Contains("3 completed (1 of them with a kick), 0 kicked"));
}

TEST_CASE("a sweep killed while runs are going is finished by its rerun, which runs only the rest",
          "[sweep]") {
  TemporaryFolder folder("kickscope-sweep-killed");
  json matrix = small_matrix(0.15);
  matrix.erase("exclude");  // four runs, one at a time
  const fs::path file = write_matrix(folder.path, matrix), out = folder.path / "out";
  const pid_t pid = start_sweep(KICKSCOPE_BINARY, file, out);
  wait_for_a_finished_run(out);
  REQUIRE(kill(pid, SIGKILL) == 0);
  int status = 0;
  waitpid(pid, &status, 0);
  // The run that was going dies with the sweep: a second later it still has no summary (a run takes ~0.6 s).
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  const std::size_t before = finished_runs(out);
  INFO(before << " run(s) finished before the kill");
  REQUIRE(before >= 1);
  REQUIRE(before < 4);

  const CommandResult rerun = sweep(file, out, "--jobs 2");
  INFO(rerun.output);
  REQUIRE(rerun.exit_code == 0);
  const json index = read_json(out / "sweep.json");
  CHECK(count_reused(index) == before);
  CHECK(index["counts"]["completed"] == 4);
}

TEST_CASE("a sweep goes on with its own binary when kickscope is rebuilt under it", "[sweep]") {
  TemporaryFolder folder("kickscope-sweep-rebuilt");
  json matrix = small_matrix(0.15);
  matrix.erase("exclude");
  const fs::path file = write_matrix(folder.path, matrix), out = folder.path / "out";
  const fs::path binary = folder.path / "kickscope";
  fs::copy_file(KICKSCOPE_BINARY, binary);
  const pid_t pid = start_sweep(binary.string(), file, out);
  wait_for_a_finished_run(out);
  // What a rebuild does: a new file takes the binary's name (the running one is kept only by its inode).
  fs::copy_file(KICKSCOPE_BINARY, folder.path / "rebuilt");
  fs::rename(folder.path / "rebuilt", binary);
  int status = 0;
  REQUIRE(waitpid(pid, &status, 0) == pid);
  CHECK(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 0);
  CHECK(read_json(out / "sweep.json")["counts"]["completed"] == 4);
}

TEST_CASE("the same sweep under MPI with 2 ranks writes the same index and runs", "[sweep][mpi]") {
  TemporaryFolder folder("kickscope-sweep-mpi");
  const fs::path file = write_matrix(folder.path, small_matrix(0.01));
  const fs::path local = folder.path / "local", mpi = folder.path / "mpi";
  REQUIRE(sweep(file, local, "--jobs 2").exit_code == 0);
  // As root OpenMPI wants to be told twice; --oversubscribe: CI's machine may have fewer cores than ranks.
  const std::string mpirun = "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 " +
                             shell_quoted(KICKSCOPE_MPIEXEC) + " -n 2 --oversubscribe ";
  const CommandResult result = sweep(file, mpi, "--mpi", mpirun);
  INFO(result.output);
  REQUIRE(result.exit_code == 0);
  const json by_mpi = read_json(mpi / "sweep.json"), by_jobs = read_json(local / "sweep.json");
  CHECK(by_mpi["execution"]["mode"] == "mpi");
  CHECK(by_mpi["execution"]["ranks"] == 2);
  REQUIRE(by_mpi["runs"].size() == by_jobs["runs"].size());
  for (std::size_t r = 0; r < by_mpi["runs"].size(); ++r) {
    const json &a = by_mpi["runs"][r], &b = by_jobs["runs"][r];
    CHECK(a["name"] == b["name"]);
    CHECK(a["key"] == b["key"]);
    CHECK(a["status"] == "completed");
    CHECK(read_json(mpi / a["summary"].get<std::string>())["state_hash"] ==
          read_json(local / b["summary"].get<std::string>())["state_hash"]);
  }
}
