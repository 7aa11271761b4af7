#include "engine/state/state_hash.h"

#include <fmt/format.h>
#include <xxhash.h>

#include <new>

namespace ks {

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
  return XXH3_64bits(data, bytes);
}

std::string hash_hex(std::uint64_t hash) {
  return fmt::format("{:016x}", hash);
}

}  // namespace ks
