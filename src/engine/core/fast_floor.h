#pragma once

namespace ks {

// Two doubles and two ints in one register (GCC's vector extensions): the two axes of a 2D stencil formed
// at once, each lane with the IEEE operations and the bits of the scalar form.
using DoublePair = double __attribute__((vector_size(16)));
using IntPair = int __attribute__((vector_size(8)));

// floor(x) as an int without a libm call (std::floor is one on baseline x86-64), exact for |x| < 2^31.
inline int fast_floor(double x) {
  const int truncated = static_cast<int>(x);
  return truncated - (x < truncated);
}
// The same in each lane (the comparison's true is -1).
inline IntPair fast_floor(DoublePair x) {
  const IntPair truncated = __builtin_convertvector(x, IntPair);
  return truncated + __builtin_convertvector(x < __builtin_convertvector(truncated, DoublePair), IntPair);
}

// An index as a coordinate: the conversion the scalar expression `x - base` makes implicitly.
inline double as_real(int i) {
  return i;
}
inline DoublePair as_real(IntPair i) {
  return __builtin_convertvector(i, DoublePair);
}

}  // namespace ks
