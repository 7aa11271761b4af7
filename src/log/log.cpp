#include "log/log.h"

#include <spdlog/pattern_formatter.h>
#include <spdlog/sinks/base_sink.h>
#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/sinks/dist_sink.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <mutex>
#include <numeric>
#include <stdexcept>

namespace ks {
namespace {

// The console's lines: the time of day, the level, the message; the log files add the date.
constexpr const char* kConsolePattern = "[%H:%M:%S.%e] [%^%l%$] %v";
constexpr const char* kFilePattern = "[%Y-%m-%d %H:%M:%S.%e] [%l] %v";

std::atomic<bool> progress_line_shown{false};

// stderr, with the level coloured on a terminal, clearing a shown progress line before each line.
class ConsoleSink final : public spdlog::sinks::base_sink<std::mutex> {
 public:
  ConsoleSink() : colour_(isatty(fileno(stderr)) != 0) {}

 protected:
  void sink_it_(const spdlog::details::log_msg& message) override {
    spdlog::memory_buf_t text;
    formatter_->format(message, text);
    if (progress_line_shown) std::fputs("\r\033[K", stderr);
    const char* colour = message.level >= spdlog::level::err    ? "\033[31m"
                         : message.level == spdlog::level::warn ? "\033[33m"
                                                                : nullptr;
    if (colour_ && colour && message.color_range_end > message.color_range_start) {
      std::fwrite(text.data(), 1, message.color_range_start, stderr);
      std::fputs(colour, stderr);
      std::fwrite(text.data() + message.color_range_start, 1,
                  message.color_range_end - message.color_range_start, stderr);
      std::fputs("\033[0m", stderr);
      std::fwrite(text.data() + message.color_range_end, 1, text.size() - message.color_range_end, stderr);
    } else {
      std::fwrite(text.data(), 1, text.size(), stderr);
    }
    std::fflush(stderr);
  }
  void flush_() override { std::fflush(stderr); }

 private:
  bool colour_;
};

struct Logging {
  LogSettings settings;
  std::shared_ptr<ConsoleSink> console = std::make_shared<ConsoleSink>();
  std::shared_ptr<spdlog::sinks::dist_sink_mt> files = std::make_shared<spdlog::sinks::dist_sink_mt>();
  std::shared_ptr<spdlog::logger> logger;
  std::mutex counts_mutex;
  std::vector<WarningCount*> counts;  // those alive, oldest first

  Logging() {
    console->set_pattern(kConsolePattern);
    logger = std::make_shared<spdlog::logger>("kickscope", spdlog::sinks_init_list{console, files});
    logger->flush_on(spdlog::level::trace);
    apply(settings);
  }
  void apply(const LogSettings& chosen) {
    settings = chosen;
    console->set_level(chosen.quiet ? std::max(chosen.level, spdlog::level::err) : chosen.level);
    files->set_level(chosen.level);
    logger->set_level(chosen.level);
  }
};

Logging& logging() {
  static Logging instance;
  return instance;
}

}  // namespace

const std::vector<std::string>& log_level_names() {
  static const std::vector<std::string> names = {"trace", "debug", "info", "warn", "error", "off"};
  return names;
}

// The levels of log_level_names(), in its order.
constexpr spdlog::level::level_enum kLevels[] = {spdlog::level::trace, spdlog::level::debug,
                                                 spdlog::level::info,  spdlog::level::warn,
                                                 spdlog::level::err,   spdlog::level::off};

spdlog::level::level_enum parse_log_level(std::string_view name) {
  const std::vector<std::string>& names = log_level_names();
  const auto it = std::find(names.begin(), names.end(), name);
  if (it == names.end())
    throw std::invalid_argument("log level: expected one of trace, debug, info, warn, error, off, found " +
                                std::string(name));
  return kLevels[it - names.begin()];
}

const std::string& log_level_name(spdlog::level::level_enum level) {
  const auto it = std::find(std::begin(kLevels), std::end(kLevels), level);
  return log_level_names()[it == std::end(kLevels) ? 4 : it - std::begin(kLevels)];  // critical: error
}

void configure_logging(const LogSettings& settings) {
  logging().apply(settings);
}

const LogSettings& logging_settings() {
  return logging().settings;
}

spdlog::logger& logger() {
  return *logging().logger;
}

void set_progress_line_shown(bool shown) {
  progress_line_shown = shown;
}

LogFile::LogFile(const std::filesystem::path& file, bool append)
    : sink_(std::make_shared<spdlog::sinks::basic_file_sink_mt>(file.string(), !append)) {
  sink_->set_pattern(kFilePattern);
  logging().files->add_sink(sink_);
}

LogFile::~LogFile() {
  logging().files->remove_sink(sink_);
}

WarningCount::WarningCount() {
  Logging& l = logging();
  const std::lock_guard lock(l.counts_mutex);
  l.counts.push_back(this);
}

WarningCount::~WarningCount() {
  Logging& l = logging();
  const std::lock_guard lock(l.counts_mutex);
  l.counts.erase(std::find(l.counts.begin(), l.counts.end(), this));
}

std::map<std::string, int> WarningCount::by_kind() const {
  const std::lock_guard lock(logging().counts_mutex);
  return counts_;
}

int WarningCount::total() const {
  const std::lock_guard lock(logging().counts_mutex);
  return std::accumulate(counts_.begin(), counts_.end(), 0,
                         [](int sum, const auto& kind) { return sum + kind.second; });
}

void count_warning(std::string_view kind) {
  Logging& l = logging();
  const std::lock_guard lock(l.counts_mutex);
  for (WarningCount* count : l.counts) ++count->counts_[std::string(kind)];
}

}  // namespace ks
