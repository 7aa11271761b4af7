#pragma once
// The yardsticks the speed targets are stated against: plain scalar loops of bspline2 + APIC + J on the
// reference case's column, written the straightforward way (one array per component, the whole grid
// cleared and updated every step, fixed dt, walls as zero normal velocity), in the two forms of the
// stress's force: the gradient form of the engine's default, and MLS-MPM's (Hu et al. 2018, in the form of
// taichi's mpm88: the stress folded into the affine moment, no kernel gradients, C_p as the velocity
// gradient). They share no code with the engine on purpose: run beside the engine on the same machine at the
// same moment, they turn a noisy machine's absolute figures into ratios that can be compared with the
// targets' quiet-machine figures.
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

#include "engine/scene/scene.h"

namespace ks_bench {

enum class PlainForm { gradient, mls };

class PlainLoop {
 public:
  explicit PlainLoop(const ks::Scene& scene, PlainForm form = PlainForm::gradient)
      : form_(form),
        h_(scene.cell_size),
        nx_(static_cast<int>(std::lround(scene.domain_size[0] / h_))),
        ny_(static_cast<int>(std::lround(scene.domain_size[1] / h_))),
        sx_(nx_ + 1 + 2 * ghosts) {
    const ks::MaterialSpec& water = scene.materials.at(scene.bodies.front().material_index);
    K_ = water.K, gamma_ = water.gamma, mu_ = water.viscosity, g_ = scene.gravity[1];
    dt_ = scene.solver.cfl * h_ / std::sqrt(water.K / water.density);
    const ks::BodySpec& body = scene.bodies.front();
    const double spacing = h_ / body.particles_per_cell;
    const int cx = static_cast<int>(std::floor((body.max[0] - body.min[0]) / spacing + 1e-9));
    const int cy = static_cast<int>(std::floor((body.max[1] - body.min[1]) / spacing + 1e-9));
    for (int j = 0; j < cy; ++j)
      for (int i = 0; i < cx; ++i) {
        x0_.push_back(body.min[0] + (i + 0.5) * spacing);
        y0_.push_back(body.min[1] + (j + 0.5) * spacing);
      }
    V0_.assign(x0_.size(), spacing * spacing);
    m_.assign(x0_.size(), water.density * spacing * spacing);
    const std::size_t nodes = static_cast<std::size_t>(sx_) * (ny_ + 1 + 2 * ghosts);
    for (auto* a : {&gm_, &gpx_, &gpy_, &gfx_, &gfy_, &gvx_, &gvy_}) a->assign(nodes, 0.0);
    restart();
  }

  std::size_t size() const { return x_.size(); }

  // Back to the column at rest. Nothing guards this loop against the anomaly, so it never runs far into
  // the collapse: every step costs the same whatever the state (the whole grid is swept), so the
  // restarts do not bias its figure.
  void restart() {
    x_ = x0_, y_ = y0_;
    for (auto* a : {&vx_, &vy_, &c00_, &c01_, &c10_, &c11_, &l00_, &l01_, &l10_, &l11_})
      a->assign(size(), 0.0);
    J_.assign(size(), 1.0);
    steps_since_restart_ = 0;
  }

  void step() {
    if (++steps_since_restart_ > steps_between_restarts) restart();
    if (form_ == PlainForm::mls)
      step_mls();
    else
      step_gradient();
  }

 private:
  void step_gradient() {
    for (auto* a : {&gm_, &gpx_, &gpy_, &gfx_, &gfy_}) std::fill(a->begin(), a->end(), 0.0);
    const std::size_t n = size();
    for (std::size_t p = 0; p < n; ++p) {
      const double J = J_[p], J2 = J * J, J4 = J2 * J2;
      const double P = K_ * ((gamma_ == 7.0 ? 1.0 / (J4 * J2 * J) : std::pow(J, -gamma_)) - 1.0);
      const double V = J * V0_[p], tr = (l00_[p] + l11_[p]) / 3.0;
      const double s00 = V * (-P + 2.0 * mu_ * (l00_[p] - tr)), s11 = V * (-P + 2.0 * mu_ * (l11_[p] - tr));
      const double s01 = V * mu_ * (l01_[p] + l10_[p]);
      int bx, by;
      double wx[3], wy[3], dwx[3], dwy[3];
      weights(x_[p] / h_, bx, wx, dwx);
      weights(y_[p] / h_, by, wy, dwy);
      for (int b = 0; b < 3; ++b)
        for (int a = 0; a < 3; ++a) {
          const int i = node(bx + a, by + b);
          const double w = wx[a] * wy[b], gx = dwx[a] * wy[b], gy = wx[a] * dwy[b];
          const double dx = (bx + a) * h_ - x_[p], dy = (by + b) * h_ - y_[p];
          const double wm = w * m_[p];
          gm_[i] += wm;
          gpx_[i] += wm * (vx_[p] + c00_[p] * dx + c01_[p] * dy);
          gpy_[i] += wm * (vy_[p] + c10_[p] * dx + c11_[p] * dy);
          gfx_[i] -= s00 * gx + s01 * gy;
          gfy_[i] += wm * g_ - (s01 * gx + s11 * gy);
        }
    }
    for (std::size_t i = 0; i < gm_.size(); ++i) {
      const double m = gm_[i];
      gvx_[i] = m > 0.0 ? (gpx_[i] + dt_ * gfx_[i]) / m : 0.0;
      gvy_[i] = m > 0.0 ? (gpy_[i] + dt_ * gfy_[i]) / m : 0.0;
    }
    for (int i = 0; i < sx_; ++i) gvy_[node(i - ghosts, 0)] = gvy_[node(i - ghosts, ny_)] = 0.0;
    for (int j = -ghosts; j <= ny_ + ghosts; ++j) gvx_[node(0, j)] = gvx_[node(nx_, j)] = 0.0;
    const double affine = 4.0 / (h_ * h_);
    for (std::size_t p = 0; p < n; ++p) {
      int bx, by;
      double wx[3], wy[3], dwx[3], dwy[3];
      weights(x_[p] / h_, bx, wx, dwx);
      weights(y_[p] / h_, by, wy, dwy);
      double vx = 0, vy = 0, b00 = 0, b01 = 0, b10 = 0, b11 = 0, l00 = 0, l01 = 0, l10 = 0, l11 = 0;
      for (int b = 0; b < 3; ++b)
        for (int a = 0; a < 3; ++a) {
          const int i = node(bx + a, by + b);
          const double w = wx[a] * wy[b], gx = dwx[a] * wy[b], gy = wx[a] * dwy[b];
          const double dx = (bx + a) * h_ - x_[p], dy = (by + b) * h_ - y_[p];
          const double ux = gvx_[i], uy = gvy_[i];
          vx += w * ux, vy += w * uy;
          b00 += w * ux * dx, b01 += w * ux * dy, b10 += w * uy * dx, b11 += w * uy * dy;
          l00 += ux * gx, l01 += ux * gy, l10 += uy * gx, l11 += uy * gy;
        }
      vx_[p] = vx, vy_[p] = vy;
      c00_[p] = affine * b00, c01_[p] = affine * b01, c10_[p] = affine * b10, c11_[p] = affine * b11;
      l00_[p] = l00, l01_[p] = l01, l10_[p] = l10, l11_[p] = l11;
      x_[p] = std::clamp(x_[p] + dt_ * vx, 1e-6, nx_ * h_ - 1e-6);
      y_[p] = std::clamp(y_[p] + dt_ * vy, 1e-6, ny_ * h_ - 1e-6);
      J_[p] *= 1.0 + dt_ * (l00 + l11);
    }
  }

  // MLS-MPM: the stress's impulse -dt V sigma D^-1 (x_i - x_p) joins the affine momentum (D^-1 = 4 / h^2),
  // gravity is added on the grid, and C is the velocity gradient of the stress and of J.
  void step_mls() {
    for (auto* a : {&gm_, &gpx_, &gpy_}) std::fill(a->begin(), a->end(), 0.0);
    const std::size_t n = size();
    const double inv_D = 4.0 / (h_ * h_);
    for (std::size_t p = 0; p < n; ++p) {
      const double J = J_[p], J2 = J * J, J4 = J2 * J2;
      const double P = K_ * ((gamma_ == 7.0 ? 1.0 / (J4 * J2 * J) : std::pow(J, -gamma_)) - 1.0);
      const double V = J * V0_[p], tr = (c00_[p] + c11_[p]) / 3.0;
      const double s00 = V * (-P + 2.0 * mu_ * (c00_[p] - tr)), s11 = V * (-P + 2.0 * mu_ * (c11_[p] - tr));
      const double s01 = V * mu_ * (c01_[p] + c10_[p]);
      const double k = -dt_ * inv_D, m = m_[p];
      const double a00 = k * s00 + m * c00_[p], a01 = k * s01 + m * c01_[p];
      const double a10 = k * s01 + m * c10_[p], a11 = k * s11 + m * c11_[p];
      int bx, by;
      double wx[3], wy[3], dwx[3], dwy[3];
      weights(x_[p] / h_, bx, wx, dwx);
      weights(y_[p] / h_, by, wy, dwy);
      for (int b = 0; b < 3; ++b)
        for (int a = 0; a < 3; ++a) {
          const int i = node(bx + a, by + b);
          const double w = wx[a] * wy[b];
          const double dx = (bx + a) * h_ - x_[p], dy = (by + b) * h_ - y_[p];
          gm_[i] += w * m;
          gpx_[i] += w * (m * vx_[p] + a00 * dx + a01 * dy);
          gpy_[i] += w * (m * vy_[p] + a10 * dx + a11 * dy);
        }
    }
    for (std::size_t i = 0; i < gm_.size(); ++i) {
      const double m = gm_[i];
      gvx_[i] = m > 0.0 ? gpx_[i] / m : 0.0;
      gvy_[i] = m > 0.0 ? gpy_[i] / m + dt_ * g_ : 0.0;
    }
    for (int i = 0; i < sx_; ++i) gvy_[node(i - ghosts, 0)] = gvy_[node(i - ghosts, ny_)] = 0.0;
    for (int j = -ghosts; j <= ny_ + ghosts; ++j) gvx_[node(0, j)] = gvx_[node(nx_, j)] = 0.0;
    for (std::size_t p = 0; p < n; ++p) {
      int bx, by;
      double wx[3], wy[3], dwx[3], dwy[3];
      weights(x_[p] / h_, bx, wx, dwx);
      weights(y_[p] / h_, by, wy, dwy);
      double vx = 0, vy = 0, b00 = 0, b01 = 0, b10 = 0, b11 = 0;
      for (int b = 0; b < 3; ++b)
        for (int a = 0; a < 3; ++a) {
          const int i = node(bx + a, by + b);
          const double w = wx[a] * wy[b];
          const double dx = (bx + a) * h_ - x_[p], dy = (by + b) * h_ - y_[p];
          const double ux = gvx_[i], uy = gvy_[i];
          vx += w * ux, vy += w * uy;
          b00 += w * ux * dx, b01 += w * ux * dy, b10 += w * uy * dx, b11 += w * uy * dy;
        }
      vx_[p] = vx, vy_[p] = vy;
      c00_[p] = inv_D * b00, c01_[p] = inv_D * b01, c10_[p] = inv_D * b10, c11_[p] = inv_D * b11;
      x_[p] = std::clamp(x_[p] + dt_ * vx, 1e-6, nx_ * h_ - 1e-6);
      y_[p] = std::clamp(y_[p] + dt_ * vy, 1e-6, ny_ * h_ - 1e-6);
      J_[p] *= 1.0 + dt_ * (c00_[p] + c11_[p]);
    }
  }

  static constexpr int ghosts = 2;
  static constexpr int steps_between_restarts = 1000;
  int node(int i, int j) const { return (i + ghosts) + (j + ghosts) * sx_; }
  void weights(double x, int& base, double* w, double* dw) const {
    base = static_cast<int>(std::floor(x - 0.5));
    const double f = x - base, a = 1.5 - f, b = f - 1.0, c = f - 0.5;
    w[0] = 0.5 * a * a, w[1] = 0.75 - b * b, w[2] = 0.5 * c * c;
    dw[0] = -a / h_, dw[1] = -2.0 * b / h_, dw[2] = c / h_;
  }

  PlainForm form_;
  double h_, K_, gamma_, mu_, g_, dt_;
  int nx_, ny_, sx_;
  int steps_since_restart_ = 0;
  std::vector<double> x0_, y0_, x_, y_, vx_, vy_, c00_, c01_, c10_, c11_, l00_, l01_, l10_, l11_, J_, V0_, m_;
  std::vector<double> gm_, gpx_, gpy_, gfx_, gfy_, gvx_, gvy_;
};

// Particle-steps per second of the first `copies` loops stepped `steps` times side by side, one per thread
// (two copies on two cores: whether the cores are independent at this moment, the premise of the 1.8x
// target). The loops persist between calls, so that windows of the engine and of the yardstick can
// alternate and see the same moments of a noisy machine.
inline double plain_loop_window(std::vector<PlainLoop>& loops, int copies, int steps) {
  std::vector<double> seconds(copies);
#pragma omp parallel num_threads(copies)
  {
    PlainLoop& loop = loops[omp_get_thread_num()];
    const auto start = std::chrono::steady_clock::now();
    for (int s = 0; s < steps; ++s) loop.step();
    seconds[omp_get_thread_num()] =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  return static_cast<double>(loops.front().size()) * steps * copies /
         *std::max_element(seconds.begin(), seconds.end());
}

}  // namespace ks_bench
