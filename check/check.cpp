#include "check/check.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <optional>

#include "engine/core/errors.h"
#include "engine/core/json_input.h"
#include "engine/scene/scene.h"
#include "io/output_path.h"
#include "io/summary.h"
#include "log/log.h"
#include "sweep/run_process.h"
#include "sweep/sweep_matrix.h"

namespace ks {
namespace {

using nlohmann::json;

// A [min, max] window of numbers (either may be null: unbounded).
void require_window(const json& window, const std::string& at) {
  require(window.is_array() && window.size() == 2 &&
              std::all_of(window.begin(), window.end(),
                          [](const json& v) { return v.is_number() || v.is_null(); }),
          at, "[min, max] (numbers, or null for no bound)", window);
}

void validate_expect(const json& expect) {
  require(expect.is_object(), "expect", "an object with status, kick and metrics", expect);
  require_known_keys(expect, "expect", {"status", "kick", "metrics"});
  if (expect.contains("status")) {
    const json& status = expect["status"];
    const bool strings = status.is_string() || (status.is_array() && !status.empty() &&
                                                std::all_of(status.begin(), status.end(),
                                                            [](const json& s) { return s.is_string(); }));
    require(strings, "expect.status", "a status or a list of them (completed, kicked, blew-up)", status);
  }
  if (expect.contains("kick")) {
    const json& kick = expect["kick"];
    require(kick.is_boolean() || kick.is_object(), "expect.kick",
            "false (no kick), true (some kick) or {step, time, hallmark}", kick);
    if (kick.is_object()) {
      require_known_keys(kick, "expect.kick", {"step", "time", "hallmark"});
      for (const char* window : {"step", "time"})
        if (kick.contains(window)) require_window(kick[window], std::string("expect.kick.") + window);
      if (kick.contains("hallmark"))
        require(kick["hallmark"].is_boolean(), "expect.kick.hallmark", "true or false", kick["hallmark"]);
    }
  }
  if (expect.contains("metrics")) {
    require(expect["metrics"].is_object(), "expect.metrics", "an object {metric: [min, max]}",
            expect["metrics"]);
    for (const auto& [name, window] : expect["metrics"].items())
      require_window(window, "expect.metrics." + name);
  }
}

std::string text_of(const json& value) {
  if (value.is_null()) return "none";
  if (value.is_number_float()) return fmt::format("{:.4g}", value.get<double>());
  return value.is_string() ? value.get<std::string>() : value.dump();
}

json window_text(const json& window) {
  return fmt::format("[{}, {}]", window[0].is_null() ? "-inf" : text_of(window[0]),
                     window[1].is_null() ? "inf" : text_of(window[1]));
}

bool inside(const json& value, const json& window) {
  if (!value.is_number()) return false;
  const double v = value.get<double>();
  return (window[0].is_null() || v >= window[0].get<double>()) &&
         (window[1].is_null() || v <= window[1].get<double>());
}

json verdict(const std::string& what, const json& expected, const json& found, bool pass) {
  return {{"what", what}, {"expected", expected}, {"found", found}, {"pass", pass}};
}

}  // namespace

Expectation load_expectation(const std::filesystem::path& file) {
  const json document = read_json_file(file);
  try {
    require(document.is_object(), "", "an expectation object", document);
    require_known_keys(document, "", {"name", "description", "case", "set", "tier", "expect"});
    for (const char* text : {"name", "description", "tier"})
      if (document.contains(text)) require(document[text].is_string(), text, "a string", document[text]);
    Expectation e;
    e.file = file;
    e.name = document.value("name", file.stem().string());
    require_output_name(e.name, "name");  // the run's folder under --out, which check clears first
    e.description = document.value("description", "");
    require(document.contains("case") && document["case"].is_string(), "case",
            "the scene's file, relative to the expectation", document.value("case", json("missing")));
    e.case_file = (file.parent_path() / document["case"].get<std::string>()).lexically_normal();
    require(std::filesystem::is_regular_file(e.case_file), "case", "an existing scene file",
            json(e.case_file.string()));
    if (document.contains("set")) e.overrides = set_assignments(document["set"], "set");
    e.tier = document.value("tier", "short");
    require(e.tier == "short" || e.tier == "full", "tier", "short (CI) or full", json(e.tier));
    require(document.contains("expect"), "expect", "what the run must show", json("missing"));
    e.expect = document["expect"];
    validate_expect(e.expect);
    load_scene(e.case_file, e.overrides);  // a bad --set fails now, before anything runs
    return e;
  } catch (const SceneError& error) {
    throw SceneError(fmt::format("{}: {}", file.string(), error.path()), error.expected(), error.found());
  }
}

std::vector<std::filesystem::path> expectation_files(const std::vector<std::filesystem::path>& paths) {
  std::vector<std::filesystem::path> files;
  for (const std::filesystem::path& path : paths) {
    if (!std::filesystem::is_directory(path)) {
      files.push_back(path);
      continue;
    }
    std::vector<std::filesystem::path> found;
    for (const auto& entry : std::filesystem::directory_iterator(path))
      if (entry.is_regular_file() && entry.path().extension() == ".json") found.push_back(entry.path());
    std::sort(found.begin(), found.end());
    files.insert(files.end(), found.begin(), found.end());
  }
  return files;
}

json judge(const Expectation& expectation, const json& summary) {
  json verdicts = json::array();
  const json& expect = expectation.expect;
  if (expect.contains("status")) {
    const json allowed = expect["status"].is_string() ? json::array({expect["status"]}) : expect["status"];
    const json& status = summary["status"];
    verdicts.push_back(verdict("status", allowed, status,
                               std::find(allowed.begin(), allowed.end(), status) != allowed.end()));
  }
  if (expect.contains("kick")) {
    const json& wanted = expect["kick"];
    const json& kick = summary["first_kick"];
    const json found_step = kick.is_object() ? kick["step"] : json(nullptr);
    if (wanted.is_boolean()) {
      verdicts.push_back(verdict("first_kick", wanted.get<bool>() ? "a kick" : "none", found_step,
                                 kick.is_object() == wanted.get<bool>()));
    } else {
      verdicts.push_back(verdict("first_kick", "a kick", found_step, kick.is_object()));
      if (kick.is_object()) {
        for (const char* window : {"step", "time"})
          if (wanted.contains(window))
            verdicts.push_back(verdict(std::string("first_kick.") + window, window_text(wanted[window]),
                                       kick[window], inside(kick[window], wanted[window])));
        if (wanted.contains("hallmark"))
          verdicts.push_back(verdict("first_kick.hallmark", wanted["hallmark"], kick["hallmark"],
                                     kick["hallmark"] == wanted["hallmark"]));
      }
    }
  }
  if (expect.contains("metrics"))
    for (const auto& [name, window] : expect["metrics"].items()) {
      const json value = summary["metrics"].value(name, json(nullptr));
      verdicts.push_back(verdict("metrics." + name, window_text(window), value, inside(value, window)));
    }
  return verdicts;
}

int run_check(const std::vector<Expectation>& all, const CheckOptions& options) {
  std::vector<const Expectation*> chosen;
  for (const Expectation& e : all)
    if (options.tier == "full" || e.tier == "short" || e.named) chosen.push_back(&e);
  std::filesystem::create_directories(options.out_dir);
  // One child `kickscope run` per expectation, as a sweep runs them.
  std::vector<SweepMatrix> matrices(chosen.size());
  std::vector<SweepRun> runs(chosen.size());
  for (std::size_t k = 0; k < chosen.size(); ++k) {
    matrices[k].case_file = chosen[k]->case_file;
    runs[k].name = chosen[k]->name;
    runs[k].overrides = chosen[k]->overrides;
  }
  std::vector<std::size_t> order(chosen.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::vector<std::optional<RunProcessOutcome>> outcomes(chosen.size());
  run_children(
      order, options.jobs,
      [&](std::size_t k) {
        return RunProcess(matrices[k], runs[k], options.out_dir / chosen[k]->name, options.threads);
      },
      [&](std::size_t k, const RunProcessOutcome& outcome) { outcomes[k] = outcome; }, [](bool) {});

  json results = json::array();
  int failures = 0;
  std::printf("kickscope check  %zu case(s), tier %s, in %s\n", chosen.size(), options.tier.c_str(),
              options.out_dir.string().c_str());
  for (std::size_t k = 0; k < chosen.size(); ++k) {
    const Expectation& e = *chosen[k];
    const std::filesystem::path summary_file = options.out_dir / e.name / "summary.json";
    json verdicts;
    std::ifstream in(summary_file);
    const json summary = in ? json::parse(in, nullptr, false) : json(nullptr);
    if (!summary.is_object())
      verdicts = json::array({verdict(
          "summary.json", "written", fmt::format("none (run exit code {})", outcomes[k]->exit_code), false)});
    else
      verdicts = judge(e, summary);
    const bool pass =
        std::all_of(verdicts.begin(), verdicts.end(), [](const json& v) { return v["pass"] == true; });
    failures += pass ? 0 : 1;
    std::printf("  %-4s %-40s %6.1f s", pass ? "ok" : "FAIL", e.name.c_str(), outcomes[k]->wall_seconds);
    for (const json& v : verdicts)
      std::printf("  %s%s %s", v["pass"] == true ? "" : "!", v["what"].get<std::string>().c_str(),
                  text_of(v["found"]).c_str());
    std::printf("\n");
    for (const json& v : verdicts)
      if (v["pass"] != true)
        logger().error("check: REGRESSION {}: {} is {}, expected {} ({})", e.name,
                       v["what"].get<std::string>(), text_of(v["found"]), text_of(v["expected"]),
                       e.file.string());
    results.push_back({{"name", e.name},
                       {"file", e.file.string()},
                       {"tier", e.tier},
                       {"pass", pass},
                       {"wall_seconds", outcomes[k]->wall_seconds},
                       {"verdicts", verdicts}});
  }
  write_json_file(options.out_dir / "check.json",
                  {{"tier", options.tier}, {"cases", results}, {"failures", failures}});
  std::printf("kickscope check  %zu passed, %d failed\n", chosen.size() - failures, failures);
  return failures == 0 ? 0 : 1;
}

}  // namespace ks
