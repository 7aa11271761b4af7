#pragma once
// Reordering an array by a gather, new[k] = old[source[k]], in parallel, through a scratch array the caller
// keeps between calls (a fresh one would be page-faulted in every time). Observers that keep arrays in
// particle order use it when the particles are re-sorted (the particles' own arrays go all in one pass:
// Particles::permute).
#include <cstddef>
#include <cstdint>
#include <vector>

namespace ks {

template <class T>
void gather(std::vector<T>& array, const std::vector<std::uint32_t>& source, std::vector<T>& scratch) {
  if (array.empty()) return;
  scratch.resize(source.size());
  const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(source.size());
#pragma omp parallel for schedule(static)
  for (std::ptrdiff_t k = 0; k < n; ++k) scratch[k] = array[source[k]];
  array.swap(scratch);
}

}  // namespace ks
