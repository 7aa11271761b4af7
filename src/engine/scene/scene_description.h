#pragma once
// One line each for what a resolved scene (Scene::resolved, or summary.json's `scene`) runs: its variant
// (the solver block) and its (first) material, as the run's summary and the rendered pictures show them.
#include <nlohmann/json.hpp>
#include <string>

namespace ks {

std::string describe_solver(const nlohmann::json& scene);
std::string describe_material(const nlohmann::json& scene);
// A value with an SI prefix (k, M, G) and three significant digits: "15 kPa", "13.4 M".
std::string with_si_prefix(double value, const char* unit);

}  // namespace ks
