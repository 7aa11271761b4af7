#pragma once
// The diagnostics of every command: one spdlog logger whose lines go to the console (stderr) and, while a
// run or a replay goes on, to its log file (run.log, replay.log) with the same timestamps. A warning has a
// kind (an event's `probe.signal`, or what went wrong) and is counted by kind while a WarningCount lives,
// so that a run's summary.json says how often each warning came, as NairnMPM reports its warnings.
// Logging reads no simulation state and changes none.
#include <spdlog/spdlog.h>

#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace ks {

// --log-level and --quiet: lines at `level` and above are kept; under `quiet` the console shows errors
// only, while the log files still get every line at `level`.
struct LogSettings {
  spdlog::level::level_enum level = spdlog::level::info;
  bool quiet = false;
};

// The names --log-level takes, most verbose first: trace, debug, info, warn, error, off.
const std::vector<std::string>& log_level_names();
// One of log_level_names() as a level; std::invalid_argument for any other text.
spdlog::level::level_enum parse_log_level(std::string_view name);
// The name --log-level gives `level` (the inverse of parse_log_level).
const std::string& log_level_name(spdlog::level::level_enum level);

// Applies `settings` to the console and to the log files, open and to come. Until it is called the
// console shows info and above (a library user's program, the tests).
void configure_logging(const LogSettings& settings);
const LogSettings& logging_settings();

// The logger every diagnostic goes to.
spdlog::logger& logger();

// Whether a progress line (`\r`-rewritten, on a terminal) is on the console now: a log line clears it
// first, and the progress line is drawn again at its next update.
void set_progress_line_shown(bool shown);

// FILE gets every line logged while this lives, at the settings' level, with its date and time; flushed
// line by line, so that a run that dies keeps its log. `append` continues the file (a resumed run) rather
// than starting it anew. Throws spdlog::spdlog_ex when the file cannot be opened.
class LogFile {
 public:
  explicit LogFile(const std::filesystem::path& file, bool append = false);
  ~LogFile();
  LogFile(const LogFile&) = delete;
  LogFile& operator=(const LogFile&) = delete;

 private:
  std::shared_ptr<spdlog::sinks::sink> sink_;
};

// The warnings logged while this lives, by kind (nested counts each see every warning: a replay's and the
// run inside it).
class WarningCount {
 public:
  WarningCount();
  ~WarningCount();
  WarningCount(const WarningCount&) = delete;
  WarningCount& operator=(const WarningCount&) = delete;
  std::map<std::string, int> by_kind() const;
  int total() const;

 private:
  friend void count_warning(std::string_view kind);
  std::map<std::string, int> counts_;
};

// Counts a warning of `kind` in every WarningCount alive, without logging it.
void count_warning(std::string_view kind);

// Logs a warning of `kind` and counts it. Every warning goes through here (or count_warning, for a repeat
// logged at a lower level), so that none escapes the counts.
template <class... Args>
void warn(std::string_view kind, spdlog::format_string_t<Args...> format, Args&&... args) {
  count_warning(kind);
  logger().warn(format, std::forward<Args>(args)...);
}

}  // namespace ks
