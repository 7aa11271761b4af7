#pragma once
// Reordering an array by a gather, new[k] = old[source[k]], in parallel, through a scratch array the caller
// keeps between calls (a fresh one would be page-faulted in every time). Observers that keep arrays in
// particle order use it when the particles are re-sorted; the particles' own arrays go all in one parallel
// region, through gather_share (Particles::permute).
#include <cstddef>
#include <cstdint>
#include <vector>

#include "engine/executor/parallel_region.h"

namespace ks {

// into[k] = from[source[k]], `into` sized already: this thread's static share of k when called inside a
// parallel region (no barrier at the end: the caller places it), all of k outside one.
template <class T>
void gather_share(const std::vector<T>& from, const std::vector<std::uint32_t>& source,
                  std::vector<T>& into) {
  const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(source.size());
#pragma omp for schedule(static) nowait
  for (std::ptrdiff_t k = 0; k < n; ++k) into[k] = from[source[k]];
}

template <class T>
void gather(std::vector<T>& array, const std::vector<std::uint32_t>& source, std::vector<T>& scratch) {
  if (array.empty()) return;
  scratch.resize(source.size());
  parallel_region([&] { gather_share(array, source, scratch); });
  array.swap(scratch);
}

}  // namespace ks
