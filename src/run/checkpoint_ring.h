#pragma once
// The rolling checkpoints of a run: one every output.checkpoint_interval steps in DIR/checkpoints/, each
// with its XDMF index for ParaView, the newest output.checkpoints_kept of them kept, and those a kick
// pinned (the two newest when it was found) kept besides, for its replay.
#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <vector>

#include "engine/simulation/simulation.h"
#include "engine/state/state_hash.h"
#include "io/checkpoint_hdf5.h"
#include "io/checkpoint_xdmf.h"
#include "log/log.h"
#include "probes/probe_set.h"

namespace ks {

template <int Dim>
class CheckpointRing {
 public:
  // Takes over the checkpoints already in the folder (a resumed run).
  CheckpointRing(const std::filesystem::path& dir, const OutputSpec& output, double initial_energy)
      : dir_(dir / "checkpoints"),
        interval_(output.checkpoint_interval),
        kept_(output.checkpoints_kept),
        initial_energy_(initial_energy) {
    if (interval_ > 0) std::filesystem::create_directories(dir_);
    ring_ = list_checkpoints(dir_);
  }

  // Whether the step just taken gets a checkpoint. A state reached by steps cut to land on the end time is
  // off the path of a longer run: resuming from it with a later --end-time would not give the straight run.
  bool due(const Simulation<Dim>& sim) const {
    return interval_ > 0 && sim.clock().step % interval_ == 0 && !sim.last_step_cut_for_end_time();
  }
  // The checkpoint of the step just taken: a copy of the state and of what the probes remember.
  Checkpoint<Dim> snapshot(const Simulation<Dim>& sim, const nlohmann::json& scene,
                           const ProbeSet<Dim>* probes) const {
    return {sim.particles(), sim.clock(),       sim.dissipated_energy(),
            initial_energy_, sim.resorts(),     hash_hex(sim.state_hash()),
            scene,           KICKSCOPE_VERSION, probes ? probes->save() : ObserverMemory{}};
  }
  // Writes a snapshot and drops the oldest checkpoint beyond the ring's size.
  void write(const Checkpoint<Dim>& checkpoint) {
    const std::filesystem::path file = dir_ / checkpoint_name(checkpoint.clock.step);
    write_checkpoint(file, checkpoint);
    write_checkpoint_xdmf(file, checkpoint);
    logger().debug("checkpoint {} written (step {}, t = {:.6g} s)", file.string(), checkpoint.clock.step,
                   checkpoint.clock.time);
    if (std::find(ring_.begin(), ring_.end(), file) == ring_.end()) ring_.push_back(file);
    ++written_;
    while (static_cast<int>(ring_.size()) > kept_) {
      if (std::find(pinned_.begin(), pinned_.end(), ring_.front()) == pinned_.end()) {
        std::filesystem::remove(ring_.front());
        std::filesystem::remove(checkpoint_xdmf_path(ring_.front()));
        logger().trace("checkpoint {} removed (the newest {} are kept)", ring_.front().string(), kept_);
      }
      ring_.erase(ring_.begin());
    }
  }
  // A kick was found: the checkpoints before it must survive the ring for its replay.
  void pin_newest() {
    for (auto it = ring_.rbegin(); it != ring_.rend() && it - ring_.rbegin() < 2; ++it)
      if (std::find(pinned_.begin(), pinned_.end(), *it) == pinned_.end()) {
        pinned_.push_back(*it);
        logger().debug("checkpoint {} pinned for the kick's replay", it->string());
      }
  }
  nlohmann::json summary() const {
    nlohmann::json pinned = nlohmann::json::array();
    for (const auto& file : pinned_) pinned.push_back(file.filename().string());
    return {{"folder", interval_ > 0 ? "checkpoints" : ""}, {"written", written_}, {"pinned", pinned}};
  }

 private:
  std::filesystem::path dir_;
  int interval_, kept_;
  double initial_energy_;
  std::vector<std::filesystem::path> ring_, pinned_;
  int written_ = 0;
};

}  // namespace ks
