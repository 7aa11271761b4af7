// Transfers: P2G and G2P against their defining sums (the reference for every optimised loop), what they
// conserve (mass, linear momentum, and with APIC angular momentum), the force P2G assembles, and the
// symmetry-plane walls as the method of images they claim to be.
#include <Eigen/Geometry>  // cross products
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <random>
#include <tuple>
#include <utility>
#include <vector>

#include "engine/boundary/symmetry_planes.h"
#include "engine/executor/particle_bins.h"
#include "engine/kernels/stencil.h"
#include "engine/state/grid.h"
#include "engine/state/particles.h"
#include "engine/transfers/g2p.h"
#include "engine/transfers/p2g.h"

namespace {

using AllKernels =
    std::tuple<ks::LinearKernel, ks::GimpKernel, ks::QuadraticBSplineKernel, ks::CubicBSplineKernel>;

constexpr double h = 0.125;  // m; a power of two, so that particles placed on a wall are exactly on it
constexpr int cells = 8;     // per axis
constexpr double box = cells * h;
constexpr int G = ks::Grid<2>::ghost_layers;
// Enough particles that every node of the small grid gets many contributions; few, so the tests stay fast.
template <int Dim>
constexpr int particle_count = Dim == 2 ? 200 : 60;
constexpr ks::P2GFields mass_and_momentum{true, true, false};
constexpr ks::P2GFields force_only{false, false, true};

// Each total below sums some 10^4 contributions; its round-off stays under n eps ~ 1e-12 of the sum of the
// contributions' magnitudes (the `scale` passed with each check).
constexpr double relative_round_off = 1e-12;

template <int Dim>
ks::Grid<Dim> cubic_grid(int cell_count) {
  return ks::Grid<Dim>(h, ks::IVec<Dim>::Constant(cell_count));
}

template <int Dim>
ks::Vec<Dim> random_vec(std::mt19937_64& rng, double lo, double hi) {
  std::uniform_real_distribution<double> uniform(lo, hi);
  ks::Vec<Dim> v;
  for (int d = 0; d < Dim; ++d) v[d] = uniform(rng);
  return v;
}

// Particles at the given positions with random masses, velocities and APIC affine matrices; the affine
// part C (x_i - x_p), up to 8/s times 2h, is as large as the velocity, so that an error in it shows.
template <int Dim>
ks::Particles<Dim> particles_at(const std::vector<ks::Vec<Dim>>& positions, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> mass(0.5, 1.5);  // kg
  ks::Particles<Dim> particles;
  for (const ks::Vec<Dim>& x : positions) {
    particles.position.push_back(x);
    particles.velocity.push_back(random_vec<Dim>(rng, -1.0, 1.0));
    particles.mass.push_back(mass(rng));
    particles.reference_volume.push_back(std::pow(0.5 * h, Dim));  // 2 particles per cell and axis
    particles.J.push_back(1.0);
    ks::Mat<Dim> C;
    for (int d = 0; d < Dim; ++d) C.col(d) = random_vec<Dim>(rng, -8.0, 8.0);
    particles.affine.push_back(C);
  }
  return particles;
}

// Particles at least two cells from every wall: no stencil reaches a wall node, so the transfers are seen
// on their own (the walls are tested at the end of this file).
template <int Dim>
ks::Particles<Dim> interior_particles(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<ks::Vec<Dim>> positions(particle_count<Dim>);
  for (ks::Vec<Dim>& x : positions) x = random_vec<Dim>(rng, 2 * h, box - 2 * h);
  return particles_at(positions, rng);
}

template <bool Apic, ks::P2GFields Fields, ks::ForceKind Force = ks::ForceKind::gradient, int Dim, class Kernel>
void scatter(const Kernel& kernel, const ks::Particles<Dim>& particles, ks::Grid<Dim>& grid,
             const std::vector<ks::Mat<Dim>>& volume_stress = {},
             const ks::Vec<Dim>& gravity = ks::Vec<Dim>::Zero()) {
  ks::ParticleBins<Dim> bins(grid);
  bins.build(particles.position, grid);
  ks::p2g<Dim, Kernel, Apic, Fields, Force>(kernel, particles, volume_stress, gravity, bins, grid);
}

// v_i = p_i / m_i where a node has mass, the way the stepper derives FLIP's v^n.
template <int Dim>
void set_velocity_from_momentum(ks::Grid<Dim>& grid) {
  for (std::size_t i = 0; i < grid.node_count(); ++i)
    grid.velocity[i] =
        grid.mass[i] > 0.0 ? ks::Vec<Dim>(grid.momentum[i] / grid.mass[i]) : ks::Vec<Dim>::Zero();
}

template <ks::VelocityRule Rule, int Dim, class Kernel>
void gather_velocity(const Kernel& kernel, const ks::Grid<Dim>& grid, ks::Particles<Dim>& particles) {
  ks::G2PFields<Dim> fields;
  fields.motion = &grid.velocity;
  ks::g2p<Dim, Kernel, Rule, ks::DeformationKind::J, ks::G2PParts{true, false, false}>(kernel, fields, 0.0,
                                                                                       grid, particles);
}

// Calls f(linear index, physical node index) for every node of the grid, ghosts included.
template <int Dim, class F>
void for_each_grid_node(const ks::Grid<Dim>& grid, F&& f) {
  for (int index = 0; index < static_cast<int>(grid.node_count()); ++index) {
    ks::IVec<Dim> node;
    for (int d = Dim - 1, rest = index; d >= 0; --d) {
      node[d] = rest / grid.stride[d] - G;
      rest %= grid.stride[d];
    }
    f(index, node);
  }
}

double total(const std::vector<double>& values) {
  return std::accumulate(values.begin(), values.end(), 0.0);
}
template <int Dim>
ks::Vec<Dim> total(const std::vector<ks::Vec<Dim>>& values) {
  return std::accumulate(values.begin(), values.end(), ks::Vec<Dim>::Zero().eval());
}

template <int Dim>
ks::Vec<Dim> particle_momentum(const ks::Particles<Dim>& particles) {
  ks::Vec<Dim> sum = ks::Vec<Dim>::Zero();
  for (std::size_t p = 0; p < particles.size(); ++p) sum += particles.mass[p] * particles.velocity[p];
  return sum;
}

// The sum of the magnitudes of the momentum contributions w m_p (v_p + C_p dx), for round-off bounds.
template <int Dim>
double momentum_scale(const ks::Particles<Dim>& particles) {
  double sum = 0.0;
  for (std::size_t p = 0; p < particles.size(); ++p)
    sum += particles.mass[p] * (particles.velocity[p].norm() + 2 * h * particles.affine[p].norm());
  return sum;
}

template <class A, class B>
void check_close(const Eigen::MatrixBase<A>& actual, const Eigen::MatrixBase<B>& expected, double scale) {
  INFO("actual (" << actual.transpose() << "), expected (" << expected.transpose() << ")");
  CHECK((actual - expected).cwiseAbs().maxCoeff() <= relative_round_off * scale);
}

// a x b, as a 3-vector in 2D too (only z).
template <int Dim>
Eigen::Vector3d cross(const ks::Vec<Dim>& a, const ks::Vec<Dim>& b) {
  if constexpr (Dim == 2)
    return {0.0, 0.0, a[0] * b[1] - a[1] * b[0]};
  else
    return a.cross(b);
}

// The vector with components eps_kab M_ba: for M = C D, the angular momentum per unit mass of the affine
// velocity field C (x - x_p) about x_p, sum_i w_i dx_i x C dx_i (dx_i = x_i - x_p).
template <int Dim>
Eigen::Vector3d affine_spin(const ks::Mat<Dim>& M) {
  if constexpr (Dim == 2)
    return {0.0, 0.0, M(1, 0) - M(0, 1)};
  else
    return {M(2, 1) - M(1, 2), M(0, 2) - M(2, 0), M(1, 0) - M(0, 1)};
}

// APIC particle angular momentum. A particle carries the velocity field v_p + C_p (x - x_p); P2G puts
// w_i m_p (v_p + C_p dx_i) on node i, whose angular momentum sums to
//   sum_i (x_p + dx_i) x w_i m_p (v_p + C_p dx_i) = m_p x_p x v_p + m_p sum_i w_i dx_i x C_p dx_i
// (as sum_i w_i dx_i = 0). The last sum has components eps_kab (C_p D_p)_ba, with the second moment
// D_p = sum_i w_i dx_i dx_i^T diagonal for tensor-product kernels. So in 2D
//   L_p = m_p (x_p x v_p) + m_p [(C_p D_p)_yx - (C_p D_p)_xy].
template <int Dim, class Kernel>
Eigen::Vector3d particle_angular_momentum(const Kernel& kernel, const ks::Particles<Dim>& particles,
                                          const ks::Grid<Dim>& grid) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (std::size_t p = 0; p < particles.size(); ++p) {
    const ks::Stencil<Dim, Kernel> stencil(kernel, particles.position[p], grid.h, grid.cells);
    const ks::Mat<Dim> CD = particles.affine[p] * stencil.inertia().asDiagonal();
    sum +=
        particles.mass[p] * (cross<Dim>(particles.position[p], particles.velocity[p]) + affine_spin<Dim>(CD));
  }
  return sum;
}

template <int Dim>
Eigen::Vector3d grid_angular_momentum(const ks::Grid<Dim>& grid) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for_each_grid_node(grid, [&](int i, const ks::IVec<Dim>& node) {
    sum += cross<Dim>(grid.node_position(node), grid.momentum[i]);
  });
  return sum;
}

template <int Dim, bool Apic, class Kernel>
void check_p2g_conserves_mass_and_momentum(const Kernel& kernel) {
  const ks::Particles<Dim> particles = interior_particles<Dim>(11);
  ks::Grid<Dim> grid = cubic_grid<Dim>(cells);
  scatter<Apic, mass_and_momentum>(kernel, particles, grid);
  CHECK(total(grid.mass) == Approx(total(particles.mass)).margin(relative_round_off * total(particles.mass)));
  // With APIC the affine part adds sum_i w_i C_p dx_i = 0: no net momentum.
  check_close(total(grid.momentum), particle_momentum(particles), momentum_scale(particles));
}

template <int Dim, ks::VelocityRule Rule, class Kernel>
void check_g2p_returns_grid_momentum(const Kernel& kernel) {
  ks::Particles<Dim> particles = interior_particles<Dim>(12);
  ks::Grid<Dim> grid = cubic_grid<Dim>(cells);
  scatter<true, mass_and_momentum>(kernel, particles, grid);
  set_velocity_from_momentum(grid);
  // sum_p m_p sum_i w_ip v_i = sum_i m_i v_i: exactly the grid momentum whatever the field v_i.
  const ks::Vec<Dim> grid_momentum = total(grid.momentum);
  const double scale = momentum_scale(particles);
  gather_velocity<Rule>(kernel, grid, particles);
  check_close(particle_momentum(particles), grid_momentum, scale);
}

template <int Dim, class Kernel>
void check_apic_conserves_angular_momentum(const Kernel& kernel) {
  ks::Particles<Dim> particles = interior_particles<Dim>(13);
  ks::Grid<Dim> grid = cubic_grid<Dim>(cells);
  const double scale = 2 * box * momentum_scale(particles);  // |x_i| < 2 box
  const Eigen::Vector3d before = particle_angular_momentum(kernel, particles, grid);

  scatter<true, mass_and_momentum>(kernel, particles, grid);
  const Eigen::Vector3d on_grid = grid_angular_momentum(grid);
  check_close(on_grid, before, scale);

  // G2P: B_p = sum_i w_i v_i dx_i^T, C_p D_p = B_p, so m_p (x_p x v_p) + m_p eps_kab (B_p)_ba =
  // sum_i w_i m_p x_i x v_i, which sums over the particles to sum_i x_i x m_i v_i.
  set_velocity_from_momentum(grid);
  gather_velocity<ks::VelocityRule::apic>(kernel, grid, particles);
  check_close(particle_angular_momentum(kernel, particles, grid), on_grid, scale);

  // The affine term must carry weight, or dropping it would go unnoticed.
  ks::Particles<Dim> without_affine = particles;
  for (ks::Mat<Dim>& C : without_affine.affine) C.setZero();
  CHECK((particle_angular_momentum(kernel, without_affine, grid) - on_grid).norm() >
        1e6 * relative_round_off * scale);
}

template <int Dim, ks::ForceKind Force = ks::ForceKind::gradient, class Kernel>
void check_p2g_force(const Kernel& kernel, bool with_stress) {
  const ks::Particles<Dim> particles = interior_particles<Dim>(14);
  ks::Vec<Dim> gravity = ks::Vec<Dim>::Zero();
  gravity[Dim - 1] = -9.81;  // m/s^2
  std::mt19937_64 rng(15);
  std::vector<ks::Mat<Dim>> volume_stress;
  double scale = 0.0;  // magnitudes of w m g and V sigma grad w (sum_i |grad w_i| < 2 Dim / h)
  for (std::size_t p = 0; p < particles.size(); ++p) {
    ks::Mat<Dim> sigma = ks::Mat<Dim>::Zero();  // Pa, symmetric as a Cauchy stress is
    if (with_stress)
      for (int d = 0; d < Dim; ++d) sigma.col(d) = random_vec<Dim>(rng, -1e3, 1e3);
    volume_stress.push_back(particles.reference_volume[p] * 0.5 * (sigma + sigma.transpose()));
    scale += particles.mass[p] * gravity.norm() + volume_stress[p].norm() * 2 * Dim / h;
  }
  ks::Grid<Dim> grid = cubic_grid<Dim>(cells);
  scatter<false, force_only, Force>(kernel, particles, grid, volume_stress, gravity);

  // Internal forces are equal and opposite (sum_i g_i = 0) and, for a symmetric stress, torque-free
  // (sum_i x_i x V sigma g_i has components eps_kab (V sigma)_ba, as sum_i g_i x_i^T = I), for both forms
  // g_i: grad w_i, and MLS's w_i D^-1 (x_i - x_p), whose sums are D^-1 sum_i w_i dx_i = 0 and
  // D^-1 sum_i w_i dx_i (x_p + dx_i)^T = D^-1 D = I.
  ks::Vec<Dim> weight = ks::Vec<Dim>::Zero();
  Eigen::Vector3d gravity_torque = Eigen::Vector3d::Zero();
  for (std::size_t p = 0; p < particles.size(); ++p) {
    weight += particles.mass[p] * gravity;
    gravity_torque += cross<Dim>(particles.position[p], ks::Vec<Dim>(particles.mass[p] * gravity));
  }
  check_close(total(grid.force), weight, scale);
  Eigen::Vector3d torque = Eigen::Vector3d::Zero();
  for_each_grid_node(grid, [&](int i, const ks::IVec<Dim>& node) {
    torque += cross<Dim>(grid.node_position(node), grid.force[i]);
  });
  check_close(torque, gravity_torque, 2 * box * scale);
}

// Particles anywhere in the box, the corners included, so that the stencils also reach ghost nodes.
template <int Dim>
ks::Particles<Dim> particles_anywhere(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<ks::Vec<Dim>> positions{ks::Vec<Dim>::Zero(), ks::Vec<Dim>::Constant(box)};
  for (int n = 0; n < particle_count<Dim>; ++n) positions.push_back(random_vec<Dim>(rng, 0.0, box));
  ks::Particles<Dim> particles = particles_at(positions, rng);
  for (std::size_t p = 0; p < particles.size(); ++p) {
    ks::Mat<Dim> F = ks::Mat<Dim>::Identity();
    for (int d = 0; d < Dim; ++d) F.col(d) += random_vec<Dim>(rng, -0.1, 0.1);
    particles.deformation_gradient.push_back(F);
    particles.observed_deformation_gradient.push_back(F.transpose());
    particles.J[p] = F.determinant();
    particles.velocity_gradient.push_back(ks::Mat<Dim>::Zero());
  }
  return particles;
}

// P2G's defining sums (p2g.h's header) written plainly over Stencil::for_each_node: the reference that an
// optimised scatter must reproduce node by node.
template <int Dim, class Kernel>
void reference_p2g(const Kernel& kernel, const ks::Particles<Dim>& particles, bool apic, bool mls,
                   const std::vector<ks::Mat<Dim>>& volume_stress, const ks::Vec<Dim>& gravity,
                   ks::Grid<Dim>& grid) {
  for (std::size_t p = 0; p < particles.size(); ++p) {
    const ks::Stencil<Dim, Kernel> stencil(kernel, particles.position[p], grid.h, grid.cells);
    const int base = grid.index(stencil.base);
    const double m = particles.mass[p];
    const ks::Mat<Dim> C = apic ? particles.affine[p] : ks::Mat<Dim>::Zero();
    stencil.for_each_node(grid.stride,
                          [&](int offset, double w, const ks::Vec<Dim>& grad_w, const ks::Vec<Dim>& dx) {
                            const int i = base + offset;
                            grid.mass[i] += w * m;
                            grid.momentum[i] += w * m * (particles.velocity[p] + C * dx);
                            // MLS-MPM: D_p = inertia_in_cells h^2 I for the B-splines.
                            const ks::Vec<Dim> g =
                                mls ? ks::Vec<Dim>(w * dx / (Kernel::inertia_in_cells * grid.h * grid.h)) : grad_w;
                            grid.force[i] += w * m * gravity - volume_stress[p] * g;
                          });
  }
}

template <int Dim, bool Apic, ks::ForceKind Force = ks::ForceKind::gradient, class Kernel>
void check_p2g_matches_reference(const Kernel& kernel) {
  const ks::Particles<Dim> particles = particles_anywhere<Dim>(18);
  ks::Vec<Dim> gravity = ks::Vec<Dim>::Zero();
  gravity[Dim - 1] = -9.81;  // m/s^2
  // Not symmetric: the formula does not rely on symmetry, so a transposed index in the scatter shows.
  std::mt19937_64 rng(19);
  std::vector<ks::Mat<Dim>> volume_stress;
  double force_scale = 0.0;
  for (std::size_t p = 0; p < particles.size(); ++p) {
    ks::Mat<Dim> Vsigma;  // N m (per unit thickness in 2D)
    for (int d = 0; d < Dim; ++d) Vsigma.col(d) = random_vec<Dim>(rng, -10.0, 10.0);
    volume_stress.push_back(Vsigma);
    force_scale += particles.mass[p] * gravity.norm() + Vsigma.norm() * 2 * Dim / h;
  }
  constexpr ks::P2GFields all_fields{true, true, true};
  ks::Grid<Dim> grid = cubic_grid<Dim>(cells), reference = cubic_grid<Dim>(cells);
  scatter<Apic, all_fields, Force>(kernel, particles, grid, volume_stress, gravity);
  reference_p2g(kernel, particles, Apic, Force == ks::ForceKind::mls, volume_stress, gravity, reference);

  const double mass_scale = total(particles.mass), momentum = momentum_scale(particles);
  for_each_grid_node(grid, [&](int i, const ks::IVec<Dim>& node) {
    INFO("node (" << node.transpose() << ")");
    CHECK(grid.mass[i] == Approx(reference.mass[i]).margin(relative_round_off * mass_scale));
    check_close(grid.momentum[i], reference.momentum[i], momentum);
    check_close(grid.force[i], reference.force[i], force_scale);
  });
}

// G2P's defining sums (g2p.h's header) written plainly over Stencil::for_each_node.
template <int Dim>
struct GatherSums {
  ks::Vec<Dim> v = ks::Vec<Dim>::Zero(), v_flip = ks::Vec<Dim>::Zero();
  ks::Mat<Dim> B = ks::Mat<Dim>::Zero(), L = ks::Mat<Dim>::Zero();
};

template <int Dim, class Kernel>
GatherSums<Dim> reference_gather(const ks::Stencil<Dim, Kernel>& stencil, const ks::Grid<Dim>& grid,
                                 const ks::G2PFields<Dim>& fields, bool mls) {
  GatherSums<Dim> sums;
  const int base = grid.index(stencil.base);
  stencil.for_each_node(grid.stride,
                        [&](int offset, double w, const ks::Vec<Dim>& grad_w, const ks::Vec<Dim>& dx) {
                          const int i = base + offset;
                          const ks::Vec<Dim>& v = (*fields.motion)[i];
                          sums.v += w * v;
                          sums.v_flip += w * (v - (*fields.subtract)[i]);
                          sums.B += Kernel::affine_from_gradient ? ks::Mat<Dim>(v * grad_w.transpose())
                                                                 : ks::Mat<Dim>(w * v * dx.transpose());
                          // MLS-MPM: L = sum_i w_i v_i dx_i^T D^-1, D = inertia_in_cells h^2 I.
                          sums.L += mls ? ks::Mat<Dim>(w * (*fields.deformation)[i] * dx.transpose() /
                                                       (Kernel::inertia_in_cells * grid.h * grid.h))
                                        : ks::Mat<Dim>((*fields.deformation)[i] * grad_w.transpose());
                        });
  return sums;
}

// The particles after a G2P, by the formulas of g2p.h's header.
template <ks::VelocityRule Rule, ks::DeformationKind Kind, ks::G2PParts Parts, int Dim, class Kernel>
ks::Particles<Dim> reference_g2p(const Kernel& kernel, const ks::G2PFields<Dim>& fields, double dt,
                                 const ks::Grid<Dim>& grid, ks::Particles<Dim> particles, bool mls) {
  for (std::size_t p = 0; p < particles.size(); ++p) {
    const ks::Stencil<Dim, Kernel> stencil(kernel, particles.position[p], grid.h, grid.cells);
    const GatherSums<Dim> sums = reference_gather(stencil, grid, fields, mls);
    if (Parts.velocity) {
      if (Rule == ks::VelocityRule::flip_family)
        particles.velocity[p] = fields.flip_weight * particles.velocity[p] + sums.v_flip;
      else
        particles.velocity[p] = sums.v;
      if (Rule == ks::VelocityRule::apic)
        particles.affine[p] = Kernel::affine_from_gradient
                                  ? sums.B
                                  : ks::Mat<Dim>(sums.B * stencil.inertia().cwiseInverse().asDiagonal());
    }
    if (Parts.position) particles.position[p] += dt * sums.v;
    if (Parts.deformation) {
      const ks::Mat<Dim> A = dt * sums.L, I = ks::Mat<Dim>::Identity();
      ks::Mat<Dim>& F = particles.deformation_gradient[p];
      if (Kind == ks::DeformationKind::J) {
        particles.J[p] *= 1.0 + A.trace();
        if (fields.observed_F)
          particles.observed_deformation_gradient[p] = (I + A) * particles.observed_deformation_gradient[p];
      }
      if (Kind == ks::DeformationKind::F) F = (I + A) * F;
      if (Kind == ks::DeformationKind::F_exp2) F = (I + A + 0.5 * A * A) * F;
      if (Kind != ks::DeformationKind::J) particles.J[p] = F.determinant();
      if (fields.velocity_gradient) particles.velocity_gradient[p] = sums.L;
    }
  }
  return particles;
}

// g2p with one velocity rule, deformation kind and set of parts against the reference, particle by particle;
// the deformation from the motion field itself (USL, which g2p serves with one set of sums) or another one.
template <int Dim, ks::VelocityRule Rule, ks::DeformationKind Kind, ks::G2PParts Parts,
          ks::ForceKind Force = ks::ForceKind::gradient, class Kernel>
void check_g2p_matches_reference(const Kernel& kernel, bool deformation_from_motion) {
  INFO("deformation from the " << (deformation_from_motion ? "motion field" : "separate field"));
  ks::Particles<Dim> particles = particles_anywhere<Dim>(20);
  ks::Grid<Dim> grid = cubic_grid<Dim>(cells);
  grid.velocity_aux.resize(grid.node_count());
  std::mt19937_64 rng(21);
  for (std::size_t i = 0; i < grid.node_count(); ++i) {
    grid.velocity_new[i] = random_vec<Dim>(rng, -1.0, 1.0);
    grid.velocity[i] = random_vec<Dim>(rng, -1.0, 1.0);
    grid.velocity_aux[i] = random_vec<Dim>(rng, -1.0, 1.0);
  }
  ks::G2PFields<Dim> fields;
  fields.motion = &grid.velocity_new;
  fields.subtract = &grid.velocity;
  fields.deformation = deformation_from_motion ? &grid.velocity_new : &grid.velocity_aux;
  fields.flip_weight = 0.97;
  fields.velocity_gradient = &particles.velocity_gradient;
  fields.observed_F = &particles.observed_deformation_gradient;
  constexpr double dt = 0.01;  // s: dt |L| ~ 0.1, so that the A^2 term of F_exp2 matters

  constexpr bool mls = Force == ks::ForceKind::mls;
  const ks::Particles<Dim> expected = reference_g2p<Rule, Kind, Parts>(kernel, fields, dt, grid, particles, mls);
  ks::g2p<Dim, Kernel, Rule, Kind, Parts, Force>(kernel, fields, dt, grid, particles);
  // Sums of 4^Dim terms of nodal velocities <= 1 m/s (per cell for gradients): scales 1 m/s, box, 1/h.
  for (std::size_t p = 0; p < particles.size(); ++p) {
    INFO("particle at (" << expected.position[p].transpose() << ")");
    check_close(particles.velocity[p], expected.velocity[p], 1.0);
    check_close(particles.affine[p], expected.affine[p], 1.0 / h);
    check_close(particles.position[p], expected.position[p], box);
    CHECK(particles.J[p] == Approx(expected.J[p]).margin(relative_round_off));
    check_close(particles.deformation_gradient[p], expected.deformation_gradient[p], 1.0);
    check_close(particles.observed_deformation_gradient[p], expected.observed_deformation_gradient[p], 1.0);
    check_close(particles.velocity_gradient[p], expected.velocity_gradient[p], 1.0 / h);
    // MLS-MPM's velocity gradient in the USL gather is APIC's C_p itself, to the bit.
    if (mls && deformation_from_motion && Parts.velocity) CHECK(particles.velocity_gradient[p] == particles.affine[p]);
  }
}

// The combinations the stepper uses: USL/MUSL (everything at once), USF's strain update (deformation only),
// a velocity-only pass; every velocity rule and every deformation kind appears at least once.
template <int Dim, class Kernel>
void check_g2p_variants_match_reference(const Kernel& kernel) {
  using ks::DeformationKind;
  using ks::VelocityRule;
  constexpr ks::G2PParts everything{true, true, true}, deformation_only{false, false, true},
      velocity_only{true, false, false};
  for (const bool from_motion : {true, false}) {
    check_g2p_matches_reference<Dim, VelocityRule::apic, DeformationKind::J, everything>(kernel, from_motion);
    check_g2p_matches_reference<Dim, VelocityRule::flip_family, DeformationKind::F_exp2, everything>(
        kernel, from_motion);
    check_g2p_matches_reference<Dim, VelocityRule::pic, DeformationKind::F, everything>(kernel, from_motion);
  }
  check_g2p_matches_reference<Dim, VelocityRule::pic, DeformationKind::J, deformation_only>(kernel, false);
  check_g2p_matches_reference<Dim, VelocityRule::flip_family, DeformationKind::J, velocity_only>(kernel,
                                                                                                 false);
}

// MLS-MPM's gathers (APIC, the B-splines): USL's (everything, one set of sums), MUSL's (position and
// deformation from the remapped field), USF's (deformation only), for each deformation kind.
template <int Dim, class Kernel>
void check_mls_g2p_variants_match_reference(const Kernel& kernel) {
  using ks::DeformationKind;
  using ks::VelocityRule;
  constexpr ks::ForceKind mls = ks::ForceKind::mls;
  constexpr ks::G2PParts everything{true, true, true}, moving_and_deforming{false, true, true},
      deformation_only{false, false, true};
  for (const bool from_motion : {true, false}) {
    check_g2p_matches_reference<Dim, VelocityRule::apic, DeformationKind::J, everything, mls>(kernel,
                                                                                             from_motion);
    check_g2p_matches_reference<Dim, VelocityRule::apic, DeformationKind::F, everything, mls>(kernel,
                                                                                             from_motion);
  }
  check_g2p_matches_reference<Dim, VelocityRule::apic, DeformationKind::F_exp2, moving_and_deforming, mls>(
      kernel, false);
  check_g2p_matches_reference<Dim, VelocityRule::apic, DeformationKind::J, deformation_only, mls>(kernel,
                                                                                                 false);
}

// Random symmetric Cauchy stresses of up to 1 kPa times the particles' reference volumes, and the sum of
// the magnitudes of the forces they put on the nodes (sum_i |g_i| < 2 Dim / h for either form).
template <int Dim>
std::vector<ks::Mat<Dim>> random_volume_stress(const ks::Particles<Dim>& particles, std::uint64_t seed,
                                               double& scale) {
  std::mt19937_64 rng(seed);
  std::vector<ks::Mat<Dim>> volume_stress;
  for (std::size_t p = 0; p < particles.size(); ++p) {
    ks::Mat<Dim> sigma;  // Pa
    for (int d = 0; d < Dim; ++d) sigma.col(d) = random_vec<Dim>(rng, -1e3, 1e3);
    volume_stress.push_back(particles.reference_volume[p] * 0.5 * (sigma + sigma.transpose()));
    scale += volume_stress.back().norm() * 2 * Dim / h;
  }
  return volume_stress;
}

// One MLS-MPM step of the transfers alone: P2G of mass, momentum and the MLS force, v_i = (p_i + dt f_i) /
// m_i, APIC's G2P. The mass is the particles', and the particles' linear and angular momentum (APIC's
// affine part included) change by dt times the weight and its torque only: the stress's forces cancel
// (sum_i w_i D^-1 dx_i = 0) and, the stress being symmetric, so do their torques.
template <int Dim, class Kernel>
void check_mls_step_conserves_momenta(const Kernel& kernel) {
  ks::Particles<Dim> particles = interior_particles<Dim>(22);
  ks::Vec<Dim> gravity = ks::Vec<Dim>::Zero();
  gravity[Dim - 1] = -9.81;  // m/s^2
  double stress_scale = 0.0;
  const std::vector<ks::Mat<Dim>> volume_stress = random_volume_stress(particles, 23, stress_scale);
  constexpr double dt = 1e-3;  // s: dt f / m ~ 0.1 m/s, a tenth of the velocities
  ks::Vec<Dim> weight = ks::Vec<Dim>::Zero();
  Eigen::Vector3d gravity_torque = Eigen::Vector3d::Zero();
  for (std::size_t p = 0; p < particles.size(); ++p) {
    weight += particles.mass[p] * gravity;
    gravity_torque += cross<Dim>(particles.position[p], ks::Vec<Dim>(particles.mass[p] * gravity));
  }
  const double momentum_bound = momentum_scale(particles) + dt * (stress_scale + weight.norm());
  const ks::Vec<Dim> momentum_before = particle_momentum(particles);
  ks::Grid<Dim> grid = cubic_grid<Dim>(cells);
  const Eigen::Vector3d spin_before = particle_angular_momentum(kernel, particles, grid);

  constexpr ks::P2GFields all_fields{true, true, true};
  scatter<true, all_fields, ks::ForceKind::mls>(kernel, particles, grid, volume_stress, gravity);
  CHECK(total(grid.mass) == Approx(total(particles.mass)).margin(relative_round_off * total(particles.mass)));
  for (std::size_t i = 0; i < grid.node_count(); ++i)
    grid.velocity[i] = grid.mass[i] > 0.0 ? ks::Vec<Dim>((grid.momentum[i] + dt * grid.force[i]) / grid.mass[i])
                                          : ks::Vec<Dim>::Zero();
  gather_velocity<ks::VelocityRule::apic>(kernel, grid, particles);

  check_close(particle_momentum(particles), ks::Vec<Dim>(momentum_before + dt * weight), momentum_bound);
  check_close(particle_angular_momentum(kernel, particles, grid),
              Eigen::Vector3d(spin_before + dt * gravity_torque), 2 * box * momentum_bound);
}

// MLS's g_i = w_i D^-1 dx_i and the gradient grad w_i both differentiate affine fields exactly: for any
// particles, stresses and affine velocity u(x) = u0 + A x, the power of the nodal forces sum_i u(x_i) . f_i
// is -sum_p V_p sigma_p : A with either form (the weak form of div sigma, exact on affine test fields).
template <int Dim, class Kernel>
void check_mls_force_power_on_affine_velocity(const Kernel& kernel) {
  const ks::Particles<Dim> particles = interior_particles<Dim>(24);
  std::mt19937_64 rng(25);
  std::vector<ks::Mat<Dim>> volume_stress;
  double scale = 0.0;
  for (std::size_t p = 0; p < particles.size(); ++p) {
    ks::Mat<Dim> Vsigma;  // not symmetric: the identity does not need it
    for (int d = 0; d < Dim; ++d) Vsigma.col(d) = random_vec<Dim>(rng, -10.0, 10.0);
    volume_stress.push_back(Vsigma);
    scale += Vsigma.norm() * 2 * Dim / h;
  }
  const ks::Vec<Dim> u0 = random_vec<Dim>(rng, -1.0, 1.0);
  ks::Mat<Dim> A;  // 1/s
  for (int d = 0; d < Dim; ++d) A.col(d) = random_vec<Dim>(rng, -1.0, 1.0);
  double expected = 0.0;
  for (const ks::Mat<Dim>& Vsigma : volume_stress) expected -= (Vsigma.array() * A.array()).sum();

  ks::Grid<Dim> gradient_form = cubic_grid<Dim>(cells), mls_form = cubic_grid<Dim>(cells);
  scatter<false, force_only>(kernel, particles, gradient_form, volume_stress);
  scatter<false, force_only, ks::ForceKind::mls>(kernel, particles, mls_form, volume_stress);
  const auto power = [&](const ks::Grid<Dim>& grid) {
    double sum = 0.0;
    for_each_grid_node(grid, [&](int i, const ks::IVec<Dim>& node) {
      sum += (u0 + A * grid.node_position(node)).dot(grid.force[i]);
    });
    return sum;
  };
  const double bound = relative_round_off * scale * (u0.norm() + A.norm() * 2 * box);
  CHECK(power(gradient_form) == Approx(expected).margin(bound));
  CHECK(power(mls_form) == Approx(expected).margin(bound));
}

// An affine stress field sigma(x) = sigma0 + sum_d x_d S_d (S_d = slope[d]) sampled by particles on the
// cases' lattice (2 per cell and axis, each V = (h/2)^d) filling the box: at every node whose stencil's
// reach holds only full cells the MLS force equals the gradient form's, and both equal the continuum's integral of
// div(sigma) w_i, div(sigma) h^d.
template <int Dim, class Kernel>
void check_mls_force_on_affine_stress(const Kernel& kernel) {
  std::mt19937_64 rng(26);
  ks::Mat<Dim> sigma0, slope[Dim];  // Pa, Pa/m
  for (int d = 0; d < Dim; ++d) sigma0.col(d) = random_vec<Dim>(rng, -1e3, 1e3);
  for (ks::Mat<Dim>& S : slope)
    for (int d = 0; d < Dim; ++d) S.col(d) = random_vec<Dim>(rng, -1e4, 1e4);
  ks::Vec<Dim> divergence = ks::Vec<Dim>::Zero();  // (div sigma)_a = sum_b (S_b)_ab
  for (int b = 0; b < Dim; ++b) divergence += slope[b].col(b);

  ks::Particles<Dim> particles;
  std::vector<ks::Mat<Dim>> volume_stress;
  const int per_axis = 2 * cells;
  const double spacing = h / 2, V = std::pow(spacing, Dim);
  double scale = 0.0;
  for (int n = 0; n < static_cast<int>(std::pow(per_axis, Dim)); ++n) {
    ks::Vec<Dim> x;
    for (int d = 0, rest = n; d < Dim; ++d, rest /= per_axis) x[d] = (rest % per_axis + 0.5) * spacing;
    ks::Mat<Dim> sigma = sigma0;
    for (int d = 0; d < Dim; ++d) sigma += x[d] * slope[d];
    particles.position.push_back(x);
    particles.velocity.push_back(ks::Vec<Dim>::Zero());
    particles.mass.push_back(1.0);
    volume_stress.push_back(V * sigma);
    scale += V * sigma.norm() * 2 * Dim / h;
  }
  ks::Grid<Dim> gradient_form = cubic_grid<Dim>(cells), mls_form = cubic_grid<Dim>(cells);
  scatter<false, force_only>(kernel, particles, gradient_form, volume_stress);
  scatter<false, force_only, ks::ForceKind::mls>(kernel, particles, mls_form, volume_stress);
  const ks::Vec<Dim> exact = divergence * std::pow(h, Dim);
  const int reach = Kernel::support / 2 + 1;  // nodes this close to a wall see particles beyond it
  int interior = 0;
  for_each_grid_node(mls_form, [&](int i, const ks::IVec<Dim>& node) {
    if ((node.array() < reach).any() || (node.array() > cells - reach).any()) return;
    INFO("node (" << node.transpose() << ")");
    check_close(mls_form.force[i], gradient_form.force[i], scale);
    check_close(mls_form.force[i], exact, scale);
    ++interior;
  });
  CHECK(interior > 0);
}

// The mirror twin of a node (itself for a physical node) and which axes the mirror flips.
template <int Dim>
std::pair<ks::IVec<Dim>, ks::Vec<Dim>> mirror_twin(const ks::Grid<Dim>& grid, const ks::IVec<Dim>& node) {
  ks::IVec<Dim> twin = node;
  ks::Vec<Dim> sign = ks::Vec<Dim>::Ones();
  for (int d = 0; d < Dim; ++d) {
    if (node[d] < 0) twin[d] = -node[d];
    if (node[d] > grid.cells[d]) twin[d] = 2 * grid.cells[d] - node[d];
    if (twin[d] != node[d]) sign[d] = -1.0;
  }
  return {twin, sign};
}

template <int Dim>
bool is_physical(const ks::Grid<Dim>& grid, const ks::IVec<Dim>& node) {
  return (node.array() >= 0).all() && (node.array() <= grid.cells.array()).all();
}

// Particles within two cells of a wall (the reach of the widest kernel), on walls and in corners.
std::vector<ks::Vec<2>> near_wall_positions(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> near(0.0, 2 * h);
  std::bernoulli_distribution upper;
  std::vector<ks::Vec<2>> positions;
  for (int n = 0; n < 150; ++n) {
    ks::Vec<2> x = random_vec<2>(rng, 0.0, box);
    const int pinned_axes = n % 3 + 1;  // x, y or both
    for (int d = 0; d < 2; ++d)
      if (pinned_axes >> d & 1) x[d] = upper(rng) ? box - near(rng) : near(rng);
    positions.push_back(x);
  }
  for (const double on_wall : {0.0, h, box - h, box}) {
    positions.emplace_back(on_wall, 0.3);
    positions.emplace_back(0.55, on_wall);
    positions.emplace_back(on_wall, on_wall);
    positions.emplace_back(on_wall, box - on_wall);
  }
  return positions;
}

// The particles with their mirror images across every wall they are within two cells of (corner images
// included), shifted by `pad` cells into a larger grid so that the images lie on physical nodes there.
ks::Particles<2> with_images(const ks::Particles<2>& particles, int pad) {
  ks::Particles<2> all;
  for (std::size_t p = 0; p < particles.size(); ++p) {
    const ks::Vec<2>& x = particles.position[p];
    for (int flips = 0; flips < 4; ++flips) {
      ks::Vec<2> image = x, velocity = particles.velocity[p];
      bool reaches = true;
      for (int d = 0; d < 2; ++d) {
        if (!(flips >> d & 1)) continue;
        if (x[d] < 2 * h)
          image[d] = -x[d];
        else if (x[d] > box - 2 * h)
          image[d] = 2 * box - x[d];
        else
          reaches = false;  // too far from both walls of this axis for its image to touch a physical node
        velocity[d] = -velocity[d];
      }
      if (!reaches) continue;
      all.position.push_back(image + ks::Vec<2>::Constant(pad * h));
      all.velocity.push_back(velocity);
      all.mass.push_back(particles.mass[p]);
    }
  }
  return all;
}

template <class Kernel>
void check_fold_is_the_method_of_images(const Kernel& kernel) {
  std::mt19937_64 rng(16);
  const ks::Particles<2> particles = particles_at(near_wall_positions(rng), rng);
  const double mass = total(particles.mass);

  ks::Grid<2> grid = cubic_grid<2>(cells);
  scatter<false, mass_and_momentum>(kernel, particles, grid);
  ks::fold_into_domain(grid, grid.mass);
  ks::fold_into_domain(grid, grid.momentum);

  // The same particles and their images, explicitly, in a grid wide enough to hold the images inside.
  constexpr int pad = 4;
  ks::Grid<2> images_grid = cubic_grid<2>(cells + 2 * pad);
  scatter<false, mass_and_momentum>(kernel, with_images(particles, pad), images_grid);

  // Positions shifted by pad h round differently by an ulp: round-off relative to the totals.
  const double momentum = momentum_scale(particles);
  double wall_weighted_mass = 0.0;
  for_each_grid_node(grid, [&](int i, const ks::IVec<2>& node) {
    if (!is_physical(grid, node)) return;
    INFO("node (" << node.transpose() << ")");
    const int j = images_grid.index(node + ks::IVec<2>::Constant(pad));
    CHECK(grid.mass[i] == Approx(images_grid.mass[j]).margin(relative_round_off * mass));
    check_close(grid.momentum[i], images_grid.momentum[j], momentum);
    // A wall node holds the particles' mass and its own mirror image's: half of it is the particles'.
    const auto walls = static_cast<int>((node.array() == 0).count() + (node.array() == cells).count());
    wall_weighted_mass += std::ldexp(grid.mass[i], -walls);
  });
  CHECK(wall_weighted_mass == Approx(mass).margin(relative_round_off * mass));
}

template <int Dim>
void check_mirror_into_ghosts() {
  ks::Grid<Dim> grid = cubic_grid<Dim>(cells);
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> mass(0.0, 1.0);
  for (std::size_t i = 0; i < grid.node_count(); ++i) {
    grid.mass[i] = mass(rng);
    grid.velocity[i] = random_vec<Dim>(rng, -1.0, 1.0);
  }
  const std::vector<ks::Vec<Dim>> before = grid.velocity;
  ks::mirror_into_ghosts(grid, grid.mass);
  ks::mirror_into_ghosts(grid, grid.velocity);

  // Copies and sign flips are exact: every comparison here is exact.
  for_each_grid_node(grid, [&](int i, const ks::IVec<Dim>& node) {
    INFO("node (" << node.transpose() << ")");
    const ks::Vec<Dim>& v = grid.velocity[i];
    if (is_physical(grid, node)) {
      // Free slip: only the normal component on a wall is touched, and it vanishes.
      for (int d = 0; d < Dim; ++d) {
        const bool on_wall = node[d] == 0 || node[d] == grid.cells[d];
        CHECK(v[d] == (on_wall ? 0.0 : before[i][d]));
      }
    } else {
      const auto [twin, sign] = mirror_twin(grid, node);
      const int t = grid.index(twin);
      CHECK(grid.mass[i] == grid.mass[t]);
      CHECK(v == ks::Vec<Dim>(sign.cwiseProduct(grid.velocity[t])));
    }
  });
}

}  // namespace

TEMPLATE_LIST_TEST_CASE("P2G matches its defining sums node by node, ghost nodes included", "[transfers]",
                        AllKernels) {
  const TestType kernel{};
  INFO(TestType::name);
  check_p2g_matches_reference<2, false>(kernel);
  check_p2g_matches_reference<2, true>(kernel);
  check_p2g_matches_reference<3, false>(kernel);
  check_p2g_matches_reference<3, true>(kernel);
}

TEMPLATE_LIST_TEST_CASE("G2P matches its defining sums particle by particle for every rule and part",
                        "[transfers]", AllKernels) {
  const TestType kernel{};
  INFO(TestType::name);
  check_g2p_variants_match_reference<2>(kernel);
  check_g2p_variants_match_reference<3>(kernel);
}

// PIC and FLIP share one P2G (Apic = false); APIC adds the affine momentum.
TEMPLATE_LIST_TEST_CASE("P2G conserves mass and linear momentum for PIC, FLIP and APIC", "[transfers]",
                        AllKernels) {
  const TestType kernel{};
  INFO(TestType::name);
  check_p2g_conserves_mass_and_momentum<2, false>(kernel);
  check_p2g_conserves_mass_and_momentum<2, true>(kernel);
  check_p2g_conserves_mass_and_momentum<3, false>(kernel);
  check_p2g_conserves_mass_and_momentum<3, true>(kernel);
}

TEMPLATE_LIST_TEST_CASE("G2P gives the particles the grid momentum with the PIC and APIC velocity rules",
                        "[transfers]", AllKernels) {
  const TestType kernel{};
  INFO(TestType::name);
  check_g2p_returns_grid_momentum<2, ks::VelocityRule::pic>(kernel);
  check_g2p_returns_grid_momentum<2, ks::VelocityRule::apic>(kernel);
  check_g2p_returns_grid_momentum<3, ks::VelocityRule::pic>(kernel);
  check_g2p_returns_grid_momentum<3, ks::VelocityRule::apic>(kernel);
}

TEMPLATE_LIST_TEST_CASE("APIC conserves angular momentum in P2G then G2P", "[transfers]", AllKernels) {
  const TestType kernel{};
  INFO(TestType::name);
  check_apic_conserves_angular_momentum<2>(kernel);
  check_apic_conserves_angular_momentum<3>(kernel);
}

TEMPLATE_LIST_TEST_CASE("P2G forces sum to the weight, with internal forces free of net force and torque",
                        "[transfers]", AllKernels) {
  const TestType kernel{};
  INFO(TestType::name);
  for (const bool with_stress : {false, true}) {
    INFO((with_stress ? "gravity and random symmetric stresses" : "gravity only"));
    check_p2g_force<2>(kernel, with_stress);
    check_p2g_force<3>(kernel, with_stress);
  }
}

TEMPLATE_LIST_TEST_CASE(
    "the symmetry-plane fold gives the physical nodes what the particles and their images deposit",
    "[transfers]", AllKernels) {
  INFO(TestType::name);
  check_fold_is_the_method_of_images(TestType{});
}

TEST_CASE("mirror_into_ghosts zeroes wall-normal velocity and makes ghosts mirror images of their twins",
          "[transfers]") {
  check_mirror_into_ghosts<2>();
  check_mirror_into_ghosts<3>();
}

// MLS-MPM (Hu et al. 2018): the MLS force and velocity gradient, with APIC, for the B-splines.
using BSplineKernels = std::tuple<ks::QuadraticBSplineKernel, ks::CubicBSplineKernel>;

TEMPLATE_LIST_TEST_CASE("P2G with MLS-MPM's force matches its defining sums node by node", "[transfers][mls]",
                        BSplineKernels) {
  const TestType kernel{};
  INFO(TestType::name);
  check_p2g_matches_reference<2, true, ks::ForceKind::mls>(kernel);
  check_p2g_matches_reference<3, true, ks::ForceKind::mls>(kernel);
  check_p2g_matches_reference<2, false, ks::ForceKind::mls>(kernel);  // USF's force-only pass
}

TEMPLATE_LIST_TEST_CASE("G2P with MLS-MPM's velocity gradient matches its defining sums in every scheme's gather",
                        "[transfers][mls]", BSplineKernels) {
  const TestType kernel{};
  INFO(TestType::name);
  check_mls_g2p_variants_match_reference<2>(kernel);
  check_mls_g2p_variants_match_reference<3>(kernel);
}

TEMPLATE_LIST_TEST_CASE("MLS-MPM's forces sum to the weight, with internal forces free of net force and torque",
                        "[transfers][mls]", BSplineKernels) {
  const TestType kernel{};
  INFO(TestType::name);
  for (const bool with_stress : {false, true}) {
    INFO((with_stress ? "gravity and random symmetric stresses" : "gravity only"));
    check_p2g_force<2, ks::ForceKind::mls>(kernel, with_stress);
    check_p2g_force<3, ks::ForceKind::mls>(kernel, with_stress);
  }
}

TEMPLATE_LIST_TEST_CASE(
    "MLS-MPM's P2G, grid update and G2P conserve mass, and linear and angular momentum but for gravity's",
    "[transfers][mls]", BSplineKernels) {
  const TestType kernel{};
  INFO(TestType::name);
  check_mls_step_conserves_momenta<2>(kernel);
  check_mls_step_conserves_momenta<3>(kernel);
}

TEMPLATE_LIST_TEST_CASE(
    "MLS-MPM's force agrees with the gradient form on affine fields: the power on an affine velocity, the "
    "nodal force of an affine stress",
    "[transfers][mls]", BSplineKernels) {
  const TestType kernel{};
  INFO(TestType::name);
  check_mls_force_power_on_affine_velocity<2>(kernel);
  check_mls_force_power_on_affine_velocity<3>(kernel);
  check_mls_force_on_affine_stress<2>(kernel);
  check_mls_force_on_affine_stress<3>(kernel);
}

TEST_CASE("Grid::for_each_physical_node visits the physical nodes once each, in increasing order, no ghost",
          "[transfers]") {
  auto check = [](const auto& grid) {
    std::vector<int> visited;
    grid.for_each_physical_node([&](int i) { visited.push_back(i); });
    std::vector<int> expected;
    for_each_grid_node(grid, [&](int index, const auto& node) {
      if (grid.is_physical(node)) expected.push_back(index);
    });
    CHECK(visited == expected);
    CHECK(visited.size() == static_cast<std::size_t>((grid.cells.array() + 1).prod()));
  };
  check(ks::Grid<2>(h, ks::IVec<2>(5, 3)));
  check(ks::Grid<3>(h, ks::IVec<3>(4, 2, 3)));
}
