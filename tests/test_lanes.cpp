// Lanes (engine/core/lanes.h), the row form of the transfers' node loops: every lane must carry the same
// bits as the scalar expression it stands for, whatever the vector width the build targets.
#include <array>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include "engine/core/lanes.h"

namespace {

template <int K>
std::array<double, K> random_lanes(std::mt19937_64& rng) {
  // Magnitudes over many decades, both signs, with a signed zero and a subnormal among them.
  std::uniform_real_distribution<double> mantissa(-1.0, 1.0);
  std::uniform_int_distribution<int> exponent(-40, 40);
  std::array<double, K> x;
  for (double& v : x) v = std::ldexp(mantissa(rng), exponent(rng));
  if (K > 1) x[1] = -0.0;
  if (K > 2) x[2] = std::numeric_limits<double>::denorm_min() * 3.0;
  return x;
}

template <int K>
bool same_bits(const std::array<double, K>& a, const std::array<double, K>& b) {
  return std::memcmp(a.data(), b.data(), sizeof(double) * K) == 0;
}

}  // namespace

TEMPLATE_TEST_CASE_SIG("Lanes gives every lane the bits of the scalar expression, P2G's row forms included",
                       "[lanes]", ((int K), K), 2, 3, 4, 6, 8) {
  using L = ks::Lanes<K>;
  std::mt19937_64 rng(K);
  for (int trial = 0; trial < 200; ++trial) {
    const auto a = random_lanes<K>(rng), b = random_lanes<K>(rng), c = random_lanes<K>(rng);
    const auto d = random_lanes<K>(rng), nodal = random_lanes<K>(rng);
    const double s = a[0] * 0.37, x = b[0], y = c[0];
    std::array<double, K> scalar, lanes, repeated;
    for (int k = 0; k < K; ++k) repeated[k] = k % 2 == 0 ? x : y;
    // The gradient form's force row: nodal += w mg - (s_x dw + s_y w), with w = w_a w_b.
    for (int k = 0; k < K; ++k) {
      const double w = a[k] * s;
      scalar[k] = nodal[k] + (w * repeated[k] - (b[k] * c[k] + d[k] * a[k]));
    }
    lanes = nodal;
    const L w = L::load(a.data()) * L::all(s);
    L pattern = L::load(repeated.data());
    if constexpr (K % 2 == 0) pattern = L::repeat(x, y);
    (w * pattern - (L::load(b.data()) * L::load(c.data()) + L::load(d.data()) * L::load(a.data())))
        .add_to(lanes.data());
    CHECK(same_bits<K>(scalar, lanes));
    // The momentum row: nodal += w (momentum_b + affine_x).
    for (int k = 0; k < K; ++k) scalar[k] = nodal[k] + (a[k] * s) * (repeated[k] + b[k]);
    lanes = nodal;
    (w * (pattern + L::load(b.data()))).add_to(lanes.data());
    CHECK(same_bits<K>(scalar, lanes));
  }
}

TEST_CASE("Lanes::add_to writes its K doubles and not one beyond", "[lanes]") {
  std::array<double, 8> x{1, 2, 3, 4, 5, 6, 7, 8};
  ks::Lanes<6>::all(0.5).add_to(x.data());
  CHECK(x == std::array<double, 8>{1.5, 2.5, 3.5, 4.5, 5.5, 6.5, 7, 8});
  ks::Lanes<3>::all(-1.0).add_to(x.data() + 4);
  CHECK(x == std::array<double, 8>{1.5, 2.5, 3.5, 4.5, 4.5, 5.5, 6, 8});
}
