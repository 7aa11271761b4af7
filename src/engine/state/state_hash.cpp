#include "engine/state/state_hash.h"

#include <fmt/format.h>
#include <xxhash.h>

#include <new>

namespace ks {

#ifdef KICKSCOPE_XXH3_AVX2
namespace detail {
std::uint64_t xxh3_64bits_avx2(const void* data, std::size_t bytes);
}
#endif

namespace {

using Xxh3_64bits = std::uint64_t (*)(const void*, std::size_t);

std::uint64_t xxh3_64bits_library(const void* data, std::size_t bytes) {
  return XXH3_64bits(data, bytes);
}

// The library is built for the baseline instruction set (SSE2); the AVX2 loop digests a block about
// three times as fast. Chosen once, by what the CPU has: the value is the same either way.
Xxh3_64bits fastest_xxh3_64bits() {
#ifdef KICKSCOPE_XXH3_AVX2
  if (__builtin_cpu_supports("avx2")) return detail::xxh3_64bits_avx2;
#endif
  return xxh3_64bits_library;
}

}  // namespace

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
  static const Xxh3_64bits xxh3_64bits = fastest_xxh3_64bits();
  return xxh3_64bits(data, bytes);
}

std::string hash_hex(std::uint64_t hash) {
  return fmt::format("{:016x}", hash);
}

}  // namespace ks
