#pragma once
// `kickscope compare DIR...` and the end of a sweep: report.json (schema in the README, "report.json"),
// report.md and, through matplotlib, speed_error.png, from the summaries of many runs.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "reports/run_folders.h"

namespace ks {

inline constexpr int kReportVersion = 1;

struct ReportOptions {
  std::string baseline;  // a run's name; empty: the run whose scene differs least from all the others
  bool plots = true;     // also draw speed_error.png (needs python3 with matplotlib)
};

// The content of report.json without its timestamp; `out_dir` is where it goes (run folders are named
// relative to it). Throws ReportInputError for an unknown baseline or no runs.
nlohmann::json build_report(const std::vector<RunFolder>& runs, const ReportOptions& options,
                            const std::filesystem::path& out_dir);

// report.md: the tables of a report, sorted by what matters, with links to the pictures.
std::string report_markdown(const nlohmann::json& report);

// Reads the runs under `run_dirs` (run folders or sweep folders), writes OUT/report.json, OUT/report.md and
// (with options.plots) OUT/speed_error.png, and returns the report. Throws ReportInputError for bad input
// (nothing written), IoError when an output cannot be written, PlotError when the plot fails.
nlohmann::json write_report(const std::vector<std::filesystem::path>& run_dirs,
                            const std::filesystem::path& out_dir, const ReportOptions& options);

}  // namespace ks
