#include "reports/metric_table.h"

#include <map>

namespace ks {

namespace {

// The metrics of summary.json (src/run/run_case.cpp and src/run/run_metrics.h) and the run-level numbers
// a report adds (wall_seconds, particle_steps_per_second).
const std::map<std::string, MetricInfo>& known_metrics() {
  static const std::map<std::string, MetricInfo> table = {
      {"time_survived",
       {Better::higher, "s", false, "simulated time before a blow-up (the end time if none)"}},
      {"energy_budget_error", {Better::lower, "1", true, "max abs(E + D - E0) / E0 over the run"}},
      {"hydrostatic_error_late",
       {Better::lower, "rho0 g H", true, "RMS of P - P_hyd (column weight) over the last 10 % of the run"}},
      {"hydrostatic_error_dynamic_late",
       {Better::lower, "rho0 g H", true,
        "RMS of P - the dynamic column weight (masses above weighing m (g + a)) over the last 10 %"}},
      {"packing_overfill_late",
       {Better::lower, "1", true,
        "volume-weighted mean of max(phi - 1, 0), phi the volume fraction the particles claim, last 10 %"}},
      {"checkerboard_index_late",
       {Better::lower, "rho0 g H", true,
        "RMS of P minus its nodal projection over the last 10 % of the run"}},
      {"min_J", {Better::higher, "1", false, "smallest J over the run (J <= 0 is a blow-up)"}},
      {"max_J", {Better::none, "1", false, "largest J over the run"}},
      {"peak_memory_bytes", {Better::lower, "B", false, "peak resident memory of the run"}},
      {"wall_seconds", {Better::lower, "s", false, "wall time of the run"}},
      {"particle_steps_per_second", {Better::higher, "1/s", false, "particles x steps / wall time"}},
      {"energy_budget_residual", {Better::none, "J", false, "E + D - E0 at the end"}},
      {"kinetic_energy", {Better::none, "J", false, "at the end"}},
      {"gravitational_energy", {Better::none, "J", false, "at the end"}},
      {"stored_energy", {Better::none, "J", false, "at the end"}},
      {"dissipated_energy", {Better::none, "J", false, "viscous dissipation D at the end"}},
      {"initial_total_energy", {Better::none, "J", false, "E0"}},
      {"max_speed", {Better::none, "m/s", false, "largest particle speed over the run"}},
      {"max_effective_cfl", {Better::none, "1", false, "largest dt (c + abs(v)) / h over the run"}},
      {"last_dt", {Better::none, "s", false, "the last time step"}},
  };
  return table;
}

}  // namespace

MetricInfo metric_info(const std::string& name) {
  const auto& table = known_metrics();
  if (const auto it = table.find(name); it != table.end()) return it->second;
  if (name.find("_error") != std::string::npos || name.find("_index") != std::string::npos)
    return {Better::lower, "", true, "not in the report's table: taken as an error by its name"};
  return {Better::none, "", false, "not in the report's table"};
}

const char* to_string(Better better) {
  switch (better) {
    case Better::lower:
      return "lower";
    case Better::higher:
      return "higher";
    case Better::none:
      break;
  }
  return "none";
}

}  // namespace ks
