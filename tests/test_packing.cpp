// The packing correction (stepper/packing_correction.h): particles packed closer than their volumes
// allow are spread until they fill them; a uniformly filled region, compressed or not, is left alone.
#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <string>
#include <vector>

#include "scene/scene.h"
#include "stepper/simulation.h"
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
ks::Simulation<2> squeezed_patch(double beta, std::vector<std::uint32_t>& patch) {
  const nlohmann::json document = nlohmann::json::parse(R"({
    "domain": {"size": [0.2, 0.2], "cell_size": 0.01},
    "gravity": [0.0, 0.0],
    "materials": {"water": {"density": 1000.0, "eos": "power", "K": 150000.0, "gamma": 7.0, "viscosity": 0.5}},
    "bodies": [{"material": "water", "min": [0.0, 0.0], "max": [0.2, 0.2], "particles_per_cell": 2}],
    "solver": {"stabilization": "cell_J"},
    "end_time": 1.0,
    "output": {"frame_interval": 0.0}
  })");
  ks::Scene scene = ks::parse_scene(document, {"solver.packing_correction=" + std::to_string(beta)}, "patch");
  ks::Simulation<2> sim(scene);
  ks::Particles<2> particles = sim.particles();
  const ks::Vec<2> centre(0.1, 0.1);
  patch.clear();
  for (std::size_t p = 0; p < particles.size(); ++p) {
    ks::Vec<2>& x = particles.position[p];
    if ((x - centre).cwiseAbs().maxCoeff() < 0.03) {
      x = centre + 0.8 * (x - centre);
      patch.push_back(particles.id[p]);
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
  auto positions_after = [](const std::string& beta) {
    const ks::Scene scene =
        ks::load_scene(case_path("still_water"),
                       {"end_time=0.1", "output.frame_interval=0", "solver.packing_correction=" + beta});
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
