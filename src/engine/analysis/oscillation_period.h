#pragma once
// The period of an oscillating signal, and the signal the column-oscillation reference reads it from
// (cases/column_oscillation.json: a released column rings with the quarter-wave period 4 H / c). The
// run's metrics and the verification test measure the period through these same functions.
#include <cmath>
#include <numeric>
#include <optional>
#include <vector>

#include "engine/simulation/simulation.h"

namespace ks {

struct TimeSignal {
  std::vector<double> time, value;  // s, and the signal's unit
};

// The mean period from the signal's upward crossings of its own mean, each located by linear
// interpolation between the samples around it: (last crossing - first) / (crossings - 1). Empty with
// fewer than three crossings (less than two whole periods to average).
inline std::optional<double> mean_crossing_period(const TimeSignal& signal) {
  const std::vector<double>& v = signal.value;
  if (v.empty()) return std::nullopt;
  const double mean = std::accumulate(v.begin(), v.end(), 0.0) / static_cast<double>(v.size());
  std::vector<double> crossings;
  for (std::size_t k = 1; k < v.size(); ++k) {
    if (v[k - 1] < mean && v[k] >= mean) {
      const double fraction = (mean - v[k - 1]) / (v[k] - v[k - 1]);
      crossings.push_back(signal.time[k - 1] + fraction * (signal.time[k] - signal.time[k - 1]));
    }
  }
  if (crossings.size() < 3) return std::nullopt;
  return (crossings.back() - crossings.front()) / static_cast<double>(crossings.size() - 1);
}

// The floor pressure of a run: the mean pressure of the particles of the bottom layer (chosen by id at
// the start; in a ringing column they move by a tiny fraction of their spacing), one sample a call.
template <int Dim>
class FloorPressure {
 public:
  explicit FloorPressure(const Simulation<Dim>& sim) : bottom_layer_(sim.particles().size()) {
    const Scene& scene = sim.scene();
    const double spacing = scene.cell_size / scene.bodies.front().particles_per_cell;
    for (std::size_t p = 0; p < bottom_layer_.size(); ++p)
      bottom_layer_[sim.particles().id[p]] = sim.particles().position[p][Dim - 1] < spacing;
  }

  void sample(const Simulation<Dim>& sim) {
    sim.particle_pressures(pressure_);
    double sum = 0.0;
    int count = 0;
    for (std::size_t p = 0; p < pressure_.size(); ++p)
      if (bottom_layer_[sim.particles().id[p]]) sum += pressure_[p], ++count;
    signal_.time.push_back(sim.clock().time);
    signal_.value.push_back(count > 0 ? sum / count : 0.0);
  }
  const TimeSignal& signal() const { return signal_; }

 private:
  std::vector<bool> bottom_layer_;  // by particle id
  std::vector<double> pressure_;
  TimeSignal signal_;  // s, Pa
};

// 4 H / c, c = sqrt(K_t(1) / rho0) the small-load wave speed (K_t(1) = gamma K for the power law, K for
// Tait), H the height of the scene's first body: the period of a column released stress-free.
inline double quarter_wave_period(const Scene& scene) {
  const MaterialSpec& water = scene.materials.at(scene.bodies.front().material_index);
  const BodySpec& body = scene.bodies.front();
  const double tangent_modulus = water.eos == EosKind::power ? water.gamma * water.K : water.K;
  return 4.0 * (body.max.back() - body.min.back()) / std::sqrt(tangent_modulus / water.density);
}

}  // namespace ks
