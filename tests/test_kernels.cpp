// Shape functions: the identities every transfer relies on (partition of unity, linear completeness, exact
// derivatives, APIC inertia), checked through the same tensor-product Stencil the transfers use, in the
// interior and against the walls, where the stencil reaches into the ghost layers of the padded grid.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <initializer_list>
#include <random>
#include <string>
#include <tuple>
#include <type_traits>
#include <vector>

#include "engine/kernels/stencil.h"
#include "engine/state/grid.h"

namespace {

// GIMP also as the stepper builds it for 1 and 4 particles per cell (half-width 1/(2 ppc), cells), beside
// the default 2.
struct GimpOnePerCell : ks::GimpKernel {
  GimpOnePerCell() : ks::GimpKernel{0.5} {}
};
struct GimpFourPerCell : ks::GimpKernel {
  GimpFourPerCell() : ks::GimpKernel{0.125} {}
};
using AllKernels = std::tuple<ks::LinearKernel, ks::GimpKernel, GimpOnePerCell, GimpFourPerCell,
                              ks::QuadraticBSplineKernel, ks::CubicBSplineKernel>;

// A power of two, so that x / h is exact: points placed on a grid line or on a wall are exactly there.
constexpr double h = 0.125;  // m
constexpr int cells = 6;     // per axis
constexpr double box = cells * h;
constexpr int G = ks::Grid<2>::ghost_layers;

// Sums over a stencil have at most 4^3 terms of magnitude <= 1 (weights) or <= 1/h (gradients, per m), each
// within an ulp or two: a few hundred ulps bound the round-off with a wide margin.
constexpr double sum_tolerance = 1e-13;

template <int Dim>
ks::Grid<Dim> padded_grid() {
  return ks::Grid<Dim>(h, ks::IVec<Dim>::Constant(cells));
}

// For failure messages (template-list test cases are named by index).
template <class Kernel>
std::string describe(const Kernel& kernel) {
  if constexpr (std::is_base_of_v<ks::GimpKernel, Kernel>)
    return std::string(Kernel::name) + ", half-width " + std::to_string(kernel.half_width) + " cells";
  else
    return Kernel::name;
}

// Random points in the box, and each of them again with one axis pinned next to a wall: within one cell of
// either wall, exactly on the first interior grid line, exactly on the wall; then the corners.
template <int Dim>
std::vector<ks::Vec<Dim>> sample_points() {
  std::mt19937_64 rng(20240611);
  std::uniform_real_distribution<double> anywhere(0.0, box), within_cell(0.0, h);
  std::vector<ks::Vec<Dim>> points;
  for (int n = 0; n < 100; ++n) {
    ks::Vec<Dim> x;
    for (int d = 0; d < Dim; ++d) x[d] = anywhere(rng);
    points.push_back(x);
    for (int d = 0; d < Dim; ++d) {
      const double u = within_cell(rng);
      for (const double pinned : {u, h, 0.0, box - u, box - h, box}) {
        ks::Vec<Dim> y = x;
        y[d] = pinned;
        points.push_back(y);
      }
    }
  }
  for (int corner = 0; corner < (1 << Dim); ++corner) {
    ks::Vec<Dim> x;
    for (int d = 0; d < Dim; ++d) x[d] = (corner >> d) & 1 ? box : 0.0;
    points.push_back(x);
  }
  return points;
}

template <int Dim>
struct StencilNode {
  int index;  // linear index in the padded grid
  double w;
  ks::Vec<Dim> grad_w, dx;
};

// Calls check(x_p, stencil, nodes) for every sample point, with the stencil's nodes listed.
template <int Dim, class Kernel, class F>
void for_each_sample(const Kernel& kernel, F&& check) {
  const ks::Grid<Dim> grid = padded_grid<Dim>();
  for (const ks::Vec<Dim>& x : sample_points<Dim>()) {
    const ks::Stencil<Dim, Kernel> stencil(kernel, x, grid.h, grid.cells);
    const int base = grid.index(stencil.base);
    std::vector<StencilNode<Dim>> nodes;
    stencil.for_each_node(grid.stride,
                          [&](int offset, double w, const ks::Vec<Dim>& grad_w, const ks::Vec<Dim>& dx) {
                            nodes.push_back({base + offset, w, grad_w, dx});
                          });
    INFO("x_p = (" << x.transpose() << ") m");
    check(x, stencil, nodes);
  }
}

template <int Dim, class Kernel>
void check_partition_of_unity(const Kernel& kernel) {
  const ks::Grid<Dim> grid = padded_grid<Dim>();
  for_each_sample<Dim>(kernel, [&](const ks::Vec<Dim>&, const ks::Stencil<Dim, Kernel>& stencil,
                                   const std::vector<StencilNode<Dim>>& nodes) {
    // The stencil must stay inside the ghost layers, axis by axis (a linear index alone could wrap).
    for (int d = 0; d < Dim; ++d) {
      CHECK(stencil.base[d] >= -G);
      CHECK(stencil.base[d] + Kernel::support - 1 <= cells + G);
    }
    double sum_w = 0.0;
    ks::Vec<Dim> sum_grad = ks::Vec<Dim>::Zero();
    for (const StencilNode<Dim>& node : nodes) {
      CHECK(node.index >= 0);
      CHECK(node.index < static_cast<int>(grid.node_count()));
      CHECK(node.w >= 0.0);
      sum_w += node.w;
      sum_grad += node.grad_w;
    }
    CHECK(sum_w == Approx(1.0).margin(sum_tolerance));
    CHECK(sum_grad.cwiseAbs().maxCoeff() <= sum_tolerance / h);
  });
}

template <int Dim, class Kernel>
void check_linear_completeness(const Kernel& kernel) {
  const ks::Grid<Dim> grid = padded_grid<Dim>();
  for_each_sample<Dim>(kernel, [&](const ks::Vec<Dim>& x, const ks::Stencil<Dim, Kernel>&,
                                   const std::vector<StencilNode<Dim>>& nodes) {
    ks::Vec<Dim> sum_wx = ks::Vec<Dim>::Zero();
    ks::Mat<Dim> sum_grad_x = ks::Mat<Dim>::Zero();
    for (const StencilNode<Dim>& node : nodes) {
      // x_i from the node index, not from dx, so that the stencil's dx is checked against the grid too.
      const ks::Vec<Dim> x_i = grid.node_position(grid.node_of(node.index));
      CHECK((node.dx - (x_i - x)).cwiseAbs().maxCoeff() <= sum_tolerance * box);
      sum_wx += node.w * x_i;
      sum_grad_x += node.grad_w * x_i.transpose();
    }
    // Terms of size <= box (positions) and <= box / h (gradient times position).
    CHECK((sum_wx - x).cwiseAbs().maxCoeff() <= sum_tolerance * box);
    CHECK((sum_grad_x - ks::Mat<Dim>::Identity()).cwiseAbs().maxCoeff() <= sum_tolerance * box / h);
  });
}

// Fractional cell positions where a kernel's pieces meet (its derivative is not smooth there).
double distance_to_kink(double x, std::initializer_list<double> kinks) {
  const double fraction = x - std::floor(x);
  double distance = 1.0;
  for (const double kink : kinks)
    for (const double k : {kink - 1.0, kink, kink + 1.0})
      distance = std::min(distance, std::abs(fraction - k));
  return distance;
}
double distance_to_kink(const ks::LinearKernel&, double x) {
  return distance_to_kink(x, {0.0});
}
double distance_to_kink(const ks::GimpKernel& k, double x) {
  return distance_to_kink(x, {k.half_width, 1.0 - k.half_width});
}
double distance_to_kink(const ks::QuadraticBSplineKernel&, double x) {
  return distance_to_kink(x, {0.5});
}
double distance_to_kink(const ks::CubicBSplineKernel&, double x) {
  return distance_to_kink(x, {0.0});
}

// The weight node j receives from a particle at x (cells): zero outside the particle's stencil.
template <class Kernel>
double node_weight(const Kernel& kernel, double x, int j) {
  int base = 0;
  double w[Kernel::support], dw[Kernel::support];
  kernel.weights(x, cells, base, w, dw);
  const int a = j - base;
  return a >= 0 && a < Kernel::support ? w[a] : 0.0;
}

// APIC's D_p (Jiang et al. 2015, sec. 5.3): the second moment sum_i w_i (x_i - x_p)(x_i - x_p)^T is
// h^2/4 I for the quadratic and h^2/3 I for the cubic B-spline, at every point, walls included.
template <class Kernel>
constexpr double inertia_in_h2 = 0.0;
template <>
constexpr double inertia_in_h2<ks::QuadraticBSplineKernel> = 0.25;
template <>
constexpr double inertia_in_h2<ks::CubicBSplineKernel> = 1.0 / 3.0;

template <int Dim, class Kernel>
void check_apic_inertia(const Kernel& kernel) {
  const double expected = inertia_in_h2<Kernel> * h * h;
  for_each_sample<Dim>(kernel, [&](const ks::Vec<Dim>&, const ks::Stencil<Dim, Kernel>& stencil,
                                   const std::vector<StencilNode<Dim>>& nodes) {
    // Terms of size <= (2h)^2: the same relative round-off as the weights.
    const double tolerance = sum_tolerance * 4 * h * h;
    const ks::Vec<Dim> inertia = stencil.inertia();
    for (int d = 0; d < Dim; ++d) CHECK(inertia[d] == Approx(expected).margin(tolerance));
    // The full moment is diagonal, which is what lets inertia() return only the diagonal.
    ks::Mat<Dim> moment = ks::Mat<Dim>::Zero();
    for (const StencilNode<Dim>& node : nodes) moment += node.w * node.dx * node.dx.transpose();
    CHECK((moment - expected * ks::Mat<Dim>::Identity()).cwiseAbs().maxCoeff() <= tolerance);
  });
}

}  // namespace

TEMPLATE_LIST_TEST_CASE("kernels are a partition of unity with zero gradient sum, inside the padded grid",
                        "[kernels]", AllKernels) {
  const TestType kernel{};
  INFO(describe(kernel));
  check_partition_of_unity<2>(kernel);
  check_partition_of_unity<3>(kernel);
}

TEMPLATE_LIST_TEST_CASE("kernels reproduce linear fields and their gradient", "[kernels]", AllKernels) {
  const TestType kernel{};
  INFO(describe(kernel));
  check_linear_completeness<2>(kernel);
  check_linear_completeness<3>(kernel);
}

TEMPLATE_LIST_TEST_CASE("kernel derivatives match central differences of the weights away from kinks",
                        "[kernels]", AllKernels) {
  const TestType kernel{};
  INFO(describe(kernel));
  // Step in cells: round-off eps / step ~ 2e-10; truncation step^2 |w'''| / 6 < 1e-12 (cubic: |w'''| <= 3;
  // the others are piecewise polynomials of degree <= 2, exact). Points within 100 steps of a kink are
  // skipped.
  constexpr double step = 1e-6, tolerance = 1e-8;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> anywhere(0.0, cells);
  int checked = 0;
  for (int n = 0; n < 2000; ++n) {
    const double x = anywhere(rng);
    if (distance_to_kink(kernel, x) < 100 * step) continue;
    int base = 0;
    double w[TestType::support], dw[TestType::support];
    kernel.weights(x, cells, base, w, dw);
    for (int a = 0; a < TestType::support; ++a) {
      const double difference =
          (node_weight(kernel, x + step, base + a) - node_weight(kernel, x - step, base + a)) / (2 * step);
      INFO("x = " << x << " cells, node " << base + a);
      CHECK(dw[a] == Approx(difference).margin(tolerance));
    }
    ++checked;
  }
  CHECK(checked > 1500);  // the kink filter must not have emptied the sample
}

TEMPLATE_TEST_CASE("APIC inertia is h^2/4 for bspline2 and h^2/3 for bspline3 in every axis", "[kernels]",
                   ks::QuadraticBSplineKernel, ks::CubicBSplineKernel) {
  const TestType kernel{};
  INFO(describe(kernel));
  check_apic_inertia<2>(kernel);
  check_apic_inertia<3>(kernel);
}

TEST_CASE("Grid::node_of inverts Grid::index over the padded grid, ghosts included", "[kernels]") {
  const ks::Grid<3> grid = padded_grid<3>();
  std::size_t physical = 0;
  for (int i = 0; i < static_cast<int>(grid.node_count()); ++i) {
    const ks::IVec<3> node = grid.node_of(i);
    REQUIRE(grid.index(node) == i);
    physical += grid.is_physical(node);
  }
  CHECK(physical == static_cast<std::size_t>((cells + 1) * (cells + 1) * (cells + 1)));
}

// The 2D stencil of the branch-free kernels takes both axes at once (Stencil's weights_in_pairs): each
// axis must hold the bits of the kernel's scalar form, with h not a power of two so that every product
// rounds.
TEMPLATE_TEST_CASE("a 2D stencil formed two axes at a time has the bits of the scalar form, axis by axis",
                   "[kernels]", ks::QuadraticBSplineKernel, ks::CubicBSplineKernel) {
  static_assert(ks::Stencil<2, TestType>::weights_in_pairs);
  constexpr int N = TestType::support;
  const double h_rounding = 0.01, inv_h = 1.0 / h_rounding;
  const ks::IVec<2> grid_cells(100, 200);
  std::mt19937_64 rng(20261221);
  std::uniform_real_distribution<double> along_x(0.0, 1.0), along_y(0.0, 2.0);
  std::vector<ks::Vec<2>> points = {{0.0, 0.0}, {1.0, 2.0}, {0.005, 0.015}, {-0.0, 0.5}};
  for (int k = 0; k < 2000; ++k) points.emplace_back(along_x(rng), along_y(rng));
  for (const ks::Vec<2>& x : points) {
    const ks::Stencil<2, TestType> paired(TestType{}, x, h_rounding, inv_h, grid_cells);
    for (int d = 0; d < 2; ++d) {
      const double xc = x[d] * inv_h;
      int base = 0;
      double w[N], dw[N], dist[N];
      TestType{}.weights(xc, grid_cells[d], base, w, dw);
      for (int a = 0; a < N; ++a) {
        dw[a] *= inv_h;
        dist[a] = (base + a - xc) * h_rounding;
      }
      INFO("x = (" << x[0] << ", " << x[1] << "), axis " << d);
      CHECK(paired.base[d] == base);
      CHECK(std::memcmp(paired.w[d], w, sizeof w) == 0);
      CHECK(std::memcmp(paired.dw[d], dw, sizeof dw) == 0);
      CHECK(std::memcmp(paired.dist[d], dist, sizeof dist) == 0);
    }
  }
}

TEST_CASE("fast_floor of a pair of doubles is the scalar fast_floor of each", "[kernels]") {
  const double values[] = {
      0.0, -0.0, 0.5, -0.5, 1.0, -1.0, 2.999999999, -2.000000001, 1e9, -1e9, 0.49999999999999994};
  for (double a : values)
    for (double b : values) {
      const ks::IntPair floors = ks::fast_floor(ks::DoublePair{a, b});
      CHECK(floors[0] == ks::fast_floor(a));
      CHECK(floors[1] == ks::fast_floor(b));
    }
}
