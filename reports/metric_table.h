#pragma once
// What a report knows about the metrics of summary.json: which way is better, the unit, and whether the
// metric is an error (a candidate axis against wall time for the Pareto sets). Unknown metrics are
// reported too: a name with "_error" or "_index" in it counts as an error (lower is better), any other
// has no direction.
#include <string>

namespace ks {

enum class Better { lower, higher, none };

struct MetricInfo {
  Better better = Better::none;
  std::string unit;
  bool is_error = false;
  std::string meaning;
};

MetricInfo metric_info(const std::string& name);
const char* to_string(Better);

}  // namespace ks
