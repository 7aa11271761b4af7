#pragma once
// The runs a report reads: run folders (DIR/summary.json) and sweep folders (DIR/runs/*/summary.json).
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace ks {

struct RunFolder {
  std::string name;           // the folder's name, unique among the runs of one report
  std::filesystem::path dir;  // as given (or found under a sweep folder)
  nlohmann::json summary;     // summary.json
};

// Every run under `paths`, sorted by name. Throws ReportInputError for a path that is neither a run folder
// nor a folder with runs/*/summary.json, for an unreadable summary, and for two runs of the same name.
std::vector<RunFolder> load_run_folders(const std::vector<std::filesystem::path>& paths);

// Reads a run folder's summary.json; throws ReportInputError when there is none or it is not JSON.
nlohmann::json read_run_summary(const std::filesystem::path& run_dir);

}  // namespace ks
