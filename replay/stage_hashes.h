#pragma once
// A hash of the particles (with the clock) and of the grid at every stage of every step: a run records one
// state hash per step, so when a replay's step differs from the run's, two replays compared stage by stage
// tell whether the replay itself is nondeterministic, and at which stage.
#include <array>
#include <cstdint>
#include <map>
#include <optional>

#include "engine/simulation/simulation.h"
#include "engine/simulation/stage_observer.h"
#include "engine/state/state_hash.h"

namespace ks {

struct StageHashes {
  std::map<std::int64_t, std::array<std::uint64_t, kStepPointCount>> particles, grid;
};

struct Divergence {
  std::int64_t step;
  StepPoint stage;
  bool in_particles;  // else in the grid
};

// The first (step, stage) at which a and b differ, over the steps both hold.
inline std::optional<Divergence> first_divergence(const StageHashes& a, const StageHashes& b) {
  for (const auto& [step, hashes] : a.particles) {
    const auto other = b.particles.find(step);
    if (other == b.particles.end()) continue;
    const auto& grid_a = a.grid.at(step);
    const auto& grid_b = b.grid.at(step);
    for (int s = 0; s < kStepPointCount; ++s) {
      if (grid_a[s] != grid_b[s])
        return Divergence{.step = step, .stage = static_cast<StepPoint>(s), .in_particles = false};
      if (hashes[s] != other->second[s])
        return Divergence{.step = step, .stage = static_cast<StepPoint>(s), .in_particles = true};
    }
  }
  return std::nullopt;
}

template <int Dim>
class StageHashRecorder final : public StageObserver<Dim> {
 public:
  void at_point(StepPoint stage, const Simulation<Dim>& sim) override {
    const std::int64_t step = sim.clock().step + (stage == StepPoint::end_of_step ? 0 : 1);
    const Grid<Dim>& grid = sim.grid();
    StateHasher hasher;
    hasher.update(grid.mass.data(), grid.mass.size() * sizeof(double));
    for (const auto* field : {&grid.momentum, &grid.force, &grid.velocity, &grid.velocity_new})
      hasher.update(field->data(), field->size() * sizeof(Vec<Dim>));
    hashes_.grid[step][static_cast<int>(stage)] = hasher.digest();
    hashes_.particles[step][static_cast<int>(stage)] = sim.state_hash();
  }
  const StageHashes& hashes() const { return hashes_; }

 private:
  StageHashes hashes_;
};

}  // namespace ks
