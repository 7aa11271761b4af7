#include "engine/scene/scene_description.h"

#include <fmt/format.h>

#include <cmath>

namespace ks {

std::string with_si_prefix(double value, const char* unit) {
  const double magnitude = std::abs(value);
  if (magnitude >= 1e9) return fmt::format("{:.3g} G{}", value / 1e9, unit);
  if (magnitude >= 1e6) return fmt::format("{:.3g} M{}", value / 1e6, unit);
  if (magnitude >= 1e3) return fmt::format("{:.3g} k{}", value / 1e3, unit);
  return fmt::format("{:.3g} {}", value, unit);
}

std::string describe_solver(const nlohmann::json& scene) {
  const nlohmann::json& solver = scene["solver"];
  const std::string variant =
      fmt::format("{} / {} / {} / deformation {} / stabilization {}", solver["kernel"].get<std::string>(),
                  solver["transfer"].get<std::string>(), solver["scheme"].get<std::string>(),
                  solver["deformation"].get<std::string>(), solver["stabilization"].get<std::string>());
  const std::string force = solver.value("force", "gradient") == "mls" ? " / MLS-MPM force" : "";
  if (solver.value("integrator", "explicit") == "implicit_pressure")
    return fmt::format("{}{} / implicit pressure (dt {}, flow CFL {}, dt_max {} s)", variant, force, solver["dt"].dump(),
                       solver["cfl"].get<double>(), solver["dt_max"].get<double>());
  return fmt::format("{}{} / dt {} ({} wave speed)", variant, force, solver["dt"].dump(),
                     solver["wave_speed"].get<std::string>());
}

std::string describe_material(const nlohmann::json& scene) {
  const nlohmann::json& material = scene["materials"].begin().value();
  const nlohmann::json& K = material["K"];
  return fmt::format("{} EOS, K = {}, viscosity {} Pa s", material["eos"].get<std::string>(),
                     K.is_number() ? with_si_prefix(K.get<double>(), "Pa") : K.get<std::string>(),
                     material["viscosity"].get<double>());
}

}  // namespace ks
