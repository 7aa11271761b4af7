#pragma once
// The state hash: 64-bit xxHash3 over the bytes of every particle array and the clock. Recorded every
// step; a replay or a restart must reproduce it bit for bit.
// It is a tree of two levels, so that the threads share the work: the particles go in blocks of
// `hash_block_particles`, each block's bytes of each array are hashed on their own, in parallel, and one
// xxHash3 runs over those digests (block by block, the arrays in their fixed order) and the clock. The
// blocks do not depend on the thread count, so neither does the hash.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "engine/executor/parallel_region.h"
#include "engine/state/clock.h"
#include "engine/state/particles.h"

namespace ks {

class StateHasher {
 public:
  StateHasher();
  ~StateHasher();
  StateHasher(const StateHasher&) = delete;
  StateHasher& operator=(const StateHasher&) = delete;
  void update(const void* data, std::size_t bytes);
  std::uint64_t digest() const;

 private:
  void* state_;  // XXH3_state_t, kept out of this header
};

// xxHash3 (64 bits) of one run of bytes, by the fastest of xxh3_loops().
std::uint64_t hash_bytes(const void* data, std::size_t bytes);

// The xxHash3 loops this build can run on this CPU, fastest first (the library's last); each gives the
// library's value.
struct Xxh3Loop {
  using Function = std::uint64_t (*)(const void*, std::size_t);
  const char* name;
  Function function;
};
std::vector<Xxh3Loop> xxh3_loops();

inline constexpr std::size_t hash_block_particles = 512;

// The tree of one state: the particle arrays it covers and the digest of every block's bytes of each.
// prepare() takes the arrays as they are; the blocks can then be digested by any thread in any order
// (the measures stage digests each block as it passes it, while its bytes are in the cache); combine()
// gives the hash once every block is digested.
template <int Dim>
class StateHashTree {
 public:
  void prepare(const Particles<Dim>& particles) {
    n_ = particles.size();
    arrays_.clear();
    particles.for_each_array([&](const char*, const void* data, std::size_t bytes) {
      arrays_.push_back({static_cast<const std::byte*>(data), bytes / n_});
    });
    blocks_ = static_cast<std::ptrdiff_t>((n_ + hash_block_particles - 1) / hash_block_particles);
    digests_.resize(blocks_ * arrays_.size());
  }
  std::ptrdiff_t blocks() const { return blocks_; }
  // Particles [b * hash_block_particles, (b + 1) * hash_block_particles) of every array.
  void digest_block(std::ptrdiff_t b) {
    const std::size_t first = b * hash_block_particles;
    const std::size_t count = std::min(hash_block_particles, n_ - first);
    for (std::size_t a = 0; a < arrays_.size(); ++a)
      digests_[b * arrays_.size() + a] = hash_bytes(arrays_[a].data + first * arrays_[a].bytes_per_particle,
                                                    count * arrays_[a].bytes_per_particle);
  }
  // One xxHash3 over the digests, block by block, the arrays in their fixed order, and the clock.
  std::uint64_t combine(const Clock& clock) const {
    StateHasher hasher;
    hasher.update(digests_.data(), digests_.size() * sizeof(std::uint64_t));
    hasher.update(&clock.time, sizeof clock.time);
    hasher.update(&clock.step, sizeof clock.step);
    hasher.update(&clock.last_dt, sizeof clock.last_dt);
    return hasher.digest();
  }

 private:
  struct Array {
    const std::byte* data;
    std::size_t bytes_per_particle;
  };
  std::size_t n_ = 0;
  std::vector<Array> arrays_;
  std::ptrdiff_t blocks_ = 0;
  std::vector<std::uint64_t> digests_;
};

template <int Dim>
std::uint64_t hash_state(const Particles<Dim>& particles, const Clock& clock) {
  StateHashTree<Dim> tree;
  tree.prepare(particles);
  // A static split of the blocks: on two threads each hashes about the particles its core holds.
  parallel_region([&] {
#pragma omp for schedule(static)
    for (std::ptrdiff_t b = 0; b < tree.blocks(); ++b) tree.digest_block(b);
  });
  return tree.combine(clock);
}

// 16 lower-case hex digits.
std::string hash_hex(std::uint64_t hash);

}  // namespace ks
