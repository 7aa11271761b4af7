// kickscope check (reports/check.h): expectations are validated with the JSON path of a bad field, judged
// field by field against a run's summary, and a regression makes the command exit 1 naming the case and
// the metric.
#include <sys/wait.h>

#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "check/check.h"
#include "engine/core/errors.h"
#include "support.h"

namespace fs = std::filesystem;
using ks_test::TemporaryFolder;
using nlohmann::json;

namespace {

fs::path write_expectation(const fs::path& folder, const std::string& name, const json& expect,
                           const json& set = {{"end_time", 0.02},
                                              {"output.frame_interval", 0},
                                              {"output.checkpoint_interval", 0}}) {
  const fs::path file = folder / (name + ".json");
  std::ofstream(file) << json{
      {"name", name},
      {"case", ks_test::case_path("dam_break")},
      {"set", set},
      {"expect", expect}}.dump(2);
  return file;
}

bool all_pass(const json& verdicts) {
  for (const json& v : verdicts)
    if (v["pass"] != true) return false;
  return true;
}

}  // namespace

TEST_CASE("an expectation is judged field by field against a run's summary", "[check]") {
  TemporaryFolder folder("kickscope-check-judge");
  const ks::Expectation e = ks::load_expectation(write_expectation(
      folder.path, "judged",
      {{"status", {"blew-up", "kicked"}},
       {"kick", {{"step", {100, 200}}, {"hallmark", true}}},
       {"metrics", {{"min_J", {0.5, nullptr}}, {"hydrostatic_error_late", {nullptr, 0.05}}}}}));
  json summary = {{"status", "blew-up"},
                  {"first_kick", {{"step", 150}, {"time", 0.1}, {"hallmark", true}}},
                  {"metrics", {{"min_J", 0.6}, {"hydrostatic_error_late", 0.04}}}};
  json verdicts = ks::judge(e, summary);
  CHECK(verdicts.size() == 6);  // status, a kick, its step, its hallmark, two metrics
  CHECK(all_pass(verdicts));

  summary["first_kick"]["step"] = 250;                     // too late
  summary["metrics"]["hydrostatic_error_late"] = nullptr;  // not measured: not within bounds
  verdicts = ks::judge(e, summary);
  CHECK(verdicts[2]["what"] == "first_kick.step");
  CHECK(verdicts[2]["pass"] == false);
  CHECK(verdicts[4]["what"] == "metrics.hydrostatic_error_late");  // metrics in name order
  CHECK(verdicts[4]["pass"] == false);
  CHECK(verdicts[5]["pass"] == true);

  summary["first_kick"] = nullptr;  // no kick at all: its details are not judged
  verdicts = ks::judge(e, summary);
  CHECK(verdicts[1]["what"] == "first_kick");
  CHECK(verdicts[1]["pass"] == false);
  CHECK(verdicts.size() == 4);

  const ks::Expectation clean = ks::load_expectation(
      write_expectation(folder.path, "clean", {{"status", "completed"}, {"kick", false}}));
  CHECK(all_pass(
      ks::judge(clean, {{"status", "completed"}, {"first_kick", nullptr}, {"metrics", json::object()}})));
  CHECK_FALSE(all_pass(ks::judge(
      clean, {{"status", "completed"}, {"first_kick", {{"step", 3}}}, {"metrics", json::object()}})));
}

TEST_CASE("a bad expectation is refused with the JSON path of the bad field", "[check]") {
  TemporaryFolder folder("kickscope-check-bad");
  auto path_of = [&](const json& expect, const json& set = {{"end_time", 0.02}}) {
    try {
      ks::load_expectation(write_expectation(folder.path, "bad", expect, set));
    } catch (const ks::SceneError& error) {
      return error.path();
    }
    return std::string("accepted");
  };
  const std::string file = (folder.path / "bad.json").string() + ": ";
  CHECK(path_of({{"stats", "completed"}}) == file + "expect.stats");
  CHECK(path_of({{"metrics", {{"min_J", {0.5}}}}}) == file + "expect.metrics.min_J");
  CHECK(path_of({{"kick", {{"step", "soon"}}}}) == file + "expect.kick.step");
  CHECK(path_of({{"status", 3}}) == file + "expect.status");
  CHECK(path_of({{"status", "completed"}}, {{"solver.kernel", "cubic"}}) == file + "solver.kernel");
  CHECK(path_of({{"status", "completed"}}) == "accepted");
}

TEST_CASE("kickscope check runs the expectations and exits 1 naming the case and the metric that regressed",
          "[check]") {
  TemporaryFolder folder("kickscope-check-cli");
  const fs::path cases = folder.path / "cases";
  fs::create_directories(cases);
  write_expectation(cases, "holds",
                    {{"status", "completed"}, {"kick", false}, {"metrics", {{"min_J", {0.9, 1.1}}}}});
  write_expectation(cases, "regressed", {{"status", "completed"}, {"metrics", {{"min_J", {1.5, nullptr}}}}});
  auto check = [&](const std::string& paths, const std::string& name) {
    const fs::path log = folder.path / (name + ".log");
    const std::string command = ks_test::shell_quoted(KICKSCOPE_BINARY) + " check " + paths +
                                " --jobs 2 --out " + ks_test::shell_quoted((folder.path / name).string()) +
                                " > " + ks_test::shell_quoted(log.string()) + " 2>&1";
    const int status = std::system(command.c_str());
    REQUIRE(WIFEXITED(status));
    return std::pair{WEXITSTATUS(status), ks_test::read_text(log)};
  };
  const auto [passed, passed_output] = check(ks_test::shell_quoted((cases / "holds.json").string()), "one");
  INFO(passed_output);
  CHECK(passed == 0);
  const auto [failed, failed_output] = check(ks_test::shell_quoted(cases.string()), "both");
  INFO(failed_output);
  CHECK(failed == 1);
  CHECK(failed_output.find("REGRESSION regressed: metrics.min_J is 0.98") != std::string::npos);
  CHECK(failed_output.find("REGRESSION holds") == std::string::npos);
  const json report = json::parse(ks_test::read_text(folder.path / "both" / "check.json"));
  CHECK(report["failures"] == 1);
  CHECK(report["cases"][0]["name"] == "holds");
  CHECK(report["cases"][0]["pass"] == true);
  CHECK(report["cases"][1]["pass"] == false);

  // A full-tier expectation: left out of a folder's short tier, run when its file is named.
  const fs::path full = folder.path / "full";
  fs::create_directories(full);
  const fs::path full_file = write_expectation(full, "full_only", {{"status", "completed"}});
  json document = json::parse(ks_test::read_text(full_file));
  document["tier"] = "full";
  std::ofstream(full_file) << document.dump(2);
  const auto [skipped, skipped_output] = check(ks_test::shell_quoted(full.string()), "folder_short");
  INFO(skipped_output);
  CHECK(skipped == 0);
  CHECK(skipped_output.find("0 case(s)") != std::string::npos);
  const auto [named, named_output] = check(ks_test::shell_quoted(full_file.string()), "file_named");
  INFO(named_output);
  CHECK(named == 0);
  CHECK(named_output.find("1 case(s)") != std::string::npos);
  CHECK(named_output.find("full_only") != std::string::npos);

  const auto [refused, refused_output] =
      check(ks_test::shell_quoted((folder.path / "missing").string()), "none");
  CHECK(refused == 2);
}
