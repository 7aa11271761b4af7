// The packing correction (engine/stages/packing_correction.h): particles packed closer than their volumes
// allow are spread until they fill them; a uniformly filled region, compressed or not, is left alone.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <string>
#include <vector>

#include "engine/kernels/stencil.h"
#include "engine/scene/scene.h"
#include "engine/simulation/simulation.h"
#include "support.h"

namespace {

using ks_test::case_path;
using ks_test::SingleThread;

// The mean distance from each of the particles `ids` to its nearest neighbour, over the spacing their
// volumes ask for (sqrt(J V0) = h / 2): 1 on the initial lattice, 0.8 in the squeezed patch.
double mean_neighbour_distance(const ks::Particles<2>& particles, const std::vector<std::uint32_t>& ids) {
  std::vector<std::size_t> index_of(particles.size());
  for (std::size_t p = 0; p < particles.size(); ++p) index_of[particles.id[p]] = p;
  double sum = 0.0;
  for (const std::uint32_t id : ids) {
    const std::size_t p = index_of[id];
    double nearest = 1e300;
    for (std::size_t q = 0; q < particles.size(); ++q)
      if (q != p) nearest = std::min(nearest, (particles.position[q] - particles.position[p]).norm());
    sum += nearest / std::sqrt(particles.J[p] * particles.reference_volume[p]);
  }
  return sum / static_cast<double>(ids.size());
}

// A 0.2 m box filled with water at rest, no gravity, J = 1 (so no stress), whose central 6 x 6 cells are
// squeezed by 0.8 towards the centre: packed 1 / 0.64 = 1.56 times closer than their volumes allow, as the
// floor layer of the dam break ends up (reports/kinematic-anomaly.md), inside a ring left under-filled.
ks::Simulation<2> squeezed_patch(double beta, std::vector<std::uint32_t>& patch, double factor = 0.8,
                                 bool fill_gaps = false, double patch_half_width = 0.03) {
  const nlohmann::json document = nlohmann::json::parse(R"({
    "domain": {"size": [0.2, 0.2], "cell_size": 0.01},
    "gravity": [0.0, 0.0],
    "materials": {"water": {"density": 1000.0, "eos": "power", "K": 150000.0, "gamma": 7.0, "viscosity": 0.5}},
    "bodies": [{"material": "water", "min": [0.0, 0.0], "max": [0.2, 0.2], "particles_per_cell": 2}],
    "solver": {"stabilization": "cell_J"},
    "end_time": 1.0,
    "output": {"frame_interval": 0.0}
  })");
  ks::Scene scene =
      ks::parse_scene(document,
                      {"solver.packing_correction=" + std::to_string(beta),
                       std::string("solver.packing_fill_gaps=") + (fill_gaps ? "true" : "false")},
                      "patch");
  ks::Simulation<2> sim(scene);
  ks::Particles<2> particles = sim.particles();
  const ks::Vec<2> centre(0.1, 0.1);
  patch.clear();
  for (std::size_t p = 0; p < particles.size(); ++p) {
    ks::Vec<2>& x = particles.position[p];
    if ((x - centre).cwiseAbs().maxCoeff() < 0.03) {
      if ((x - centre).cwiseAbs().maxCoeff() < patch_half_width) patch.push_back(particles.id[p]);
      x = centre + factor * (x - centre);
    }
  }
  sim.restore(particles, sim.clock(), 0.0, 0);
  return sim;
}

}  // namespace

TEST_CASE("the packing correction spreads particles packed closer than their volumes", "[packing]") {
  SingleThread single_thread;
  std::vector<std::uint32_t> patch;
  ks::Simulation<2> sim = squeezed_patch(0.5, patch);
  REQUIRE(patch.size() == 144);
  const double before = mean_neighbour_distance(sim.particles(), patch);
  REQUIRE(before == Approx(0.8));
  for (int s = 0; s < 400; ++s) sim.step();
  REQUIRE(sim.measures().blow_up_reason.empty());
  const double after = mean_neighbour_distance(sim.particles(), patch);
  INFO("mean nearest-neighbour distance in the squeezed patch, over its volumes' spacing: "
       << before << " -> " << after);
  // A filled arrangement that is not a lattice has a mean below 1 (a random one about 0.5): more than
  // half the way back from 0.8 is the lattice recovered.
  CHECK(after > 0.9);
  // Positions only: the shift moves no momentum (there is no stress, J = 1, so nothing else does either).
  double speed = 0.0;
  for (const ks::Vec<2>& v : sim.particles().velocity) speed = std::max(speed, v.norm());
  CHECK(speed < 1e-12);

  // The engine alone does not see the squeeze: J = 1 carries no stress, the patch stays packed.
  ks::Simulation<2> control = squeezed_patch(0.0, patch);
  for (int s = 0; s < 400; ++s) control.step();
  CHECK(mean_neighbour_distance(control.particles(), patch) == Approx(before).epsilon(1e-9));
}

TEST_CASE("the packing correction leaves still water, compressed by its weight, where it is", "[packing]") {
  SingleThread single_thread;
  // The hydrostatic start compresses each particle to the J of its depth and spaces the particles to
  // match (V_p = J V0_p = spacing^2): the layer fills its cells as its volumes say, so nothing moves
  // beyond what the run without the correction does.
  const std::string fill_gaps = GENERATE(as<std::string>{}, "false", "true");
  INFO("packing_fill_gaps = " << fill_gaps);
  auto positions_after = [&](const std::string& beta) {
    const ks::Scene scene =
        ks::load_scene(case_path("still_water"),
                       {"end_time=0.1", "output.frame_interval=0", "solver.packing_correction=" + beta,
                        "solver.packing_fill_gaps=" + fill_gaps});
    ks::Simulation<2> sim(scene);
    while (!sim.reached_end_time()) sim.step();
    std::vector<ks::Vec<2>> by_id(sim.particles().size());
    for (std::size_t p = 0; p < by_id.size(); ++p) by_id[sim.particles().id[p]] = sim.particles().position[p];
    return by_id;
  };
  const std::vector<ks::Vec<2>> corrected = positions_after("0.5"), plain = positions_after("0");
  double difference = 0.0;
  for (std::size_t p = 0; p < plain.size(); ++p)
    difference = std::max(difference, (corrected[p] - plain[p]).norm());
  const double h = 0.01;
  INFO("largest position difference after 0.1 s: " << difference / h << " h");
  CHECK(difference < 1e-6 * h);
}

// RMS of phi - 1, phi_i = sum_p w_ip J_p V0_p / h^2 the volume fraction the particles claim (quadratic
// B-spline, the scene's kernel), over the nodes within `half_width` of the box's centre.
double fill_misfit(const ks::Simulation<2>& sim, double half_width) {
  const ks::Grid<2>& grid = sim.grid();
  std::vector<double> phi(grid.node_count(), 0.0);
  const ks::Particles<2>& particles = sim.particles();
  for (std::size_t p = 0; p < particles.size(); ++p) {
    const ks::Stencil<2, ks::QuadraticBSplineKernel> stencil(ks::QuadraticBSplineKernel{},
                                                             particles.position[p], grid.h, grid.cells);
    const int base = grid.index(stencil.base);
    stencil.for_each_node(grid.stride, [&](int offset, double w, const ks::Vec<2>&, const ks::Vec<2>&) {
      phi[base + offset] += w * particles.J[p] * particles.reference_volume[p] / (grid.h * grid.h);
    });
  }
  double sum = 0.0;
  int count = 0;
  for (int i = 0; i < static_cast<int>(grid.node_count()); ++i) {
    const ks::Vec<2> x = grid.node_of(i).cast<double>() * grid.h;
    if ((x - ks::Vec<2>(0.1, 0.1)).cwiseAbs().maxCoeff() <= half_width)
      sum += (phi[i] - 1.0) * (phi[i] - 1.0), ++count;
  }
  return std::sqrt(sum / count);
}

TEST_CASE("filling gaps, the packing correction also closes a patch stretched apart inside the fluid",
          "[packing]") {
  SingleThread single_thread;
  // Stretched by 1.2 the patch's particles fill 1 / 1.44 of its core's cells (phi = 0.69, inside the
  // fluid: every node within two at least half full) and over-fill the ring they were pushed into. The
  // one-sided correction only spreads the ring; filling the gaps draws the core back together as well.
  auto misfit_after = [](bool fill_gaps, double& before) {
    std::vector<std::uint32_t> patch;
    ks::Simulation<2> sim = squeezed_patch(0.5, patch, 1.2, fill_gaps);
    before = fill_misfit(sim, 0.04);
    for (int s = 0; s < 400; ++s) sim.step();
    REQUIRE(sim.measures().blow_up_reason.empty());
    return fill_misfit(sim, 0.04);
  };
  double before = 0.0;
  const double one_sided = misfit_after(false, before), filling = misfit_after(true, before);
  INFO("RMS of phi - 1 over the patch's nodes: " << before << " at the start, after 400 steps " << one_sided
                                                 << " one-sided, " << filling << " filling gaps");
  CHECK(before > 0.2);
  CHECK(filling < 0.1 * one_sided);
  CHECK(filling < 0.01);
}
