#pragma once
// The executor runs a scheme's stage list (engine/schemes/stage_list.h) one step at a time. Its one
// freedom is fusion: consecutive team stages with no watched point between them share one parallel
// region, a team barrier apart (engine/executor/team_barrier.h) where what they touch overlaps; a region's
// fork and join costs several barriers. A point that an observer watches ends the region before it, so
// observers see the state exactly between the two stages around their point, and a point no one watches
// costs nothing. Which stages share a region never changes what a stage computes: the results are the
// same with or without observers, for any thread count.
// The executor also refreshes, every so many steps, its verdict on how far apart the threads' cores are
// (engine/executor/cross_core.h), which decides how the threads share work and never what it gives.
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "engine/executor/cross_core.h"
#include "engine/executor/parallel_region.h"
#include "engine/executor/team_barrier.h"
#include "engine/schemes/stage_list.h"

namespace ks {

template <int Dim>
class Executor {
 public:
  // Plans the runs of `list` for the points `watched` says an observer watches. The list must outlive the
  // executor's steps; plan again when the observers change.
  void plan(const StageList<Dim>& list, const std::function<bool(StepPoint)>& watched) {
    runs_.clear();
    for (const auto& entry : list.entries()) {
      if (const StepPoint* point = std::get_if<StepPoint>(&entry)) {
        if (watched(*point)) runs_.push_back({{}, nullptr, *point});
        continue;
      }
      Stage<Dim>* stage = std::get<std::unique_ptr<Stage<Dim>>>(entry).get();
      if (!stage->by_team()) {
        runs_.push_back({{}, static_cast<SerialStage<Dim>*>(stage), std::nullopt});
        continue;
      }
      if (runs_.empty() || runs_.back().team.empty()) runs_.push_back({});
      runs_.back().team.push_back(static_cast<TeamStage<Dim>*>(stage));
    }
  }

  // The plan, a line a run: "region: a, b, c" for team stages that share a parallel region, "serial: x"
  // for a stage of its own, "observers: [point]" for a watched point.
  std::vector<std::string> describe() const {
    std::vector<std::string> lines;
    for (const Run& run : runs_) {
      if (run.point) {
        lines.push_back(std::string("observers: [") + to_string(*run.point) + "]");
      } else if (run.serial) {
        lines.push_back("serial: " + run.serial->name());
      } else {
        std::string names;
        for (const TeamStage<Dim>* stage : run.team) names += (names.empty() ? "" : ", ") + stage->name();
        lines.push_back("region: " + names);
      }
    }
    return lines;
  }

  // One step: every run in order, `at_point` called at each watched point.
  void step(Model<Dim>& model, std::int64_t step_index, const std::function<void(StepPoint)>& at_point) {
    // A look costs tens of microseconds: once in many steps.
    constexpr std::int64_t steps_between_core_looks = 1024;
    if (step_index % steps_between_core_looks == 0) refresh_cross_core_verdict();
    for (Run& run : runs_) {
      if (run.point)
        at_point(*run.point);
      else if (run.serial)
        run.serial->run(model);
      else
        run_team(run.team, model);
    }
  }

 private:
  struct Run {  // one of: team stages sharing a region, a serial stage, a watched point
    std::vector<TeamStage<Dim>*> team;
    SerialStage<Dim>* serial = nullptr;
    std::optional<StepPoint> point;
  };

  static bool overlap(Touches a, Touches b) { return a == Touches::both || b == Touches::both || a == b; }

  static void run_team(const std::vector<TeamStage<Dim>*>& stages, Model<Dim>& model) {
    for (TeamStage<Dim>* stage : stages) stage->prepare(model);
    TeamBarrier barrier;
    parallel_region([&] {
      // What the stages since the last barrier touched, the first stage's alone at the start.
      Touches since_barrier = stages.front()->touches();
      for (std::size_t k = 0; k < stages.size(); ++k) {
        const Touches touches = stages[k]->touches();
        if (k > 0) {
          if (overlap(since_barrier, touches)) {
            barrier.wait();
            since_barrier = touches;
          } else {
            since_barrier = Touches::both;
          }
        }
        stages[k]->team(model, barrier);
      }
    });
    for (TeamStage<Dim>* stage : stages) stage->finish(model);
  }

  std::vector<Run> runs_;
};

}  // namespace ks
