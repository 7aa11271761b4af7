#include "run/event_lines.h"

#include "log/log.h"

namespace ks {

void EventLines::report_new(const EventLog& log) {
  for (; reported_ < log.size(); ++reported_) {
    const Event& e = log.events()[reported_];
    const std::string kind = e.probe + "." + e.signal;
    const bool first_of_kind = kinds_seen_.insert(kind).second;
    if (e.level == "kick" || e.level == "fatal") {
      warn(kind, "step {}, t = {:.5f} s: {}", e.step, e.time, e.message);
    } else if (first_of_kind) {
      warn(kind,
           "step {}, t = {:.5f} s: {} ({}: the first of its kind; the others are logged at debug level)",
           e.step, e.time, e.message, kind);
    } else {
      count_warning(kind);
      logger().debug("step {}, t = {:.5f} s: {} ({})", e.step, e.time, e.message, kind);
    }
  }
}

}  // namespace ks
