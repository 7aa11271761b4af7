#include "probes/probe.h"

namespace ks {

nlohmann::json Event::to_json() const {
  return {{"step", step},   {"time", time},         {"probe", probe},    {"signal", signal},
          {"level", level}, {"severity", severity}, {"value", value},    {"threshold", threshold},
          {"where", where}, {"details", details},   {"message", message}};
}

}  // namespace ks
