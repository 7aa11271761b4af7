#pragma once
// The log's line for each event of a run as it is found: a kick or a fatal event at warn level every time
// (what a person watching the run wants to see at once), a probe's threshold warning at warn the first
// time of its kind and at debug after that. Each is counted as a warning of its kind, `probe.signal`
// (docs/files.md, summary.json's `warnings`).
#include <cstddef>
#include <set>
#include <string>

#include "probes/probe.h"

namespace ks {

class EventLines {
 public:
  // The log's events from `first` on were found by this run (a resumed run's earlier ones were reported
  // by the run that found them).
  explicit EventLines(std::size_t first = 0) : reported_(first) {}
  // Logs and counts the events of `log` not reported yet.
  void report_new(const EventLog& log);

 private:
  std::size_t reported_;
  std::set<std::string> kinds_seen_;
};

}  // namespace ks
