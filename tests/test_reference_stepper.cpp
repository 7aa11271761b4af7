// The engine against the reference stepper (engine/simulation/reference_stepper.h), the plain serial form
// of the default variant: every optimisation of the engine (bins, coloured tiles, fused regions, factored
// loops, cached stresses, re-sorting) is held to it. The two sum in different orders, so they agree to
// round-off, not bit for bit: after 300 steps the states differ by parts in 1e13 to 1e15 (positions by
// ~5e-15 m, velocities by ~2e-13 m/s, C by ~2e-11 1/s, J by ~5e-15). The bounds are a hundred times that,
// and far below any difference a changed formula or a lost contribution makes.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <vector>

#include "engine/scene/scene.h"
#include "engine/simulation/reference_stepper.h"
#include "engine/simulation/simulation.h"
#include "support.h"

namespace {

struct Differences {
  double position = 0, velocity = 0, affine = 0, J = 0, time = 0;
};

// The largest difference of each particle quantity, particles matched by id.
Differences differences(const ks::Simulation<2>& engine, const ks::ReferenceStepper& reference) {
  const ks::Particles<2>& e = engine.particles();
  const ks::Particles<2>& r = reference.particles();
  Differences most;
  for (std::size_t p = 0; p < e.size(); ++p) {
    const std::size_t q = e.id[p];
    most.position = std::max(most.position, (e.position[p] - r.position[q]).cwiseAbs().maxCoeff());
    most.velocity = std::max(most.velocity, (e.velocity[p] - r.velocity[q]).cwiseAbs().maxCoeff());
    most.affine = std::max(most.affine, (e.affine[p] - r.affine[q]).cwiseAbs().maxCoeff());
    most.J = std::max(most.J, std::abs(e.J[p] - r.J[q]));
  }
  most.time = std::abs(engine.clock().time - reference.clock().time);
  return most;
}

}  // namespace

TEST_CASE("the engine's default variant follows the reference stepper to round-off on the dam break",
          "[verification][reference]") {
  const int threads = GENERATE(1, 2);
  omp_set_num_threads(threads);
  const ks::Scene scene = ks::load_scene(ks_test::case_path("dam_break"), {"end_time=1.0"});
  ks::Simulation<2> engine(scene);
  ks::ReferenceStepper reference(scene);
  constexpr int steps = 300;  // past two re-sorts of the engine's arrays an interval apart, into the slump
  double fastest = 0.0;
  for (int s = 0; s < steps; ++s) {
    engine.step();
    reference.step();
    fastest = std::max(fastest, engine.measures().max_speed);
  }
  const Differences d = differences(engine, reference);
  INFO("threads " << threads << ": after " << steps << " steps (t = " << engine.clock().time
                  << " s, fastest particle " << fastest << " m/s): position " << d.position << " m, velocity "
                  << d.velocity << " m/s, affine " << d.affine << " 1/s, J " << d.J << ", time " << d.time
                  << " s");
  CHECK(engine.clock().step == reference.clock().step);
  CHECK(fastest > 0.1);  // the column is slumping: the comparison is of a moving flow
  CHECK(d.position < 1e-12);
  CHECK(d.velocity < 1e-10);
  CHECK(d.affine < 1e-8);
  CHECK(d.J < 1e-12);
  CHECK(d.time < 1e-15);
  omp_set_num_threads(1);
}

TEST_CASE("the reference stepper refuses every variant but the default", "[reference]") {
  for (const char* set : {"solver.transfer=flip", "solver.kernel=gimp", "solver.scheme=musl",
                          "solver.dt=1e-4", "solver.stabilization=cell_J", "solver.packing_correction=0.5"}) {
    INFO(set);
    CHECK_THROWS_AS(ks::ReferenceStepper(ks::load_scene(ks_test::case_path("dam_break"), {set})),
                    std::invalid_argument);
  }
}
