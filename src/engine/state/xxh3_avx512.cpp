// xxHash3 (64 bits) with xxHash's AVX-512 accumulator loop, inlined from the header. Only this file is
// compiled with -mavx512f (src/engine/CMakeLists.txt), and hash_bytes calls it only on a CPU that has
// AVX-512F. xxHash3's value is defined independently of the vector path: the digest equals the library's.
#include <cstddef>
#include <cstdint>

#define XXH_INLINE_ALL
#define XXH_VECTOR XXH_AVX512
#include <xxhash.h>

namespace ks::detail {

std::uint64_t xxh3_64bits_avx512(const void* data, std::size_t bytes) {
  return XXH3_64bits(data, bytes);
}

}  // namespace ks::detail
