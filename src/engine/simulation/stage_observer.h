#pragma once
// Observers of a run (the probes, a replay's tracer): they are shown the simulation, read-only, at the
// points between stages that the scheme's stage list names (engine/schemes/stage_list.h), and never change
// it: turning an observer on or off changes no bit of the run.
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

// The points of a step, in the order they come:
//   after_p2g          mass, momentum and force are on the grid (walls folded); the grid velocities are
//                      not formed yet
//   after_grid_update  v_i = p_i / m_i and v_i^{n+1} = v_i + dt f_i / m_i, walls applied; the particles are
//                      as the step found them
//   after_g2p          the particles are updated (velocity, position, deformation, remedies); the grid is
//                      still whole
//   end_of_step        the clock has advanced, the state measures are fresh, the grid is cleared
enum class StepPoint { after_p2g, after_grid_update, after_g2p, end_of_step };
inline constexpr int kStepPointCount = 4;

inline const char* to_string(StepPoint point) {
  constexpr const char* names[kStepPointCount] = {"after_p2g", "after_grid_update", "after_g2p",
                                                  "end_of_step"};
  return names[static_cast<int>(point)];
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
  // Whether it looks at `point`: the executor runs the stages around a point no observer watches in one
  // go (engine/executor/executor.h).
  virtual bool watches(StepPoint) const { return true; }
  virtual void at_point(StepPoint point, const Simulation<Dim>& simulation) = 0;
};

// Several observers shown the same points, in the order they were added (the probes, then a replay's
// tracer).
template <int Dim>
class ObserverChain final : public StageObserver<Dim> {
 public:
  void add(StageObserver<Dim>* observer) {
    if (observer) observers_.push_back(observer);
  }
  bool empty() const { return observers_.empty(); }
  bool watches(StepPoint point) const override {
    for (const StageObserver<Dim>* observer : observers_)
      if (observer->watches(point)) return true;
    return false;
  }
  void at_point(StepPoint point, const Simulation<Dim>& simulation) override {
    for (StageObserver<Dim>* observer : observers_)
      if (observer->watches(point)) observer->at_point(point, simulation);
  }

 private:
  std::vector<StageObserver<Dim>*> observers_;
};

}  // namespace ks
