#pragma once
// `kickscope check`: fixes stay fixed. Each expectation file of cases/regression/ names a case, its --set
// values and what its run must show (README "Regression checks"): the status, a kick or none (with the
// step window and the hallmark a reproducing baseline must keep), bounds on metrics. The runs go as child
// processes, --jobs at a time; the verdict is every expectation against the run's summary.json.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace ks {

struct Expectation {
  std::filesystem::path file;
  std::string name, description, tier;  // tier: "short" (CI) or "full"
  std::filesystem::path case_file;      // resolved against the expectation's folder
  std::vector<std::string> overrides;   // the `set` values, as --set assignments
  nlohmann::json expect;                // {status, kick, metrics}
  bool named = false;                   // its file was named on the command line: runs whatever the tier
};

// Reads and validates one expectation file, and the scene it makes (SceneError: JSON path, expected,
// found).
Expectation load_expectation(const std::filesystem::path& file);

// The expectation files a check covers: files as given, folders' *.json, in name order.
std::vector<std::filesystem::path> expectation_files(const std::vector<std::filesystem::path>& paths);

// Every expectation against one run's summary: [{what, expected, found, pass}], in a fixed order.
nlohmann::json judge(const Expectation& expectation, const nlohmann::json& summary);

struct CheckOptions {
  std::filesystem::path out_dir;
  std::string tier = "short";  // "short": the short tier (and the files named); "full": every expectation
  int jobs = 1;
  int threads = 1;
};

// Runs the expectations of the tier, writes OUT/check.json and prints the table; returns 0 when every
// expectation holds, 1 when one does not (each failure named by case and metric on stderr).
int run_check(const std::vector<Expectation>& expectations, const CheckOptions& options);

}  // namespace ks
