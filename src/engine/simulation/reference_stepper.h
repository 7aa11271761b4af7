#pragma once
// The reference stepper: the default variant (quadratic B-spline, APIC, USL, J, Newtonian viscosity,
// walls as planes of symmetry) written to be read, serial, in the engine's own types, with none of the
// engine's machinery (no bins, tiles, colours, shares, fused regions, factored loops or caches). The
// engine is held to it (tests/test_reference_stepper.cpp): the same scene gives the same states to round-off.
// A step, as in docs/physics.md: dt from the CFL rule; clear the grid; P2G; fold the walls' images; the
// grid update; mirror the images; G2P with the deformation update.
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "engine/kernels/quadratic_bspline.h"
#include "engine/materials/fluid.h"
#include "engine/scene/scene.h"
#include "engine/state/clock.h"
#include "engine/state/grid.h"
#include "engine/state/seed_particles.h"

namespace ks {

class ReferenceStepper {
 public:
  explicit ReferenceStepper(const Scene& scene)
      : scene_(scene), material_(scene.materials.at(0)), eos_(make_eos(material_)) {
    const SolverSpec& s = scene.solver;
    if (scene.dimension != 2 || s.kernel != KernelKind::bspline2 || s.transfer != TransferKind::apic ||
        s.force != ForceKind::gradient ||
        s.scheme != SchemeKind::usl || s.deformation != DeformationKind::J ||
        s.stabilization != StabilizationKind::none || s.fixed_dt || s.wave_speed != WaveSpeedKind::tangent ||
        s.packing_correction > 0 || s.bulk_viscosity > 0 || s.small_mass_fraction > 0 ||
        scene.materials.size() != 1)
      throw std::invalid_argument("the reference stepper runs the default variant only");
    grid_ = Grid<2>(scene.cell_size, IVec<2>(std::lround(scene.domain_size[0] / scene.cell_size),
                                             std::lround(scene.domain_size[1] / scene.cell_size)));
    particles_ = seed_particles<2>(scene, material_, eos_, false);
    particles_.affine.assign(particles_.size(), Mat<2>::Zero());
    particles_.velocity_gradient.assign(particles_.size(), Mat<2>::Zero());
  }

  void step() {
    const double dt = time_step(), h = grid_.h, mu = material_.viscosity;
    const Vec<2> g(scene_.gravity[0], scene_.gravity[1]);
    for (auto* field : {&grid_.momentum, &grid_.force})
      std::fill(field->begin(), field->end(), Vec<2>::Zero());
    std::fill(grid_.mass.begin(), grid_.mass.end(), 0.0);
    for (std::size_t p = 0; p < particles_.size(); ++p) {  // P2G
      const double m = particles_.mass[p], J = particles_.J[p];
      const Mat<2> D = 0.5 * (particles_.velocity_gradient[p] + particles_.velocity_gradient[p].transpose());
      const Mat<2> sigma =
          -pressure(J) * Mat<2>::Identity() + 2.0 * mu * (D - D.trace() / 3.0 * Mat<2>::Identity());
      const Mat<2> V_sigma = J * particles_.reference_volume[p] * sigma;
      for_stencil(particles_.position[p], [&](int i, double w, const Vec<2>& grad_w, const Vec<2>& dx) {
        grid_.mass[i] += w * m;
        grid_.momentum[i] += w * m * (particles_.velocity[p] + particles_.affine[p] * dx);
        grid_.force[i] += w * m * g - V_sigma * grad_w;
      });
    }
    for_images([&](int axis, int node, int image, bool on_wall) {  // fold: an image adds to its twin
      if (on_wall) {
        grid_.mass[node] *= 2.0;
        for (auto* field : {&grid_.momentum, &grid_.force}) ((*field)[node] *= 2.0)[axis] = 0.0;
        return;
      }
      grid_.mass[node] += grid_.mass[image];
      for (auto* field : {&grid_.momentum, &grid_.force}) (*field)[node] += reflected((*field)[image], axis);
    });
    for (std::size_t i = 0; i < grid_.node_count(); ++i) {  // grid update
      const double m = grid_.mass[i];
      grid_.velocity[i] = m > 0.0 ? Vec<2>(grid_.momentum[i] / m) : Vec<2>::Zero();
      grid_.velocity_new[i] =
          m > 0.0 ? Vec<2>(grid_.velocity[i] + dt * grid_.force[i] / m) : grid_.velocity[i];
    }
    for_images([&](int axis, int node, int image, bool on_wall) {  // mirror: the twin's image fills a ghost
      if (on_wall) {
        grid_.velocity_new[node][axis] = 0.0;
        return;
      }
      grid_.velocity_new[image] = reflected(grid_.velocity_new[node], axis);
    });
    for (std::size_t p = 0; p < particles_.size(); ++p) {  // G2P and the J update (USL: with v^{n+1})
      Vec<2> v = Vec<2>::Zero();
      Mat<2> B = Mat<2>::Zero(), L = Mat<2>::Zero();
      for_stencil(particles_.position[p], [&](int i, double w, const Vec<2>& grad_w, const Vec<2>& dx) {
        v += w * grid_.velocity_new[i];
        B += w * grid_.velocity_new[i] * dx.transpose();
        L += grid_.velocity_new[i] * grad_w.transpose();
      });
      particles_.velocity[p] = v;
      particles_.affine[p] = B * (4.0 / (h * h));  // C = B D^-1, D = h^2 / 4 I (Jiang et al. 2015)
      particles_.position[p] += dt * v;
      particles_.velocity_gradient[p] = L;
      particles_.J[p] *= 1.0 + dt * L.trace();
    }
    clock_.time += dt;
    clock_.last_dt = dt;
    ++clock_.step;
  }

  bool reached_end_time() const { return clock_.time >= scene_.end_time * (1.0 - 1e-12); }
  const Particles<2>& particles() const { return particles_; }
  const Clock& clock() const { return clock_; }

 private:
  double pressure(double J) const {
    return std::visit([&](const auto& eos) { return eos.pressure(J); }, eos_);
  }

  // CFL h / max(c + |v|) with c = sqrt(K_t / rho), rho = rho0 / J; the viscous limit rho h^2 / (2 d mu);
  // the last two steps share what is left when less than two remain.
  double time_step() const {
    double signal = 0.0;
    for (std::size_t p = 0; p < particles_.size(); ++p) {
      const double J = particles_.J[p];
      const double K_t = std::visit([&](const auto& eos) { return eos.tangent_bulk_modulus(J); }, eos_);
      signal = std::max(signal, std::sqrt(K_t * J / material_.density) + particles_.velocity[p].norm());
    }
    double dt = scene_.solver.cfl * grid_.h / signal;
    if (material_.viscosity > 0.0)
      dt = std::min(dt, material_.density * grid_.h * grid_.h / (2.0 * 2 * material_.viscosity));
    const double remaining = scene_.end_time - clock_.time;
    return remaining <= dt ? remaining : remaining < 2.0 * dt ? 0.5 * remaining : dt;
  }

  // f(node index, w_ip, grad w_ip, x_i - x_p) over the 3 x 3 nodes of the quadratic B-spline at x.
  template <class F>
  void for_stencil(const Vec<2>& x, F&& f) const {
    const double h = grid_.h;
    int base[2];
    double w[2][3], dw[2][3];
    for (int d = 0; d < 2; ++d)
      QuadraticBSplineKernel{}.weights(x[d] / h, grid_.cells[d], base[d], w[d], dw[d]);
    for (int b = 0; b < 3; ++b)
      for (int a = 0; a < 3; ++a) {
        const IVec<2> node(base[0] + a, base[1] + b);
        const Vec<2> grad_w(dw[0][a] / h * w[1][b], w[0][a] * dw[1][b] / h);
        f(grid_.index(node), w[0][a] * w[1][b], grad_w, Vec<2>(node.cast<double>() * h - x));
      }
  }

  // f(axis, node, image, on_wall) for every wall node (image = node) and every ghost (the image of `node`
  // across the wall), axis by axis: the corners' ghosts are images of images.
  template <class F>
  void for_images(F&& f) const {
    constexpr int G = Grid<2>::ghost_layers;
    for (int axis = 0; axis < 2; ++axis)
      for (int j = -G; j <= grid_.cells[1 - axis] + G; ++j) {
        const auto at = [&](int k) { return grid_.index(axis == 0 ? IVec<2>(k, j) : IVec<2>(j, k)); };
        for (const int wall : {0, grid_.cells[axis]}) {
          const int inward = wall == 0 ? 1 : -1;
          f(axis, at(wall), at(wall), true);
          for (int k = 1; k <= G; ++k) f(axis, at(wall + k * inward), at(wall - k * inward), false);
        }
      }
  }

  static Vec<2> reflected(Vec<2> v, int axis) {
    v[axis] = -v[axis];
    return v;
  }

  Scene scene_;
  MaterialSpec material_;
  AnyEos eos_;
  Grid<2> grid_;
  Particles<2> particles_;
  Clock clock_;
};

}  // namespace ks
