#include "probes/probe.h"

namespace ks {

nlohmann::json Event::to_json() const {
  return {{"step", step},   {"time", time},         {"probe", probe},    {"signal", signal},
          {"level", level}, {"severity", severity}, {"value", value},    {"threshold", threshold},
          {"where", where}, {"details", details},   {"message", message}};
}

Event Event::from_json(const nlohmann::json& json) {
  Event e;
  e.step = json.at("step"), e.time = json.at("time");
  e.probe = json.at("probe"), e.signal = json.at("signal"), e.level = json.at("level");
  e.severity = json.at("severity"), e.value = json.at("value"), e.threshold = json.at("threshold");
  e.where = json.at("where"), e.details = json.at("details"), e.message = json.at("message");
  return e;
}

}  // namespace ks
