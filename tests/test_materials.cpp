// Fluid materials: the equations of state against their closed forms (docs/physics.md) and against
// their own energy and tangent modulus by central differences; the hydrostatic J against the equation of
// equilibrium it solves; Newtonian viscosity in plane strain against the 3D deviator it stands for.
#include <catch2/catch.hpp>
#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <variant>
#include <vector>

#include "engine/materials/fluid.h"

namespace {

constexpr double K = 2.0e4;        // Pa: soft, so that the hydrostatic column below compresses visibly
constexpr double tait_C = 0.0894;  // the universal Tait constant
constexpr double rho0 = 1000.0;    // kg/m^3
constexpr double g = 9.81;         // m/s^2
constexpr double eps = std::numeric_limits<double>::epsilon();

struct NamedEos {
  std::string name;
  ks::AnyEos eos;
  // P(J) written out from docs/physics.md, independently of the code under test.
  std::function<double(double)> closed_form_pressure;
};

// Power law with the usual integer exponent (repeated squaring), gamma 1 (the logarithmic energy) and a
// non-integer one (std::pow), and Tait.
std::vector<NamedEos> all_eos() {
  const auto power = [](const char* name, double gamma) {
    return NamedEos{name, ks::PowerLawEos(K, gamma),
                    [gamma](double J) { return K * (std::pow(J, -gamma) - 1.0); }};
  };
  const auto tait_pressure = [](double J) { return tait_C * K * (std::exp((1.0 - J) / tait_C) - 1.0); };
  return {power("power law, gamma 7", 7.0), power("power law, gamma 1", 1.0),
          power("power law, gamma 3.5", 3.5), NamedEos{"Tait", ks::TaitEos(K, tait_C), tait_pressure}};
}

template <class F>
double central_difference(F&& f, double x, double step) {
  return (f(x + step) - f(x - step)) / (2.0 * step);
}

// J in [0.5, 1.5]: compression to half and expansion by half, wider than any healthy run visits.
std::vector<double> volume_ratios() {
  std::vector<double> J;
  for (int n = 0; n <= 100; ++n) J.push_back(0.5 + 0.01 * n);
  return J;
}

template <int Dim>
ks::Mat<Dim> rigid_rotation(double rate);

template <>
ks::Mat<2> rigid_rotation<2>(double rate) {
  ks::Mat<2> L;
  L << 0.0, -rate, rate, 0.0;
  return L;
}

template <>
ks::Mat<3> rigid_rotation<3>(double rate) {
  ks::Mat<3> L;  // spin about (1, 2, 3) / |.|: L = rate [n]x, skew
  const Eigen::Vector3d n = Eigen::Vector3d(1.0, 2.0, 3.0).normalized();
  L << 0.0, -n.z(), n.y(), n.z(), 0.0, -n.x(), -n.y(), n.x(), 0.0;
  return rate * L;
}

}  // namespace

TEST_CASE("equations of state vanish at J = 1 and match their closed forms", "[materials]") {
  for (const NamedEos& named : all_eos()) {
    INFO(named.name);
    std::visit(
        [&](const auto& eos) {
          // At J = 1 every term cancels exactly in exact arithmetic; allow an ulp or two of K.
          CHECK(eos.pressure(1.0) == Approx(0.0).margin(4 * eps * K));
          CHECK(eos.stored_energy(1.0) == Approx(0.0).margin(4 * eps * K));
          for (const double J : volume_ratios()) {
            INFO("J = " << J);
            // Repeated squaring against std::pow: a few ulps of J^-gamma, which is at most 2^7 here.
            const double expected = named.closed_form_pressure(J);
            CHECK(eos.pressure(J) == Approx(expected).margin(64 * eps * (std::abs(expected) + K)));
            // The all-at-once evaluation (for the per-step state measures) must be the same numbers.
            if constexpr (requires { eos.evaluate(J); }) {
              const auto point = eos.evaluate(J);
              CHECK(point.pressure == Approx(eos.pressure(J)).margin(4 * eps * (std::abs(expected) + K)));
              CHECK(point.tangent_bulk_modulus == Approx(eos.tangent_bulk_modulus(J)).epsilon(4 * eps));
              CHECK(point.stored_energy ==
                    Approx(eos.stored_energy(J)).margin(4 * eps * (eos.stored_energy(J) + K)));
            }
          }
        },
        named.eos);
  }
}

TEST_CASE("pressure is minus the derivative of the stored energy and K_t is -J dP/dJ", "[materials]") {
  // Central differences with step 1e-5: truncation step^2 |f'''| / 6 is at most about 1e-5 K at J = 0.5 for
  // gamma 7 (|P'''| = 504 K 2^10), i.e. 1e-8 of |K_t| + K there; round-off eps |P| / step ~ 1e-9 K.
  constexpr double step = 1e-5, relative = 1e-7;
  for (const NamedEos& named : all_eos()) {
    INFO(named.name);
    std::visit(
        [&](const auto& eos) {
          const auto W = [&](double J) { return eos.stored_energy(J); };
          const auto P = [&](double J) { return eos.pressure(J); };
          for (const double J : volume_ratios()) {
            INFO("J = " << J);
            const double pressure = eos.pressure(J);
            CHECK(-central_difference(W, J, step) ==
                  Approx(pressure).margin(relative * (std::abs(pressure) + K)));
            const double modulus = eos.tangent_bulk_modulus(J);
            CHECK(-J * central_difference(P, J, step) == Approx(modulus).margin(relative * (modulus + K)));
          }
        },
        named.eos);
  }
}

TEST_CASE("hydrostatic J solves the equilibrium dP/dd = rho0 g / J and is 1 at the surface", "[materials]") {
  // Fluid at rest: dP/dy = -rho g with rho = rho0 / J, so with depth d below the surface,
  // dP(J(d))/dd = rho0 g / J(d), J(0) = 1. Differences in d with step 1e-4 m: truncation (step / 2 m)^2 ~
  // 1e-9 relative (2 m is the scale K / (rho0 g) of P(d)), round-off eps P / step ~ 1e-11 relative.
  constexpr double step = 1e-4, relative = 1e-7;
  for (const NamedEos& named : all_eos()) {
    INFO(named.name);
    std::visit(
        [&](const auto& eos) {
          const auto J = [&](double depth) { return eos.hydrostatic_J(rho0 * g * depth); };
          const auto P = [&](double depth) { return eos.pressure(J(depth)); };
          CHECK(J(0.0) == Approx(1.0).margin(4 * eps));
          for (int n = 1; n <= 40; ++n) {
            // Depths to 2 m: J down to 0.37 (gamma 1), 0.76 (Tait), 0.81 (gamma 3.5), 0.90 (gamma 7).
            const double depth = 0.05 * n;  // m
            INFO("depth = " << depth << " m");
            const double expected = rho0 * g / J(depth);
            CHECK(central_difference(P, depth, step) == Approx(expected).epsilon(relative));
          }
        },
        named.eos);
  }
}

TEST_CASE("plane-strain viscous stress is the trace-free 3D deviator of the symmetric velocity gradient",
          "[materials]") {
  constexpr double mu = 0.5;  // Pa s, the problem's 500 cP
  ks::Mat<2> L;               // 1/s: shear, stretch, compression and spin together, non-zero trace
  L << 0.3, 1.2, -0.4, -0.1;
  // The same flow in 3D with D_zz = 0, and the textbook s = 2 mu (D - tr D / 3 I) there.
  Eigen::Matrix3d D3 = Eigen::Matrix3d::Zero();
  D3.topLeftCorner<2, 2>() = 0.5 * (L + L.transpose());
  const Eigen::Matrix3d s3 = 2.0 * mu * (D3 - D3.trace() / 3.0 * Eigen::Matrix3d::Identity());

  // Each value is a handful of operations on numbers of order 1: a few ulps (2.2e-16), here bounded
  // generously enough to let the code order its operations differently.
  constexpr double tolerance = 1e-14;
  const ks::Mat<2> s = ks::viscous_stress<2>(L, mu);
  CHECK((s - s3.topLeftCorner<2, 2>()).cwiseAbs().maxCoeff() <= tolerance);
  CHECK(ks::viscous_out_of_plane_stress<2>(L, mu) == Approx(s3(2, 2)).margin(tolerance));
  // The dissipation s : D = 2 mu |dev D|^2 with the 3D deviator, whose zz entry -tr D / 3 counts although
  // D_zz = 0; s : D itself has no zz term (D_zz = 0), so the in-plane s : D must give the same number.
  const double dissipation = (s3.array() * s3.array()).sum() / (2.0 * mu);
  CHECK(dissipation > 0.0);
  CHECK(ks::viscous_dissipation_rate<2>(L, mu) == Approx(dissipation).margin(tolerance));
  const double in_plane_power = (s.array() * D3.topLeftCorner<2, 2>().array()).sum();
  CHECK(ks::viscous_dissipation_rate<2>(L, mu) == Approx(in_plane_power).margin(tolerance));
}

TEST_CASE("viscosity gives no stress and no dissipation in a rigid rotation", "[materials]") {
  constexpr double mu = 0.5, rate = 3.0;  // Pa s, 1/s
  // D of a skew gradient is exactly zero: (L + L^T) / 2 cancels entry by entry.
  CHECK(ks::viscous_stress<2>(rigid_rotation<2>(rate), mu).cwiseAbs().maxCoeff() == 0.0);
  CHECK(ks::viscous_out_of_plane_stress<2>(rigid_rotation<2>(rate), mu) == 0.0);
  CHECK(ks::viscous_dissipation_rate<2>(rigid_rotation<2>(rate), mu) == 0.0);
  CHECK(ks::viscous_stress<3>(rigid_rotation<3>(rate), mu).cwiseAbs().maxCoeff() == 0.0);
  CHECK(ks::viscous_dissipation_rate<3>(rigid_rotation<3>(rate), mu) == 0.0);
}

TEST_CASE("artificial bulk viscosity: isotropic, alpha rho c_t h, blind to isochoric flow, dissipative",
          "[materials]") {
  constexpr double alpha = 0.3, h = 0.01, rho0 = 1000.0, J = 0.98;
  const ks::PowerLawEos eos(1.5e6, 7.0);
  const double mu_b = ks::bulk_viscosity_coefficient(alpha * h, rho0, J, eos.tangent_bulk_modulus(J));
  const double rho = rho0 / J, c_t = std::sqrt(eos.tangent_bulk_modulus(J) / rho);
  CHECK(mu_b == Approx(alpha * rho * c_t * h).epsilon(1e-14));

  ks::Mat<2> L;  // 1/s, non-zero trace
  L << 0.3, 1.2, -0.4, -0.1;
  const ks::Mat<2> sigma = ks::bulk_viscous_stress<2>(L, mu_b);
  CHECK(sigma(0, 1) == 0.0);
  CHECK(sigma(1, 0) == 0.0);
  CHECK(sigma(0, 0) == Approx(mu_b * 0.2).epsilon(1e-14));
  CHECK(sigma(1, 1) == sigma(0, 0));
  // The stress power sigma : D is the dissipation, positive in expansion and in compression alike.
  const ks::Mat<2> D = 0.5 * (L + L.transpose());
  CHECK((sigma.array() * D.array()).sum() ==
        Approx(ks::bulk_viscous_dissipation_rate<2>(L, mu_b)).epsilon(1e-14));
  CHECK(ks::bulk_viscous_dissipation_rate<2>(ks::Mat<2>(-L), mu_b) ==
        ks::bulk_viscous_dissipation_rate<2>(L, mu_b));
  // Shear and spin (trace-free L) feel nothing.
  ks::Mat<2> isochoric;
  isochoric << 0.7, 1.2, -0.4, -0.7;
  CHECK(ks::bulk_viscous_stress<2>(isochoric, mu_b).cwiseAbs().maxCoeff() == 0.0);
  CHECK(ks::bulk_viscous_dissipation_rate<2>(isochoric, mu_b) == 0.0);
}
