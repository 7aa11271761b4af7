#pragma once
// A fixed number K of doubles operated on lane by lane, held as 4-wide and 2-wide vectors (GCC's vector
// extensions): one AVX instruction per four lanes where the build targets AVX, an SSE2 instruction per
// two otherwise. Each lane's result is the IEEE operation on that lane's operands, the same bits as the
// scalar expression; the transfers use it for a row of a stencil's nodes (the K = 2N components of N
// nodes' vectors stored one after another), where the lanes are independent nodes and components, so no
// sum is reassociated.
#include <array>
#include <cstring>

namespace ks {

template <int K>
struct Lanes {
  using Quad = double __attribute__((vector_size(32)));
  using Pair = double __attribute__((vector_size(16)));
#ifdef __AVX__
  static constexpr int quads = K / 4;
#else
  static constexpr int quads = 0;  // GCC lowers a 32-byte vector through memory where no register holds it
#endif
  static constexpr int pairs = (K - 4 * quads) / 2, singles = K % 2;
  std::array<Quad, quads> q;
  std::array<Pair, pairs> p;
  std::array<double, singles> s;

  [[gnu::always_inline]] static Lanes load(const double* x) {
    Lanes r;
    if constexpr (quads > 0) std::memcpy(r.q.data(), x, sizeof(Quad) * quads);
    if constexpr (pairs > 0) std::memcpy(r.p.data(), x + 4 * quads, sizeof(Pair) * pairs);
    if constexpr (singles > 0) r.s[0] = x[4 * quads + 2 * pairs];
    return r;
  }
  // Every lane x.
  [[gnu::always_inline]] static Lanes all(double x) {
    Lanes r;
    for (auto& v : r.q) v = Quad{x, x, x, x};
    for (auto& v : r.p) v = Pair{x, x};
    for (auto& v : r.s) v = x;
    return r;
  }
  // Lane k holds pattern[k % 2]: a 2D vector repeated along a row of nodes.
  [[gnu::always_inline]] static Lanes repeat(double x, double y) {
    static_assert(K % 2 == 0);
    Lanes r;
    for (auto& v : r.q) v = Quad{x, y, x, y};
    for (auto& v : r.p) v = Pair{x, y};
    return r;
  }
  [[gnu::always_inline]] void store(double* x) const {
    if constexpr (quads > 0) std::memcpy(x, q.data(), sizeof(Quad) * quads);
    if constexpr (pairs > 0) std::memcpy(x + 4 * quads, p.data(), sizeof(Pair) * pairs);
    if constexpr (singles > 0) x[4 * quads + 2 * pairs] = s[0];
  }
  // x[k] = x[k] + lane k: the scalar `x += value` of every lane, in one pass.
  [[gnu::always_inline]] void add_to(double* x) const { (load(x) + *this).store(x); }

  // Lane by lane; the operators are spelled out, not passed as functions returning vectors (whose ABI
  // depends on the instruction set).
  [[gnu::always_inline]] friend Lanes operator+(const Lanes& a, const Lanes& b) {
    Lanes r;
    for (int i = 0; i < quads; ++i) r.q[i] = a.q[i] + b.q[i];
    for (int i = 0; i < pairs; ++i) r.p[i] = a.p[i] + b.p[i];
    for (int i = 0; i < singles; ++i) r.s[i] = a.s[i] + b.s[i];
    return r;
  }
  [[gnu::always_inline]] friend Lanes operator-(const Lanes& a, const Lanes& b) {
    Lanes r;
    for (int i = 0; i < quads; ++i) r.q[i] = a.q[i] - b.q[i];
    for (int i = 0; i < pairs; ++i) r.p[i] = a.p[i] - b.p[i];
    for (int i = 0; i < singles; ++i) r.s[i] = a.s[i] - b.s[i];
    return r;
  }
  [[gnu::always_inline]] friend Lanes operator*(const Lanes& a, const Lanes& b) {
    Lanes r;
    for (int i = 0; i < quads; ++i) r.q[i] = a.q[i] * b.q[i];
    for (int i = 0; i < pairs; ++i) r.p[i] = a.p[i] * b.p[i];
    for (int i = 0; i < singles; ++i) r.s[i] = a.s[i] * b.s[i];
    return r;
  }
};

}  // namespace ks
