#pragma once
// Checkpoints: everything the future of a run depends on, in one self-describing HDF5 file, written
// atomically (a temporary file, then a rename), so that killing the process at any moment never leaves a
// half-written newest checkpoint.
//   /particles/<array>   every allocated particle array (state and observed), count x components
//   /observers/<array>   the probes' per-particle memory; /observers/values their other memory (JSON text)
//   root attributes      format, kickscope_version, dimension, step, time, last_dt, dissipated_energy,
//                        initial_energy, resorts, state_hash (16 hex digits), scene (the resolved scene,
//                        JSON), what (a sentence for a person reading `h5dump -A`)
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "engine/simulation/stage_observer.h"
#include "engine/state/clock.h"
#include "engine/state/particles.h"

namespace ks {

template <int Dim>
struct Checkpoint {
  Particles<Dim> particles;
  Clock clock;
  double dissipated_energy = 0.0;
  double initial_energy = 0.0;  // E(0) of the run, for its energy budget
  std::uint64_t resorts = 0;
  std::string state_hash;  // hash_hex of the state when written
  nlohmann::json scene;    // the resolved scene
  std::string version;
  ObserverMemory observers;  // the probes' memory (empty when the run had none)
};

// Writes `checkpoint` to `file` (through file + ".tmp"). Throws IoError.
template <int Dim>
void write_checkpoint(const std::filesystem::path& file, const Checkpoint<Dim>& checkpoint);

// Reads a checkpoint; throws IoError naming the file when it is unreadable, truncated, of another format
// or dimension, or when its particles do not hash to the state hash it records.
template <int Dim>
Checkpoint<Dim> read_checkpoint(const std::filesystem::path& file);

// A checkpoint file is this many bytes of header (its format, the digest and size of what follows), then
// an HDF5 image. checkpoint_header(image) is the header write_checkpoint puts before `image`: a tool that
// must make a file the reader verifies (the fuzzer's damaged but sealed inputs) seals it with that.
inline constexpr std::size_t checkpoint_header_bytes = 512;
std::string checkpoint_header(std::string_view image);

// The dimension a checkpoint file holds (IoError when it is not a readable checkpoint).
int checkpoint_dimension(const std::filesystem::path& file);

// Checkpoint files of a folder, oldest first (by the step in their name, checkpoint-NNNNNNNNN.h5).
std::vector<std::filesystem::path> list_checkpoints(const std::filesystem::path& dir);
std::filesystem::path checkpoint_name(std::int64_t step);
// The step in a checkpoint's file name (the inverse of checkpoint_name).
std::int64_t checkpoint_step(const std::filesystem::path& file);

}  // namespace ks
