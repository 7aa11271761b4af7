// Reports (reports/compare.h): report.json and report.md over real tiny runs and over hand-made summaries
// with a known answer (variants, baseline, survivors, Pareto sets, resolutions), determinism, bad input.
#include <sys/wait.h>

#include <catch2/catch.hpp>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "engine/scene/scene.h"
#include "image_files.h"
#include "reports/compare.h"
#include "reports/render.h"
#include "reports/report_error.h"
#include "run/run_case.h"
#include "support.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string read_text(const fs::path& file) {
  std::ifstream in(file);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

fs::path fresh_folder(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ks_test::unique_name(name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// A tiny real run of the dam break (0.02 s) into sweep/runs/NAME.
void tiny_run(const fs::path& sweep, const std::string& name, std::vector<std::string> overrides) {
  ks_test::SingleThread one_thread;
  overrides.push_back("end_time=0.02");
  overrides.push_back("output.checkpoint_interval=0");
  const ks::Scene scene = ks::load_scene(ks_test::case_path("dam_break"), overrides);
  ks::run_case(scene, {.out_dir = sweep / "runs" / name, .case_name = "dam_break", .threads = 1});
}

// A hand-made summary: the keys a report reads, a solver kernel to tell variants apart.
void fake_run(const fs::path& sweep, const std::string& name, const std::string& kernel, double wall,
              const json& error, const std::string& status = "completed") {
  const json summary = {
      {"case", "made-up"},
      {"scene",
       {{"name", "made-up"},
        {"domain", {{"size", {1.0, 2.0}}, {"cell_size", 0.01}}},
        {"solver", {{"kernel", kernel}}},
        {"end_time", 1.0}}},
      {"status", status},
      {"time", status == "completed" ? 1.0 : 0.5},
      {"steps", 100},
      {"wall_seconds", wall},
      {"particle_steps_per_second", 1e6 / wall},
      {"first_kick", nullptr},
      {"metrics", {{"hydrostatic_error_late", error}, {"checkerboard_index_late", nullptr}, {"min_J", 0.9}}}};
  fs::create_directories(sweep / "runs" / name);
  std::ofstream(sweep / "runs" / name / "summary.json") << summary.dump(2);
}

std::vector<std::string> names(const json& array, const char* key = nullptr) {
  std::vector<std::string> out;
  for (const json& item : array) out.push_back(key ? item[key].get<std::string>() : item.get<std::string>());
  return out;
}

}  // namespace

TEST_CASE("a report of tiny real runs names each variant, the survivors, the kicks and the resolutions",
          "[report]") {
  const fs::path sweep = fresh_folder("kickscope-report-real");
  tiny_run(sweep, "base", {});
  tiny_run(sweep, "gimp", {"solver.kernel=gimp"});
  tiny_run(sweep, "coarse", {"domain.cell_size=0.02"});
  tiny_run(sweep, "big_dt", {"solver.dt=0.002"});  // kicks at step 4, blows up at step 5: survived 0.008 s

  ks::render_run(sweep / "runs/big_dt", {false});  // report.md links to the pictures a run has

  const json report = ks::write_report({sweep}, sweep, {"", false});
  CHECK(report["format"] == "kickscope-report");
  CHECK(report["version"] == ks::kReportVersion);
  // base differs from each other run in one field, the others from one another in two.
  CHECK(report["baseline"]["run"] == "base");
  CHECK(names(report["runs"], "name") == std::vector<std::string>{"base", "big_dt", "coarse", "gimp"});
  const json& runs = report["runs"];
  CHECK(runs[0]["variant"] == json::object());
  CHECK(runs[1]["variant"] == json{{"solver.dt", 0.002}});
  CHECK(runs[2]["variant"] == json{{"domain.cell_size", 0.02}});
  CHECK(runs[3]["variant"] == json{{"solver.kernel", "gimp"}});
  CHECK(runs[1]["status"] == "blew-up");
  CHECK(runs[1]["first_kick"]["step"] == 4);
  CHECK(runs[1]["first_kick"].contains("centroid"));
  CHECK(runs[0]["first_kick"].is_null());
  CHECK(names(report["survived"]) == std::vector<std::string>{"base", "coarse", "gimp"});
  CHECK(runs[1]["metrics"]["time_survived"].get<double>() < 0.02);
  CHECK(runs[3]["against_baseline"]["min_J"]["baseline"] == runs[0]["metrics"]["min_J"]);
  CHECK(runs[0]["against_baseline"] == json::object());
  // The blown-up run ranks last whatever its speed.
  CHECK(report["ranking"].back() == "big_dt");
  REQUIRE(report["resolutions"].size() == 1);
  CHECK(names(report["resolutions"][0]["points"], "run") == std::vector<std::string>{"coarse", "base"});
  CHECK(report["resolutions"][0]["variant"] == json::object());

  const std::string md = read_text(sweep / "report.md");
  CHECK(md.find("| gimp | solver.kernel=gimp | completed | yes |") != std::string::npos);
  // The kick's picture is the first kick event's: kick-EEE-step-NNNNNNNNN.png, EEE its events.jsonl line.
  int kick_line = 0;
  {
    std::ifstream events(sweep / "runs/big_dt/events.jsonl");
    for (std::string line; std::getline(events, line) && json::parse(line)["level"] != "kick";) ++kick_line;
  }
  char kick_picture[64];
  std::snprintf(kick_picture, sizeof kick_picture, "runs/big_dt/render/kick-%03d-step-000000004.png",
                kick_line);
  CHECK(runs[1]["pictures"] ==
        json{{"animation", "runs/big_dt/render/run.gif"}, {"first_kick", std::string(kick_picture)}});
  CHECK(md.find("[animation](runs/big_dt/render/run.gif) [first_kick](" + std::string(kick_picture) +
                ") |") != std::string::npos);
  CHECK(md.find("| big_dt | solver.dt=0.002 | blew-up | no | 0.008 | t = 0.008 s (step 4) |") !=
        std::string::npos);
  CHECK(json::parse(read_text(sweep / "report.json")) == report);
  // Into a folder that does not exist yet, the links ("../runs/...") are found all the same.
  const json fresh = ks::write_report({sweep}, sweep / "fresh", {"", false});
  CHECK(fresh["runs"][1]["pictures"]["animation"] == "../runs/big_dt/render/run.gif");
  fs::remove_all(sweep);
}

TEST_CASE("a report is the same file on a rerun but for its timestamp", "[report]") {
  const fs::path sweep = fresh_folder("kickscope-report-rerun");
  fake_run(sweep, "a", "linear", 1.0, 0.5);
  fake_run(sweep, "b", "gimp", 2.0, 0.2);
  fake_run(sweep, "c", "bspline2", 3.0, nullptr);
  auto without_timestamp = [](std::string text, const std::string& key) {
    const std::size_t at = text.find(key);
    REQUIRE(at != std::string::npos);
    text.erase(at, text.find('\n', at) - at);
    return text;
  };
  ks::write_report({sweep}, sweep, {"", false});
  const std::string first_json = read_text(sweep / "report.json"), first_md = read_text(sweep / "report.md");
  ks::write_report({sweep}, sweep, {"", false});
  CHECK(without_timestamp(read_text(sweep / "report.json"), "\"generated_at\"") ==
        without_timestamp(first_json, "\"generated_at\""));
  CHECK(without_timestamp(read_text(sweep / "report.md"), "Generated") ==
        without_timestamp(first_md, "Generated"));
  fs::remove_all(sweep);
}

TEST_CASE("the Pareto set of wall time against an error holds the survivors no other run beats in both",
          "[report]") {
  const fs::path sweep = fresh_folder("kickscope-report-pareto");
  // (wall, error): d (0.5, 0.9), a (1, 0.5), b (2, 0.2) are the front; e (1, 0.6) loses to a, c (3, 0.3)
  // to b; f (4, 0.1) would join it but blew up; g has no value (null) and h none at all.
  fake_run(sweep, "a", "linear", 1.0, 0.5);
  fake_run(sweep, "b", "gimp", 2.0, 0.2);
  fake_run(sweep, "c", "bspline2", 3.0, 0.3);
  fake_run(sweep, "d", "bspline3", 0.5, 0.9);
  fake_run(sweep, "e", "linear", 1.0, 0.6);
  fake_run(sweep, "f", "gimp", 4.0, 0.1, "blew-up");
  fake_run(sweep, "g", "gimp", 0.1, nullptr);
  fake_run(sweep, "h", "gimp", 0.2, nullptr);
  {
    json summary = json::parse(read_text(sweep / "runs/h/summary.json"));
    summary["metrics"] = {{"surge_front_error", 0.05}};  // unknown to the table: an error by its name
    std::ofstream(sweep / "runs/h/summary.json") << summary.dump();
  }
  const json report = ks::build_report(ks::load_run_folders({sweep}), {"c", false}, sweep);
  CHECK(names(report["pareto"]["hydrostatic_error_late"], "run") == std::vector<std::string>{"d", "a", "b"});
  CHECK(names(report["pareto"]["surge_front_error"], "run") == std::vector<std::string>{"h"});
  CHECK(report["pareto"]["checkerboard_index_late"] == json::array());  // null everywhere
  CHECK(report["metrics"]["surge_front_error"]["error"] == true);
  CHECK(report["metrics"]["min_J"]["better"] == "higher");
  CHECK(names(report["survived"]) == std::vector<std::string>{"a", "b", "c", "d", "e", "g", "h"});
  CHECK(report["primary_error"] == "hydrostatic_error_late");
  // Survivors by the error (missing last, then by wall time), then the rest.
  CHECK(names(report["ranking"]) == std::vector<std::string>{"b", "c", "a", "e", "d", "g", "h", "f"});
  // Against the given baseline c (error 0.3): a's 0.5 is worse by 0.2, b's 0.2 better.
  const json& a = report["runs"][0]["against_baseline"]["hydrostatic_error_late"];
  CHECK(a["difference"].get<double>() == Approx(0.2));
  CHECK(a["verdict"] == "worse");
  CHECK(report["runs"][1]["against_baseline"]["hydrostatic_error_late"]["verdict"] == "better");
  CHECK(report["runs"][0]["variant"] == json{{"solver.kernel", "linear"}});
  CHECK(report["baseline"]["rule"] == "given (--baseline)");

  // The same runs through matplotlib: one panel an error some run has (two), side by side.
  ks::write_report({sweep}, sweep, {"c", true});
  CHECK(ks_test::png_size(sweep / "speed_error.png").width > 2 * 400);
  fs::remove_all(sweep);
}

TEST_CASE("a report refuses a folder without summary.json, an unknown baseline and two runs of one name",
          "[report]") {
  const fs::path sweep = fresh_folder("kickscope-report-bad");
  fake_run(sweep, "a", "linear", 1.0, 0.5);
  fs::create_directories(sweep / "empty");
  REQUIRE_THROWS_AS(ks::load_run_folders({sweep / "empty"}), ks::ReportInputError);
  REQUIRE_THROWS_WITH(ks::load_run_folders({sweep / "empty"}), Catch::Contains("no summary.json"));
  fs::create_directories(sweep / "not_a_run");
  std::ofstream(sweep / "not_a_run" / "summary.json") << R"({"status": "completed"})";
  REQUIRE_THROWS_WITH(ks::load_run_folders({sweep / "not_a_run"}),
                      Catch::Contains("expected a run's summary with `scene`"));
  REQUIRE_THROWS_WITH(ks::build_report(ks::load_run_folders({sweep}), {"zz", false}, sweep),
                      Catch::Contains("--baseline zz: no such run (the runs: a)"));
  REQUIRE_THROWS_WITH(ks::load_run_folders({sweep, sweep / "runs/a"}),
                      Catch::Contains("two runs are named 'a'"));

  // The command: exit code 2, a message, and no report written.
  const fs::path log = sweep / "console.log";
  const std::string command = std::string(KICKSCOPE_BINARY) + " compare " + (sweep / "empty").string() +
                              " > " + log.string() + " 2>&1";
  const int status = std::system(command.c_str());
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 2);
  CHECK(read_text(log).find("no summary.json and no runs/*/summary.json") != std::string::npos);
  CHECK_FALSE(fs::exists(sweep / "empty" / "report.json"));
  fs::remove_all(sweep);
}

TEST_CASE("a report ranks by the case's own reference error when every run has it", "[report]") {
  const fs::path sweep = fresh_folder("kickscope-report-reference");
  fake_run(sweep, "a", "linear", 1.0, 0.1);
  fake_run(sweep, "b", "gimp", 2.0, 0.2);
  for (const auto& [name, front_error] : {std::pair{"a", 0.4}, std::pair{"b", 0.3}}) {
    json summary = json::parse(read_text(sweep / "runs" / name / "summary.json"));
    summary["metrics"]["surge_front_error"] = front_error;
    std::ofstream(sweep / "runs" / name / "summary.json") << summary.dump();
  }
  const json report = ks::build_report(ks::load_run_folders({sweep}), {"a", false}, sweep);
  CHECK(report["primary_error"] == "surge_front_error");
  CHECK(names(report["ranking"]) == std::vector<std::string>{"b", "a"});
  fs::remove_all(sweep);
}
