#pragma once
// Observers of a run (the probes): they are shown the simulation, read-only, at named stage boundaries
// of every step, and never change it (ARCHITECTURE.md, "Probes observe").
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace ks {

template <int Dim>
class Simulation;

// What observers remember from step to step, as a checkpoint keeps it: small values as JSON (under each
// observer's name), per-particle arrays as doubles (in the particles' array order at the checkpoint).
struct ObserverMemory {
  nlohmann::json values = nlohmann::json::object();
  std::map<std::string, std::vector<double>> arrays;
};

// The stage boundaries of one step, in the order they come:
//   after_p2g          mass, momentum and force are on the grid (walls folded), v_i = p_i / m_i
//   after_grid_update  v_i^{n+1} = v_i + dt f_i / m_i, walls applied; the grid is still whole
//   after_g2p          the particles are updated (velocity, position, deformation); the grid is still whole
//   end_of_step        the clock has advanced, the state measures are fresh, the grid is cleared
enum class Stage { after_p2g, after_grid_update, after_g2p, end_of_step };
inline constexpr int kStageCount = 4;

inline const char* to_string(Stage stage) {
  constexpr const char* names[kStageCount] = {"after_p2g", "after_grid_update", "after_g2p", "end_of_step"};
  return names[static_cast<int>(stage)];
}

// Fields the engine computes only because an observer asked for them.
struct ObservedFields {
  bool deformation_gradient = false;  // F, also for schemes that track only J (fluids)
  bool velocity_gradient = false;     // L of the last update, also for inviscid fluids

  ObservedFields& operator|=(const ObservedFields& other) {
    deformation_gradient |= other.deformation_gradient;
    velocity_gradient |= other.velocity_gradient;
    return *this;
  }
};

template <int Dim>
class StageObserver {
 public:
  virtual ~StageObserver() = default;
  virtual void at_stage(Stage stage, const Simulation<Dim>& simulation) = 0;
};

// Several observers shown the same stages, in the order they were added (the probes, then a replay's
// tracer).
template <int Dim>
class ObserverChain final : public StageObserver<Dim> {
 public:
  void add(StageObserver<Dim>* observer) {
    if (observer) observers_.push_back(observer);
  }
  bool empty() const { return observers_.empty(); }
  void at_stage(Stage stage, const Simulation<Dim>& simulation) override {
    for (StageObserver<Dim>* observer : observers_) observer->at_stage(stage, simulation);
  }

 private:
  std::vector<StageObserver<Dim>*> observers_;
};

}  // namespace ks
