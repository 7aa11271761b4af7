#pragma once
// events.jsonl, one event a line (docs/files.md), written as the events come and flushed, so that a run
// killed mid-way keeps them.
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <optional>
#include <vector>

#include "probes/probe.h"

namespace ks {

class EventFile {
 public:
  // Starts the file, or, resuming after `last_step`, keeps the events up to that step (kept()); a last
  // line cut short by a killed run is dropped. Throws IoError.
  EventFile(const std::filesystem::path& file, std::optional<std::int64_t> last_step);
  const std::vector<Event>& kept() const { return kept_; }
  // Writes the log's events not written yet (their log lines are EventLines'). Throws IoError.
  void write_new(const EventLog& log);
  // The file (a checkpoint is written only once it is synced to the disk: io/atomic_file.h's sync_file).
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  std::ofstream out_;
  std::vector<Event> kept_;
  std::size_t written_ = 0;
};

}  // namespace ks
