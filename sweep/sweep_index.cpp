#include "sweep/sweep_index.h"

#include <fmt/format.h>

#include <fstream>
#include <map>

#include "io/io_error.h"
#include "io/summary.h"
#include "log/log.h"

namespace ks {
namespace {

using nlohmann::json;

// How a finished run ended, from its summary.json (`kickscope run` writes it whole, by a rename, only at
// the end): its status, empty when the summary is not a finished run's, and the step of its first kick.
struct FinishedRun {
  std::string status;
  json first_kick_step;  // null when the run had no kick
};

FinishedRun finished_run(const std::filesystem::path& summary_file, const std::string& key) {
  std::ifstream in(summary_file);
  if (!in) return {};
  const json summary = json::parse(in, nullptr, /*allow_exceptions=*/false);
  if (summary.is_discarded() || !summary.contains("scene") || !summary.contains("status")) return {};
  if (scene_key(summary["scene"]) != key) return {};
  const json kick = summary.value("first_kick", json());
  return {summary["status"].get<std::string>(), kick.is_object() ? kick.value("step", json()) : json()};
}

std::string duration_text(double seconds) {
  if (seconds < 60) return fmt::format("{:.0f} s", seconds);
  if (seconds < 3600)
    return fmt::format("{:.0f} min {:.0f} s", std::floor(seconds / 60), std::fmod(seconds, 60));
  return fmt::format("{:.0f} h {:.0f} min", std::floor(seconds / 3600), std::fmod(seconds, 3600) / 60);
}

}  // namespace

SweepIndex::SweepIndex(const SweepMatrix& matrix, const std::filesystem::path& out_dir, json execution)
    : matrix_(matrix), out_dir_(out_dir), execution_(std::move(execution)) {
  std::error_code error;
  std::filesystem::create_directories(out_dir_ / "runs", error);
  if (error) throw IoError("cannot create " + (out_dir_ / "runs").string() + ": " + error.message());
  // A reused run keeps what the earlier sweep recorded of its process (exit code, wall time).
  std::ifstream earlier_file(out_dir_ / "sweep.json");
  const json earlier = earlier_file ? json::parse(earlier_file, nullptr, false) : json();
  std::map<std::string, json> earlier_runs;
  if (earlier.is_object() && earlier.contains("runs") && earlier["runs"].is_array())
    for (const json& entry : earlier["runs"])
      if (entry.contains("name") && entry["name"].is_string()) earlier_runs[entry["name"]] = entry;
  for (std::size_t r = 0; r < matrix.runs.size(); ++r) {
    const SweepRun& run = matrix.runs[r];
    const std::string summary = "runs/" + run.name + "/summary.json";
    const FinishedRun finished = finished_run(out_dir_ / summary, run.key);
    const std::string& status = finished.status;
    json entry = {{"name", run.name},
                  {"variant", run.variant},
                  {"key", run.key},
                  {"status", status.empty() ? "pending" : status},
                  {"first_kick_step", finished.first_kick_step},
                  {"summary", status.empty() ? json() : json(summary)},
                  {"log", "runs/" + run.name + "/console.log"},
                  {"reused", !status.empty()},
                  {"exit_code", json()},
                  {"signal", json()},
                  {"wall_seconds", json()}};
    if (status.empty()) {
      to_run_.push_back(r);
    } else {
      ++reused_;
      const auto before = earlier_runs.find(run.name);
      if (before != earlier_runs.end() && before->second.value("key", "") == run.key)
        for (const char* field : {"exit_code", "signal", "wall_seconds"})
          if (before->second.contains(field)) entry[field] = before->second[field];
    }
    runs_.push_back(std::move(entry));
  }
}

std::filesystem::path SweepIndex::run_dir(std::size_t run) const {
  return out_dir_ / "runs" / matrix_.runs[run].name;
}

void SweepIndex::started(std::size_t run) {
  runs_[run]["status"] = "running";
  logger().debug("sweep: run {} started ({}/console.log)", matrix_.runs[run].name, run_dir(run).string());
}

void SweepIndex::finished(std::size_t run, const RunProcessOutcome& outcome) {
  json& entry = runs_[run];
  const std::string summary = "runs/" + matrix_.runs[run].name + "/summary.json";
  const FinishedRun finished =
      outcome.exit_code == 0 ? finished_run(out_dir_ / summary, matrix_.runs[run].key) : FinishedRun{};
  const std::string& status = finished.status;
  entry["status"] = status.empty() ? "failed" : status;
  entry["first_kick_step"] = finished.first_kick_step;
  entry["summary"] = status.empty() ? json() : json(summary);
  entry["exit_code"] = outcome.signal == 0 ? json(outcome.exit_code) : json();
  entry["signal"] = outcome.signal == 0 ? json() : json(outcome.signal);
  entry["wall_seconds"] = outcome.wall_seconds;
  run_seconds_ += outcome.wall_seconds;
  ++runs_finished_;
  if (status.empty())
    warn("sweep.run_failed", "sweep: run {} failed ({}; see {}/console.log)", matrix_.runs[run].name,
         outcome.signal ? fmt::format("signal {}", outcome.signal)
                        : fmt::format("exit code {}", outcome.exit_code),
         run_dir(run).string());
  else
    logger().debug("sweep: run {} finished: {} in {:.1f} s", matrix_.runs[run].name, status,
                   outcome.wall_seconds);
}

std::size_t SweepIndex::count(const std::string& status) const {
  std::size_t n = 0;
  for (const json& entry : runs_) n += entry["status"] == status;
  return n;
}

std::size_t SweepIndex::completed_with_kick() const {
  std::size_t n = 0;
  for (const json& entry : runs_) n += entry["status"] == "completed" && !entry["first_kick_step"].is_null();
  return n;
}

void SweepIndex::write(bool now) {
  const auto clock = std::chrono::steady_clock::now();
  if (!now && clock - last_write_ < std::chrono::seconds(1)) return;
  last_write_ = clock;
  json counts = {{"runs", runs_.size()}, {"excluded", matrix_.excluded}, {"reused", reused_}};
  for (const char* status : {"completed", "kicked", "blew-up", "failed", "running", "pending"})
    counts[status] = count(status);
  counts["completed_with_kick"] = completed_with_kick();
  const json index = {
      {"format", "kickscope-sweep"},
      {"format_version", 1},
      {"matrix", matrix_.file.string()},
      {"case", matrix_.case_file.string()},
      {"set", matrix_.document.contains("set") ? matrix_.document["set"] : json::object()},
      {"axes", matrix_.document["axes"]},
      {"exclude", matrix_.document.contains("exclude") ? matrix_.document["exclude"] : json::array()},
      {"execution", execution_},
      {"wall_seconds", std::chrono::duration<double>(clock - start_).count()},
      {"counts", counts},
      {"runs", runs_}};
  write_json_file(out_dir_ / "sweep.json", index);
}

std::string SweepIndex::progress(int parallel_runs) const {
  const std::size_t failed = count("failed"), running = count("running"), pending = count("pending");
  const std::size_t done = runs_.size() - failed - running - pending;
  std::string eta = "ETA -";
  if (runs_finished_ > 0) {
    const double mean = run_seconds_ / static_cast<double>(runs_finished_);
    eta = "ETA " + duration_text(mean * static_cast<double>(pending + running) / std::max(parallel_runs, 1));
  }
  return fmt::format("sweep  {}/{} done ({} reused), {} running, {} failed, {}", done, runs_.size(), reused_,
                     running, failed, eta);
}

int SweepIndex::exit_code() const {
  return count("failed") > 0 ? 1 : 0;
}

std::size_t SweepIndex::summaries() const {
  return count("completed") + count("kicked") + count("blew-up");
}

std::string SweepIndex::closing_line() const {
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  return fmt::format(
      "kickscope sweep  {} runs ({} excluded): {} completed ({} of them with a kick), {} kicked, "
      "{} blew up, {} failed; {} reused; {:.1f} s; index in {}\n",
      runs_.size(), matrix_.excluded, count("completed"), completed_with_kick(), count("kicked"),
      count("blew-up"), count("failed"), reused_, wall, (out_dir_ / "sweep.json").string());
}

}  // namespace ks
