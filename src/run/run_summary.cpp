#include "run/run_summary.h"

#include <fmt/format.h>

#include "engine/scene/scene_description.h"

namespace ks {

nlohmann::json first_kick_json(const EventLog& log) {
  for (const Event& e : log.events()) {
    if (e.level != "kick") continue;
    return {{"step", e.step},
            {"time", e.time},
            {"severity", e.severity},
            {"region", e.where},
            {"triggers", e.details["triggers"]},
            {"history", e.details["history"]},
            {"hallmark", e.details["hallmark"]},
            {"message", e.message}};
  }
  return nullptr;
}

namespace {

std::string number_or_dash(const nlohmann::json& value) {
  return value.is_null() ? std::string("-") : fmt::format("{:.3g}", value.get<double>());
}

// What ran and how it ended: the case, the variant, the material, the status, the speed.
std::string run_lines(const nlohmann::json& s) {
  const nlohmann::json& scene = s["scene"];
  std::string text;
  text += fmt::format("kickscope run  {}  ({}D, {} particles)\n", scene["name"].get<std::string>(),
                      scene["domain"]["size"].size(), s["particles"].get<long long>());
  text += "  variant     " + describe_solver(scene) + "\n";
  text += "  material    " + describe_material(scene) + "\n";
  text += fmt::format("  status      {} at t = {:.4g} s after {} steps{}\n", s["status"].get<std::string>(),
                      s["time"].get<double>(), s["steps"].get<long long>(),
                      s.contains("reason") ? ": " + s["reason"].get<std::string>() : "");
  text += fmt::format(
      "  speed       {:.2f} s wall, {} particle-steps/s on {} thread(s)\n", s["wall_seconds"].get<double>(),
      with_si_prefix(s["particle_steps_per_second"].get<double>(), ""), s["threads"].get<int>());
  return text;
}

// The energies, the extremes and the error metrics of summary.json's `metrics`.
std::string metric_lines(const nlohmann::json& m) {
  std::string text;
  text += fmt::format(
      "  energy      kinetic {:.4g} J, gravitational {:.4g} J, stored {:.4g} J, dissipated {:.4g} J\n",
      m["kinetic_energy"].get<double>(), m["gravitational_energy"].get<double>(),
      m["stored_energy"].get<double>(), m["dissipated_energy"].get<double>());
  text += fmt::format(
      "              budget residual E + D - E0 = {:.4g} J (E0 = {:.6g} J){}\n",
      m["energy_budget_residual"].get<double>(), m["initial_total_energy"].get<double>(),
      m.contains("energy_residual_transfers")
          ? fmt::format(", of it the transfers {:.4g} J", m["energy_residual_transfers"].get<double>())
          : "");
  text += fmt::format("  extremes    J in [{:.4f}, {:.4f}], max speed {:.3f} m/s, max effective CFL {:.3f}\n",
                      m["min_J"].get<double>(), m["max_J"].get<double>(), m["max_speed"].get<double>(),
                      m["max_effective_cfl"].get<double>());
  text += fmt::format("  metrics     survived {:.4g} s, energy budget error {}, peak memory {}\n",
                      m["time_survived"].get<double>(), number_or_dash(m["energy_budget_error"]),
                      with_si_prefix(m["peak_memory_bytes"].get<double>(), "B"));
  text += fmt::format(
      "  late 10 %   hydrostatic error {} (dynamic column weight {}), checkerboard {}, packing over-fill "
      "{}\n",
      number_or_dash(m["hydrostatic_error_late"]), number_or_dash(m["hydrostatic_error_dynamic_late"]),
      number_or_dash(m["checkerboard_index_late"]), number_or_dash(m["packing_overfill_late"]));
  if (m.contains("oscillation_period_error"))
    text +=
        fmt::format("  reference   oscillation period {} s against 4 H / c = {:.4g} s: error {}\n",
                    number_or_dash(m["oscillation_period"]), m["oscillation_period_reference"].get<double>(),
                    number_or_dash(m["oscillation_period_error"]));
  if (m.contains("surge_front_error"))
    text += fmt::format(
        "  reference   surge front against Martin & Moyce: RMS error {} a over {} of their points\n",
        number_or_dash(m["surge_front_error"]), m["surge_front_points"].get<int>());
  return text;
}

// The events by probe and the first kick (when the probes ran).
std::string event_lines(const nlohmann::json& s) {
  if (!s["scene"]["probes"]["enabled"].get<bool>()) return "";
  std::string counts;
  for (const auto& [probe, count] : s["events"]["by_probe"].items())
    if (count.get<int>() > 0)
      counts += fmt::format("{}{} {}", counts.empty() ? "" : ", ", probe, count.get<int>());
  std::string text =
      fmt::format("  events      {} in events.jsonl{}\n", s["events"]["total"].get<long long>(),
                  counts.empty() ? "" : " (" + counts + ")");
  const nlohmann::json& kick = s["first_kick"];
  text += kick.is_null()
              ? std::string("  first kick  none\n")
              : fmt::format("  first kick  step {}, t = {:.5g} s: {}\n", kick["step"].get<long long>(),
                            kick["time"].get<double>(), kick["message"].get<std::string>());
  return text;
}

std::string output_lines(const nlohmann::json& s, const std::filesystem::path& out_dir) {
  const nlohmann::json& outputs = s["outputs"];
  const int frames = outputs["frames_written"].get<int>(),
            checkpoints = outputs["checkpoints"]["written"].get<int>();
  return fmt::format("  state hash  {}\n", s["state_hash"].get<std::string>()) +
         fmt::format(
             "  output      {}/  summary.json, series.csv, events.jsonl{}{}{}\n", out_dir.string(),
             outputs.value("log", "").empty() ? "" : ", " + outputs["log"].get<std::string>(),
             frames > 0 ? fmt::format(", {} ({} frames)", outputs["frames"].get<std::string>(), frames) : "",
             checkpoints > 0 ? fmt::format(", checkpoints/ ({} written)", checkpoints) : "");
}

}  // namespace

std::string format_summary(const nlohmann::json& summary, const std::filesystem::path& out_dir) {
  return run_lines(summary) + metric_lines(summary["metrics"]) + event_lines(summary) +
         output_lines(summary, out_dir);
}

}  // namespace ks
