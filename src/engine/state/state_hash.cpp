#include "engine/state/state_hash.h"

#include <fmt/format.h>
#include <xxhash.h>

#include <new>

namespace ks {

#ifdef KICKSCOPE_XXH3_X86
namespace detail {
std::uint64_t xxh3_64bits_avx2(const void* data, std::size_t bytes);
std::uint64_t xxh3_64bits_avx512(const void* data, std::size_t bytes);
}
#endif

namespace {

std::uint64_t xxh3_64bits_library(const void* data, std::size_t bytes) {
  return XXH3_64bits(data, bytes);
}

}  // namespace

// The library is built for the baseline instruction set (SSE2); the AVX-512 and AVX2 loops digest a block
// faster where the CPU has them. The value is the same on every loop.
std::vector<Xxh3Loop> xxh3_loops() {
  std::vector<Xxh3Loop> loops;
#ifdef KICKSCOPE_XXH3_X86
  if (__builtin_cpu_supports("avx512f")) loops.push_back({"avx512", detail::xxh3_64bits_avx512});
  if (__builtin_cpu_supports("avx2")) loops.push_back({"avx2", detail::xxh3_64bits_avx2});
#endif
  loops.push_back({"library", xxh3_64bits_library});
  return loops;
}

StateHasher::StateHasher() : state_(XXH3_createState()) {
  if (state_ == nullptr) throw std::bad_alloc();
  XXH3_64bits_reset(static_cast<XXH3_state_t*>(state_));
}

StateHasher::~StateHasher() {
  XXH3_freeState(static_cast<XXH3_state_t*>(state_));
}

void StateHasher::update(const void* data, std::size_t bytes) {
  XXH3_64bits_update(static_cast<XXH3_state_t*>(state_), data, bytes);
}

std::uint64_t StateHasher::digest() const {
  return XXH3_64bits_digest(static_cast<const XXH3_state_t*>(state_));
}

std::uint64_t hash_bytes(const void* data, std::size_t bytes) {
  static const Xxh3Loop::Function xxh3_64bits = xxh3_loops().front().function;
  return xxh3_64bits(data, bytes);
}

std::string hash_hex(std::uint64_t hash) {
  return fmt::format("{:016x}", hash);
}

}  // namespace ks
