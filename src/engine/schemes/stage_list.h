#pragma once
// A scheme is an ordered list of named stages with the points between them where observers look
// (engine/simulation/stage_observer.h). The list says what a step computes and in which order; the
// executor (engine/executor/executor.h) says how it runs in parallel.
//
// A stage comes in one of two forms:
// - a serial stage: run(model) does all of its work, opening what parallel regions it needs;
// - a team stage: team(model, barrier) is called by every thread of a parallel region, which the executor
//   may share with the team stages around it (prepare() before the region, finish() after it, both
//   serial). A team stage ends without a barrier; the executor places one between two team stages unless
//   what they touch is disjoint (one only the particles, the other only the grid).
// A stage may read anything earlier stages wrote; no stage calls another, and observers are called only
// at the list's points, never from inside a stage.
#include <memory>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "engine/executor/team_barrier.h"
#include "engine/simulation/stage_observer.h"

namespace ks {

template <int Dim>
struct Model;

// What a team stage touches, for the barriers between team stages that share a region.
enum class Touches { particles, grid, both };

template <int Dim>
class Stage {
 public:
  explicit Stage(std::string name) : name_(std::move(name)) {}
  virtual ~Stage() = default;
  const std::string& name() const { return name_; }
  virtual bool by_team() const = 0;

 private:
  std::string name_;
};

template <int Dim>
class SerialStage : public Stage<Dim> {
 public:
  using Stage<Dim>::Stage;
  bool by_team() const final { return false; }
  virtual void run(Model<Dim>& model) = 0;
};

template <int Dim>
class TeamStage : public Stage<Dim> {
 public:
  TeamStage(std::string name, Touches touches) : Stage<Dim>(std::move(name)), touches_(touches) {}
  bool by_team() const final { return true; }
  Touches touches() const { return touches_; }
  virtual void prepare(Model<Dim>&) {}
  virtual void team(Model<Dim>& model, TeamBarrier& barrier) = 0;
  virtual void finish(Model<Dim>&) {}

 private:
  Touches touches_;
};

// A stage made of one function: f(model) for a serial stage, f(model, barrier) for a team stage.
template <int Dim, class F>
class SerialFunction final : public SerialStage<Dim> {
 public:
  SerialFunction(std::string name, F f) : SerialStage<Dim>(std::move(name)), f_(std::move(f)) {}
  void run(Model<Dim>& model) override { f_(model); }

 private:
  F f_;
};

template <int Dim, class F>
class TeamFunction final : public TeamStage<Dim> {
 public:
  TeamFunction(std::string name, Touches touches, F f)
      : TeamStage<Dim>(std::move(name), touches), f_(std::move(f)) {}
  void team(Model<Dim>& model, TeamBarrier& barrier) override { f_(model, barrier); }

 private:
  F f_;
};

template <int Dim>
class StageList {
 public:
  using Entry = std::variant<std::unique_ptr<Stage<Dim>>, StepPoint>;

  StageList& add(std::unique_ptr<Stage<Dim>> stage) {
    entries_.emplace_back(std::move(stage));
    return *this;
  }
  template <class F>
  StageList& serial(std::string name, F f) {
    return add(std::make_unique<SerialFunction<Dim, F>>(std::move(name), std::move(f)));
  }
  template <class F>
  StageList& team(std::string name, Touches touches, F f) {
    return add(std::make_unique<TeamFunction<Dim, F>>(std::move(name), touches, std::move(f)));
  }
  // The point where observers see the state as the stages before it left it.
  StageList& observe(StepPoint point) {
    entries_.emplace_back(point);
    return *this;
  }

  const std::vector<Entry>& entries() const { return entries_; }
  // The stages' names in order, the points as "[after_g2p]": the list as a reader sees it.
  std::vector<std::string> names() const {
    std::vector<std::string> out;
    for (const Entry& entry : entries_) {
      if (const auto* stage = std::get_if<std::unique_ptr<Stage<Dim>>>(&entry))
        out.push_back((*stage)->name());
      else
        out.push_back(std::string("[") + to_string(std::get<StepPoint>(entry)) + "]");
    }
    return out;
  }

 private:
  std::vector<Entry> entries_;
};

}  // namespace ks
