#pragma once
// Reordering arrays by a gather, new[k] = old[source[k]], in parallel, through scratch arrays the caller
// keeps between calls (a fresh one would be page-faulted in every time). Observers that keep arrays in
// particle order use it when the particles are re-sorted; the particles' own arrays go all in one parallel
// region, through gather_share (Particles::permute).
#include <cstddef>
#include <cstdint>
#include <tuple>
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

// Every one of `arrays` reordered, all in one parallel region (a region's fork and join costs more than
// gathering a small array), each through its own scratch array in `scratch` (the same types in the same
// order); empty arrays stay empty.
template <class... T>
void gather_all(const std::vector<std::uint32_t>& source, std::tuple<std::vector<T>...>& scratch,
                std::vector<T>&... arrays) {
  std::apply([&](auto&... into) { ((arrays.empty() ? void() : into.resize(source.size())), ...); }, scratch);
  parallel_region([&] {
    std::apply([&](auto&... into) { ((arrays.empty() ? void() : gather_share(arrays, source, into)), ...); },
               scratch);
  });
  std::apply([&](auto&... into) { ((arrays.empty() ? void() : arrays.swap(into)), ...); }, scratch);
}

}  // namespace ks
