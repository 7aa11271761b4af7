// The `kickscope run` contract of docs/cli.md and docs/files.md, checked on the real binary: exit codes, the
// keys of summary.json, no output at all on bad input, and --end-time.
#include <stdlib.h>
#include <sys/wait.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <charconv>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "support.h"

namespace fs = std::filesystem;

namespace {

// A fresh directory under the system temporary folder, removed with everything in it at the end of the test.
class TemporaryDirectory {
 public:
  TemporaryDirectory() {
    std::string pattern = (fs::temp_directory_path() / "kickscope-cli-XXXXXX").string();
    REQUIRE(mkdtemp(pattern.data()) != nullptr);
    path_ = pattern;
  }
  ~TemporaryDirectory() {
    std::error_code ignored;
    fs::remove_all(path_, ignored);
  }
  TemporaryDirectory(const TemporaryDirectory&) = delete;
  TemporaryDirectory& operator=(const TemporaryDirectory&) = delete;
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

struct CommandResult {
  int exit_code;
  std::string output;  // stdout and stderr together
};

using ks_test::read_text;
using ks_test::shell_quoted;

// Runs `kickscope run CASE --out OUT ARGS` through the shell; the console output goes to a file beside
// (not inside) the output folder, so that the folder's existence afterwards is the program's doing.
CommandResult run_kickscope(const fs::path& case_file, const fs::path& out_dir, const std::string& args) {
  const fs::path log = out_dir.parent_path() / "console.log";
  std::ostringstream command;
  command << shell_quoted(KICKSCOPE_BINARY) << " run " << shell_quoted(case_file.string()) << " --out "
          << shell_quoted(out_dir.string()) << ' ' << args << " > " << shell_quoted(log.string()) << " 2>&1";
  const int status = std::system(command.str().c_str());
  REQUIRE(WIFEXITED(status));
  return {WEXITSTATUS(status), read_text(log)};
}

fs::path case_file(const std::string& name) {
  return fs::path(KICKSCOPE_SOURCE_DIR) / "cases" / (name + ".json");
}

// The shortest decimal text that reads back as exactly `value`.
std::string shortest_text(double value) {
  char buffer[32];
  const auto [end, error] = std::to_chars(buffer, buffer + sizeof buffer, value);
  REQUIRE(error == std::errc{});
  return {buffer, end};
}

// A short, small run (320 particles, one thread): the contract does not need a long one.
const std::string kShortRun = "--threads 1 --end-time 0.01";

nlohmann::json read_summary(const fs::path& out_dir) {
  return nlohmann::json::parse(read_text(out_dir / "summary.json"));
}

// Bad input: exit code 2, a message naming `json_path`, and no output folder at all.
void require_refused(const fs::path& case_path, const std::string& args, const std::string& json_path) {
  TemporaryDirectory temporary;
  const fs::path out_dir = temporary.path() / "out";
  const CommandResult result = run_kickscope(case_path, out_dir, args);
  INFO("kickscope said: " << result.output);
  CHECK(result.exit_code == 2);
  CHECK(result.output.find(json_path) != std::string::npos);
  CHECK_FALSE(fs::exists(out_dir));
}

}  // namespace

TEST_CASE("a good run exits 0 and writes a completed summary with the contract's keys", "[cli]") {
  TemporaryDirectory temporary;
  const fs::path out_dir = temporary.path() / "out";
  const CommandResult result = run_kickscope(case_file("column_oscillation"), out_dir, kShortRun);
  INFO("kickscope said: " << result.output);
  REQUIRE(result.exit_code == 0);

  const nlohmann::json summary = read_summary(out_dir);
  for (const char* key : {"case", "scene", "status", "steps", "time", "wall_seconds",
                          "particle_steps_per_second", "state_hash", "first_kick", "metrics"}) {
    INFO("key " << key);
    CHECK(summary.contains(key));
  }
  CHECK(summary["status"] == "completed");
  CHECK(summary["scene"].is_object());
  CHECK(summary["steps"].get<long long>() > 0);
  CHECK(std::regex_match(summary["state_hash"].get<std::string>(), std::regex("[0-9a-f]{16}")));
  CHECK((summary["first_kick"].is_null() || summary["first_kick"].is_object()));
  CHECK(summary["metrics"].is_object());
  CHECK(fs::exists(out_dir / "series.csv"));
  CHECK(fs::exists(out_dir / "events.jsonl"));
  CHECK(summary["events"]["by_probe"].contains("kick_detector"));
}

TEST_CASE("the flag --policy stop_at_kick ends a kicking run with status kicked and exit code 0", "[cli]") {
  TemporaryDirectory temporary;
  const fs::path out_dir = temporary.path() / "out";
  const CommandResult result = run_kickscope(case_file("dam_break"), out_dir,
                                             "--threads 1 --policy stop_at_kick --set solver.dt=0.002");
  INFO("kickscope said: " << result.output);
  REQUIRE(result.exit_code == 0);
  const nlohmann::json summary = read_summary(out_dir);
  CHECK(summary["status"] == "kicked");
  CHECK(summary["first_kick"]["step"] == summary["steps"]);
  CHECK(summary["first_kick"].contains("region"));
  CHECK(result.output.find("kick") != std::string::npos);  // the terminal line
}

TEST_CASE("kickscope run --resume DIR continues a stopped run to the straight run's state hash", "[cli]") {
  TemporaryDirectory temporary;
  const fs::path straight = temporary.path() / "straight", stopped = temporary.path() / "stopped";
  const std::string every_100 =
      "--threads 1 --set output.checkpoint_interval=100 --set output.frame_interval=0";
  REQUIRE(
      run_kickscope(case_file("column_oscillation"), straight, every_100 + " --end-time 0.05").exit_code ==
      0);
  REQUIRE(run_kickscope(case_file("column_oscillation"), stopped, every_100 + " --end-time 0.03").exit_code ==
          0);
  const fs::path log = temporary.path() / "resume.log";
  const std::string command = shell_quoted(KICKSCOPE_BINARY) + " run --resume " +
                              shell_quoted(stopped.string()) + " --threads 2 --end-time 0.05 > " +
                              shell_quoted(log.string()) + " 2>&1";
  const int status = std::system(command.c_str());
  INFO("kickscope said: " << read_text(log));
  REQUIRE(WIFEXITED(status));
  REQUIRE(WEXITSTATUS(status) == 0);
  CHECK(read_summary(stopped)["state_hash"] == read_summary(straight)["state_hash"]);
  CHECK(read_summary(stopped)["resumed_from"]["step"].get<long>() > 0);

  const std::string with_set = shell_quoted(KICKSCOPE_BINARY) + " run --resume " +
                               shell_quoted(stopped.string()) + " --set solver.cfl=0.1 > " +
                               shell_quoted(log.string()) + " 2>&1";
  const int refused = std::system(with_set.c_str());
  CHECK(WEXITSTATUS(refused) == 2);
  const std::string nothing = shell_quoted(KICKSCOPE_BINARY) + " run --resume " +
                              shell_quoted((temporary.path() / "none").string()) + " > " +
                              shell_quoted(log.string()) + " 2>&1";
  const int missing = std::system(nothing.c_str());
  CHECK(WEXITSTATUS(missing) == 1);
  CHECK(read_text(log).find("cannot resume") != std::string::npos);
}

TEST_CASE("bad input exits 2, names the JSON path and creates no output folder", "[cli]") {
  const fs::path good_case = case_file("column_oscillation");
  SECTION("an unknown key in a --set") {
    require_refused(good_case, kShortRun + " --set solver.kernal=gimp", "solver.kernal");
  }
  SECTION("a bulk modulus K = 0 in a --set") {
    require_refused(good_case, kShortRun + " --set materials.water.K=0", "materials.water.K");
  }
  SECTION("a negative bulk modulus in a --set") {
    require_refused(good_case, kShortRun + " --set materials.water.K=-1e5", "materials.water.K");
  }
  SECTION("an unknown integrator, a negative pressure tolerance, a dt_max <= 0 in a --set") {
    require_refused(good_case, kShortRun + " --set solver.integrator=semi_implicit", "solver.integrator");
    require_refused(good_case, kShortRun + " --set solver.integrator=implicit_pressure --set solver.pressure_tolerance=-1",
                    "solver.pressure_tolerance");
    require_refused(good_case, kShortRun + " --set solver.integrator=implicit_pressure --set solver.dt_max=0",
                    "solver.dt_max");
  }
  SECTION("a missing case file") {
    const TemporaryDirectory empty_folder;
    const fs::path missing = empty_folder.path() / "no-such-case.json";
    require_refused(missing, kShortRun, missing.string());
  }
}

TEST_CASE("the --end-time option sets the time the run ends at, to the last digit", "[cli]") {
  // 0.0125 s has a short decimal form; 0.01234567 s needs more than six decimals, so a CLI that passes the
  // time on as rounded text would end elsewhere.
  const double end_time = GENERATE(0.0125, 0.01234567);
  const std::string end_time_text = shortest_text(end_time);
  INFO("--end-time " << end_time_text);
  TemporaryDirectory temporary;
  const fs::path out_dir = temporary.path() / "out";
  {
    const CommandResult result =
        run_kickscope(case_file("column_oscillation"), out_dir, "--threads 1 --end-time " + end_time_text);
    INFO("kickscope said: " << result.output);
    REQUIRE(result.exit_code == 0);
  }
  const nlohmann::json summary = read_summary(out_dir);
  CHECK(summary["status"] == "completed");
  // The last step is cut to land on the end time, t + (T - t), which may round by an ulp.
  CHECK(summary["time"].get<double>() == Approx(end_time).epsilon(1e-12));
  CHECK(summary["scene"]["end_time"].get<double>() == end_time);
}

TEST_CASE("a replay the run cannot serve as asked is bad input: exit 2, the request named", "[cli]") {
  TemporaryDirectory temporary;
  const fs::path run = temporary.path() / "run";
  REQUIRE(run_kickscope(case_file("column_oscillation"), run,
                        "--threads 1 --end-time 0.01 --set output.checkpoint_interval=10")
              .exit_code == 0);
  const fs::path log = temporary.path() / "replay.log";
  auto replay = [&](const std::string& args) {
    const std::string command = shell_quoted(KICKSCOPE_BINARY) + " replay " + shell_quoted(run.string()) +
                                " " + args + " > " + shell_quoted(log.string()) + " 2>&1";
    const int status = std::system(command.c_str());
    REQUIRE(WIFEXITED(status));
    return WEXITSTATUS(status);
  };
  CHECK(replay("--event 999") == 2);
  CHECK(read_text(log).find("no event 999") != std::string::npos);
  CHECK(replay("--from 20 --to 10") == 2);
  CHECK(read_text(log).find("--from S --to S2 with S2 > S") != std::string::npos);
  CHECK(replay("--from 100 --to 120 --region 0,0,0.1") == 2);
  CHECK(read_text(log).find("--region") != std::string::npos);
  CHECK(replay("--from 100 --to 120") == 0);  // the ring keeps checkpoints 90..130
}

namespace {

// The log lines of a text (console or log file) without their time stamps, in order: "[level] message".
std::vector<std::string> log_lines(const std::string& text, const std::regex& stamp) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  std::smatch match;
  for (std::string line; std::getline(in, line);)
    if (std::regex_match(line, match, stamp)) lines.push_back(match[1]);
  return lines;
}
const std::regex kConsoleStamp(R"(\[\d\d:\d\d:\d\d\.\d{3}\] (\[[a-z]+\] .*))");
const std::regex kFileStamp(R"(\[\d{4}-\d\d-\d\d \d\d:\d\d:\d\d\.\d{3}\] (\[[a-z]+\] .*))");

}  // namespace

TEST_CASE(
    "the option --log-level debug shows the run's setup, and run.log keeps the same lines with their date",
    "[cli][log]") {
  TemporaryDirectory temporary;
  const fs::path out_dir = temporary.path() / "out";
  const CommandResult result =
      run_kickscope(case_file("column_oscillation"), out_dir, kShortRun + " --log-level debug");
  INFO("kickscope said: " << result.output);
  REQUIRE(result.exit_code == 0);
  const std::vector<std::string> console = log_lines(result.output, kConsoleStamp);
  const std::vector<std::string> file = log_lines(read_text(out_dir / "run.log"), kFileStamp);
  CHECK(std::count_if(console.begin(), console.end(),
                      [](const std::string& line) { return line.rfind("[debug] executor: ", 0) == 0; }) > 0);
  REQUIRE(!file.empty());
  CHECK(file.front().rfind("[info] run column_oscillation (2D, 320 particles)", 0) == 0);
  CHECK(file.back().rfind("[info] run ended: completed", 0) == 0);
  // Every line of run.log was on the console, in the same order: the console's last lines are run.log's.
  REQUIRE(console.size() >= file.size());
  CHECK(std::vector<std::string>(console.end() - static_cast<long>(file.size()), console.end()) == file);
  CHECK(read_summary(out_dir)["outputs"]["log"] == "run.log");
}

TEST_CASE("the option --log-level warn keeps info lines off the console and out of run.log", "[cli][log]") {
  TemporaryDirectory temporary;
  const fs::path out_dir = temporary.path() / "out";
  const CommandResult result =
      run_kickscope(case_file("column_oscillation"), out_dir, kShortRun + " --log-level warn");
  INFO("kickscope said: " << result.output);
  REQUIRE(result.exit_code == 0);
  CHECK(result.output.find("[info]") == std::string::npos);
  CHECK(result.output.find("state hash") != std::string::npos);  // the summary is not a log line
  CHECK(read_text(out_dir / "run.log").find("[info]") == std::string::npos);
}

TEST_CASE(
    "the option --quiet prints nothing for a good run, still writes run.log, and bad input still names its "
    "path",
    "[cli][log]") {
  TemporaryDirectory temporary;
  const fs::path out_dir = temporary.path() / "out";
  const CommandResult result =
      run_kickscope(case_file("column_oscillation"), out_dir, kShortRun + " --quiet");
  REQUIRE(result.exit_code == 0);
  CHECK(result.output.empty());
  CHECK(read_text(out_dir / "run.log").find("[info] run ended: completed") != std::string::npos);
  require_refused(case_file("column_oscillation"), kShortRun + " --quiet --set solver.kernal=gimp",
                  "solver.kernal");
}

TEST_CASE("summary.json counts the warnings by kind: one for each event of that probe and signal",
          "[cli][log]") {
  TemporaryDirectory temporary;
  const fs::path out_dir = temporary.path() / "out";
  const CommandResult result = run_kickscope(case_file("dam_break"), out_dir,
                                             "--threads 1 --policy stop_at_kick --set solver.dt=0.002");
  INFO("kickscope said: " << result.output);
  REQUIRE(result.exit_code == 0);
  std::map<std::string, int> expected;
  int events = 0;
  std::ifstream in(out_dir / "events.jsonl");
  for (std::string line; std::getline(in, line); ++events) {
    const nlohmann::json event = nlohmann::json::parse(line);
    ++expected[event["probe"].get<std::string>() + "." + event["signal"].get<std::string>()];
  }
  REQUIRE(expected.count("kick_detector.kick") == 1);
  const nlohmann::json warnings = read_summary(out_dir)["warnings"];
  CHECK(warnings["by_kind"].get<std::map<std::string, int>>() == expected);
  CHECK(warnings["total"] == events);
  // A kick is logged at warn level every time, with its message.
  CHECK(result.output.find("[warning] step ") != std::string::npos);
}

TEST_CASE("a pressure solve that does not converge ends the run failed: exit 1, the reason said under --quiet",
          "[cli][implicit]") {
  TemporaryDirectory temporary;
  const fs::path out_dir = temporary.path() / "out";
  const CommandResult result =
      run_kickscope(case_file("column_oscillation"), out_dir,
                    kShortRun + " --quiet --set solver.integrator=implicit_pressure --set solver.pressure_max_iterations=1");
  INFO("kickscope said: " << result.output);
  CHECK(result.exit_code == 1);
  CHECK(result.output.find("the pressure solve did not converge") != std::string::npos);
  const nlohmann::json summary = read_summary(out_dir);
  CHECK(summary["status"] == "failed");
  CHECK(summary["reason"].get<std::string>().find("solver.pressure_max_iterations 1") != std::string::npos);
}
