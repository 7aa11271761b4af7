#pragma once

namespace ks {

// floor(x) as an int without a libm call (std::floor is one on baseline x86-64), exact for |x| < 2^31.
inline int fast_floor(double x) {
  const int truncated = static_cast<int>(x);
  return truncated - (x < truncated);
}

}  // namespace ks
