#pragma once
// Helpers shared by the tests that run the engine: a team size for a scope, the state hash after every
// step, and the particle pressures against their column weight (docs/physics.md).
#include <omp.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <vector>

#include "engine/analysis/hydrostatic.h"
#include "engine/scene/scene.h"
#include "engine/simulation/simulation.h"

namespace ks_test {

// Sets the OpenMP team size for its lifetime.
class ThreadCount {
 public:
  explicit ThreadCount(int threads)
      : previous_threads_(omp_get_max_threads()), previous_dynamic_(omp_get_dynamic()) {
    omp_set_dynamic(0);
    omp_set_num_threads(threads);
  }
  ~ThreadCount() {
    omp_set_num_threads(previous_threads_);
    omp_set_dynamic(previous_dynamic_);
  }
  ThreadCount(const ThreadCount&) = delete;
  ThreadCount& operator=(const ThreadCount&) = delete;

 private:
  int previous_threads_, previous_dynamic_;
};

// The size of the team a parallel region really gets (OMP_THREAD_LIMIT may cap it): a "2-thread" run on
// one thread would prove nothing.
inline int granted_team_size() {
  int size = 0;
#pragma omp parallel
  {
#pragma omp single
    size = omp_get_num_threads();
  }
  return size;
}

// The state hash of the initial state and after every step of the run to its end time (or its blow-up).
inline std::vector<std::uint64_t> hash_trajectory(const ks::Scene& scene, int threads) {
  ThreadCount team(threads);
  REQUIRE(granted_team_size() == threads);
  ks::Simulation<2> sim(scene);
  std::vector<std::uint64_t> hashes{sim.state_hash()};
  while (!sim.reached_end_time() && sim.measures().blow_up_reason.empty()) {
    sim.step();
    hashes.push_back(sim.state_hash());
  }
  return hashes;
}

// The worst particle pressure error relative to the local column weight, over the particles deeper than
// `min_depth` below the free surface at `surface_height`.
struct PressureMismatch {
  double relative_error = 0.0;
  double depth = 0.0, pressure = 0.0, column_weight = 0.0;  // of the worst particle: m, Pa, Pa
};

// Each particle's column-weight pressure P_hyd: columns a cell wide as docs/physics.md defines them;
// particles of one layer count half of each other.
template <int Dim>
std::vector<double> column_weights(const ks::Simulation<Dim>& sim) {
  const ks::Scene& scene = sim.scene();
  const double layer = scene.cell_size / scene.bodies.front().particles_per_cell;
  return ks::column_weight_pressure(sim.particles(), scene.cell_size, layer, std::abs(scene.gravity.back()));
}

template <int Dim>
PressureMismatch worst_pressure_mismatch(const ks::Simulation<Dim>& sim, double surface_height,
                                         double min_depth) {
  const ks::Particles<Dim>& particles = sim.particles();
  const std::vector<double> pressure = sim.particle_pressures();
  const std::vector<double> column_weight = column_weights(sim);
  PressureMismatch worst;
  for (std::size_t p = 0; p < particles.size(); ++p) {
    const double depth = surface_height - particles.position[p][Dim - 1];
    if (depth <= min_depth) continue;
    const double error = std::abs(pressure[p] - column_weight[p]) / column_weight[p];
    if (error > worst.relative_error) worst = {error, depth, pressure[p], column_weight[p]};
  }
  return worst;
}

}  // namespace ks_test
