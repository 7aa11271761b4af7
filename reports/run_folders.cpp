#include "reports/run_folders.h"

#include <fmt/format.h>

#include <algorithm>
#include <fstream>

#include "engine/core/errors.h"
#include "engine/core/json_input.h"
#include "reports/report_error.h"

namespace ks {

nlohmann::json read_run_summary(const std::filesystem::path& run_dir) {
  const std::filesystem::path file = run_dir / "summary.json";
  if (!std::filesystem::is_regular_file(file))
    throw ReportInputError(
        fmt::format("{}: no summary.json (expected a run folder of `kickscope run`)", run_dir.string()));
  nlohmann::json summary;
  try {
    summary = read_json_file(file);
  } catch (const SceneError& error) {
    throw ReportInputError(fmt::format("{}: not a summary: {}", file.string(), error.what()));
  }
  // What every report and picture reads without looking twice.
  if (!summary.is_object() || !summary.contains("scene") || !summary["scene"].is_object() ||
      !summary["scene"].contains("domain") || !summary.contains("status") || !summary["status"].is_string())
    throw ReportInputError(
        fmt::format("{}: expected a run's summary with `scene` (with `domain`) and `status`", file.string()));
  return summary;
}

std::vector<RunFolder> load_run_folders(const std::vector<std::filesystem::path>& paths) {
  std::vector<RunFolder> runs;
  auto add = [&](const std::filesystem::path& dir) {
    const std::filesystem::path normal = dir.lexically_normal();
    std::string name = (normal.has_filename() ? normal : normal.parent_path()).filename().string();
    runs.push_back({std::move(name), dir, read_run_summary(dir)});
  };
  for (const std::filesystem::path& path : paths) {
    if (std::filesystem::exists(path / "summary.json")) {
      add(path);
      continue;
    }
    std::vector<std::filesystem::path> found;
    if (std::filesystem::is_directory(path / "runs"))
      for (const auto& entry : std::filesystem::directory_iterator(path / "runs"))
        if (std::filesystem::exists(entry.path() / "summary.json")) found.push_back(entry.path());
    if (found.empty())
      throw ReportInputError(fmt::format(
          "{}: no summary.json and no runs/*/summary.json (expected a run folder or a sweep folder)",
          path.string()));
    std::sort(found.begin(), found.end());  // directory order is the file system's, not ours
    for (const auto& dir : found) add(dir);
  }
  std::sort(runs.begin(), runs.end(), [](const RunFolder& a, const RunFolder& b) { return a.name < b.name; });
  for (std::size_t i = 1; i < runs.size(); ++i)
    if (runs[i].name == runs[i - 1].name)
      throw ReportInputError(fmt::format("two runs are named '{}' ({} and {}): a report names runs by folder",
                                         runs[i].name, runs[i - 1].dir.string(), runs[i].dir.string()));
  return runs;
}

}  // namespace ks
