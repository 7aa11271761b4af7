#pragma once
// Visiting every multi-index of a box, the one loop the staggered pressure fields and their stages share.
#include "engine/core/types.h"

namespace ks {

// f(index) for every index with lo <= index <= hi (inclusive, per axis), x fastest; nothing for an empty
// box.
template <int Dim, class F>
void for_each_index_in_box(const IVec<Dim>& lo, const IVec<Dim>& hi, F&& f) {
  for (int d = 0; d < Dim; ++d)
    if (hi[d] < lo[d]) return;
  IVec<Dim> index = lo;
  while (true) {
    f(static_cast<const IVec<Dim>&>(index));
    int d = 0;
    while (d < Dim && ++index[d] > hi[d]) index[d] = lo[d], ++d;
    if (d == Dim) return;
  }
}

}  // namespace ks
