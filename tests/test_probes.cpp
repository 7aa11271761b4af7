// Probes (probes/): they observe and never change the run; each value they report is checked against a
// direct computation on the same state.
#include <omp.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "engine/core/errors.h"
#include "engine/scene/scene.h"
#include "engine/simulation/simulation.h"
#include "probes/condition_number.h"
#include "probes/probe_set.h"
#include "support.h"

namespace {

using ks_test::case_path;

// Every probe on, F tracked, and thresholds low enough that events fire: the most the probes can do.
std::vector<std::string> every_probe_on() {
  return {"probes.f_condition.enabled=true",    "probes.f_condition.threshold=1.5",
          "probes.small_mass.acceleration_g=1", "probes.motion.acceleration_g=1",
          "probes.pressure_noise.interval=7",   "probes.pressure_noise.checkerboard_threshold=0.01",
          "probes.kick.acceleration_g=0.5",     "probes.kick.strong_acceleration_g=2",
          "probes.kick.deformed_grad_v=0.1"};
}

struct Trajectory {
  std::vector<std::uint64_t> hashes;
  std::size_t events = 0;
};

// The state hash after every step, with the scene's probes watching (when they are enabled).
Trajectory observed_trajectory(const ks::Scene& scene, int steps) {
  ks::Simulation<2> sim(scene);
  std::unique_ptr<ks::ProbeSet<2>> probes;
  if (scene.probes.enabled) {
    probes = std::make_unique<ks::ProbeSet<2>>(scene, sim);
    sim.set_observer(probes.get(), probes->needs());
  }
  Trajectory t{{sim.state_hash()}};
  for (int s = 0; s < steps && !sim.reached_end_time(); ++s) {
    sim.step();
    t.hashes.push_back(sim.state_hash());
  }
  if (probes) t.events = probes->log().size();
  return t;
}

}  // namespace

TEST_CASE("turning every probe on changes no bit of the trajectory", "[probes][determinism]") {
  ks_test::SingleThread one;
  // Viscous APIC (L kept by the scheme), inviscid FLIP (L and F observed only), USF with F, MUSL XPIC.
  const std::vector<std::vector<std::string>> variants = {
      {},
      {"materials.water.viscosity=0", "solver.transfer=flip"},
      {"solver.scheme=usf", "solver.deformation=F"},
      {"solver.scheme=musl", "solver.transfer=xpic", "solver.stabilization=pressure_smoothing"}};
  for (const auto& variant : variants) {
    std::vector<std::string> bare = variant, watched = variant;
    bare.push_back("probes.enabled=false");
    for (const std::string& o : every_probe_on()) watched.push_back(o);
    INFO("variant: " << (variant.empty() ? "default" : variant.front()));
    const Trajectory reference = observed_trajectory(ks::load_scene(case_path("dam_break"), bare), 400);
    const Trajectory observed = observed_trajectory(ks::load_scene(case_path("dam_break"), watched), 400);
    CHECK(reference.events == 0);
    CHECK(observed.events > 0);  // the probes did look (and said so)
    REQUIRE(observed.hashes.size() == reference.hashes.size());
    for (std::size_t s = 0; s < reference.hashes.size(); ++s) {
      INFO("step " << s);
      REQUIRE(observed.hashes[s] == reference.hashes[s]);
    }
  }
}

TEST_CASE("the probes block: defaults are resolved, unknown keys and bad values refused", "[probes][scene]") {
  const ks::Scene scene = ks::load_scene(case_path("dam_break"));
  CHECK(scene.probes.enabled);
  CHECK(scene.probes.policy == ks::RunPolicy::stop_at_blow_up);
  CHECK(scene.resolved["probes"]["policy"] == "stop_at_blow_up");
  CHECK(scene.resolved["probes"]["kick"]["acceleration_g"] == 100.0);
  CHECK(scene.resolved["probes"]["f_condition"]["enabled"] == false);
  const ks::Scene stopping = ks::load_scene(case_path("dam_break"), {"probes.policy=stop_at_kick"});
  CHECK(stopping.probes.policy == ks::RunPolicy::stop_at_kick);

  auto refused = [](const std::string& assignment, const std::string& path) {
    try {
      ks::load_scene(case_path("dam_break"), {assignment});
    } catch (const ks::SceneError& error) {
      return std::string(error.what()).find(path) != std::string::npos;
    }
    return false;
  };
  CHECK(refused("probes.kick.acceleration=5", "probes.kick.acceleration"));
  CHECK(refused("probes.policy=sometimes", "probes.policy"));
  CHECK(refused("probes.J.min=1.5", "probes.J.min"));
  CHECK(refused("probes.energy.window_steps=0", "probes.energy.window_steps"));
  CHECK(refused("probes.motion.enabled=1", "probes.motion.enabled"));
}

TEST_CASE("cond(F) in closed form matches the singular values", "[probes]") {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> entry(-2.0, 2.0);
  for (int k = 0; k < 200; ++k) {
    ks::Mat<2> F;
    F << entry(rng), entry(rng), entry(rng), entry(rng);
    const Eigen::JacobiSVD<ks::Mat<2>> svd(F);
    const double expected = svd.singularValues()[0] / svd.singularValues()[1];
    CHECK(ks::condition_number(F) == Approx(expected).epsilon(1e-9));
  }
  CHECK(ks::condition_number(ks::Mat<2>(ks::Mat<2>::Identity())) == 1.0);
  ks::Mat<2> shear;
  shear << 1.0, 3.0, 0.0, 1.0;  // simple shear of amount 3: cond = ((3 + sqrt(13)) / 2)^2
  CHECK(ks::condition_number(shear) == Approx(std::pow((3.0 + std::sqrt(13.0)) / 2.0, 2)));
}

TEST_CASE("an alarm reports once per excursion, again only after rest or escalation", "[probes]") {
  ks::Alarm alarm;
  CHECK(alarm.crossed(2.0, 1.0, 0));
  CHECK_FALSE(alarm.crossed(3.0, 1.0, 1));                              // same excursion
  CHECK_FALSE(alarm.crossed(0.5, 1.0, 2));                              // back below: re-armed
  CHECK_FALSE(alarm.crossed(2.0, 1.0, 3));                              // but within the hold-off
  CHECK(alarm.crossed(25.0, 1.0, 4));                                   // ten times the last report
  CHECK_FALSE(alarm.crossed(2.0, 1.0, 10 + ks::Alarm::holdoff_steps));  // not re-armed since
  CHECK_FALSE(alarm.crossed(0.1, 1.0, 11 + ks::Alarm::holdoff_steps));
  CHECK(alarm.crossed(2.0, 1.0, 12 + ks::Alarm::holdoff_steps));
}

TEST_CASE("the particle scan follows the engine's re-sorts and measures accelerations by particle",
          "[probes]") {
  ks_test::SingleThread one;
  const ks::Scene scene = ks::load_scene(case_path("dam_break"), {"solver.sort_interval=3"});
  ks::Simulation<2> sim(scene);
  // Candidates by the strong-acceleration rule alone, at a limit some particles pass and others do not.
  const double strong = 9.0;
  ks::ParticleScan<2> scan(sim, {.kick_acceleration = std::numeric_limits<double>::infinity(),
                                 .strong_acceleration = strong,
                                 .kick_speed = std::numeric_limits<double>::infinity(),
                                 .quiet_window = 50});
  sim.set_observer(nullptr, scan.needs());
  // Velocity and cell by id before each step, to compute |dv| / dt and the moves independently of the
  // scan's arrays.
  std::vector<ks::Vec<2>> before(sim.particles().size());
  std::vector<int> cell_before(sim.particles().size());
  std::size_t steps_with_candidates = 0, steps_with_others = 0;
  for (int s = 0; s < 40; ++s) {
    for (std::size_t p = 0; p < sim.particles().size(); ++p) {
      before[sim.particles().id[p]] = sim.particles().velocity[p];
      cell_before[sim.particles().id[p]] = ks::ParticleScan<2>::linear_cell(sim.particles().position[p], sim.grid());
    }
    sim.step();
    scan.update(sim);
    double largest = -1.0;
    std::int64_t largest_at = -1;
    std::vector<std::uint32_t> candidates, moves;
    const double strong_dv2 = std::pow(strong * sim.step_dt(), 2);
    for (std::size_t p = 0; p < sim.particles().size(); ++p) {
      const double dv2 = (sim.particles().velocity[p] - before[sim.particles().id[p]]).squaredNorm();
      const double a = std::sqrt(dv2) / sim.step_dt();
      if (dv2 > largest) largest = dv2, largest_at = static_cast<std::int64_t>(p);
      if (dv2 > strong_dv2) candidates.push_back(static_cast<std::uint32_t>(p));
      if (ks::ParticleScan<2>::linear_cell(sim.particles().position[p], sim.grid()) !=
          cell_before[sim.particles().id[p]])
        moves.push_back(static_cast<std::uint32_t>(p));
      // Single-precision history: a relative error of about 1e-7 of the speed per step.
      REQUIRE(scan.acceleration(p) == Approx(a).margin(1e-5 / sim.step_dt()).epsilon(1e-3));
    }
    // The largest change is the first particle's that has it, its value from the double velocities.
    REQUIRE(scan.totals.acceleration.index == largest_at);
    REQUIRE(scan.totals.acceleration.value == std::sqrt(largest) * (1.0 / sim.step_dt()));
    // Candidates and moves: every one, in array order.
    std::vector<std::uint32_t> found, moved;
    for (const auto& c : scan.candidates) found.push_back(c.particle);
    for (const auto& m : scan.moves) moved.push_back(m.particle);
    REQUIRE(found == candidates);
    REQUIRE(moved == moves);
    REQUIRE(scan.totals.changed_cell == static_cast<int>(moves.size()));
    steps_with_candidates += !candidates.empty();
    steps_with_others += candidates.size() < sim.particles().size();
    // The cells the scan keeps are the particles' cells now.
    for (std::size_t p = 0; p < sim.particles().size(); ++p)
      REQUIRE(scan.previous_cell[p] ==
              ks::ParticleScan<2>::linear_cell(sim.particles().position[p], sim.grid()));
  }
  CHECK(steps_with_candidates > 0);
  CHECK(steps_with_others > 0);
  CHECK(sim.resorts() >= 13);
}

TEST_CASE("the particle scan and the events place a particle on a cell edge in one cell", "[probes]") {
  ks_test::SingleThread one;
  const ks::Scene scene = ks::load_scene(case_path("dam_break"));
  ks::Simulation<2> sim(scene);
  // Coordinates just below a cell edge where x / h and x (1 / h) round to either side of it (h = 1 cm).
  const double edges[] = {0.049999999999999996, 0.09999999999999999, 0.39999999999999997};
  ks::Particles<2> particles = sim.particles();
  for (int k = 0; k < 3; ++k) particles.position[k] = ks::Vec<2>(edges[k], edges[2 - k]);
  sim.restore(particles, sim.clock(), 0.0, 0);
  ks::ParticleScan<2> scan(sim, {.quiet_window = 50});
  scan.update(sim);  // the same state: no particle changed cell
  CHECK(scan.moves.empty());
  for (int k = 0; k < 3; ++k) {
    const ks::IVec<2> cell = ks::cell_of<2>(sim.particles().position[k], sim.grid());
    CHECK(scan.previous_cell[k] == cell[0] + cell[1] * sim.grid().cells[0]);
  }
}

TEST_CASE("the grid-crossing probe's census counts what the positions say, and after a restore too",
          "[probes]") {
  ks_test::SingleThread one;
  const ks::Scene scene = ks::load_scene(case_path("dam_break"));
  ks::Simulation<2> sim(scene);
  ks::ProbesSpec::GridCrossing spec;
  spec.region_cells = 4;
  spec.burst_fraction = 0.05;  // low enough that bursts are reported
  const ks::ScanLimits limits{.line_tolerance = 0.05};
  ks::ParticleScan<2> scan(sim, limits);
  ks::GridCrossingProbe<2> probe(spec, sim, scan);
  ks::EventLog log;
  const ks::Grid<2>& grid = sim.grid();
  const int regions_x = (grid.cells[0] + spec.region_cells - 1) / spec.region_cells;
  auto region_of = [&](int cell) {
    return (cell % grid.cells[0]) / spec.region_cells + (cell / grid.cells[0]) / spec.region_cells * regions_x;
  };
  // The census of the positions as they are, counted directly.
  struct Census {
    int near_line = 0, single_cells = 0;
    std::vector<int> regions;
  };
  auto count = [&] {
    Census c;
    std::vector<int> cells(grid.cells.prod(), 0);
    c.regions.assign(regions_x * ((grid.cells[1] + spec.region_cells - 1) / spec.region_cells), 0);
    for (const ks::Vec<2>& x : sim.particles().position) {
      const int cell = ks::ParticleScan<2>::linear_cell(x, grid);
      ++cells[cell], ++c.regions[region_of(cell)];
      bool near = false;
      for (int d = 0; d < 2; ++d) {
        const double offset = x[d] / grid.h - std::floor(x[d] / grid.h);
        near |= offset < limits.line_tolerance || offset > 1.0 - limits.line_tolerance;
      }
      c.near_line += near;
    }
    for (const int n : cells) c.single_cells += n == 1;
    return c;
  };
  auto observe = [&](ks::ParticleScan<2>& s, ks::GridCrossingProbe<2>& p, ks::EventLog& events) {
    s.update(sim);
    p.observe(ks::StepPoint::end_of_step, sim, events);
    std::vector<double> row;
    p.append_values(row);
    return row;  // changed_cell, busiest_region_changes, near_grid_line, single_particle_cells
  };
  Census census;
  std::size_t bursts = 0;
  for (int step = 0; step < 300; ++step) {
    sim.step();
    const std::vector<double> row = observe(scan, probe, log);
    if (sim.clock().step % ks::GridCrossingProbe<2>::census_interval == 0 || step == 0) census = count();
    CHECK(row[0] == scan.totals.changed_cell);
    CHECK(row[2] == census.near_line);
    CHECK(row[3] == census.single_cells);
    for (; bursts < log.size(); ++bursts) {
      const ks::Event& e = log.events()[bursts];
      const int lo_x = e.where["cells"]["min"][0], lo_y = e.where["cells"]["min"][1];
      CHECK(e.details["particles"].get<int>() == census.regions[region_of(lo_x + lo_y * grid.cells[0])]);
    }
  }
  CHECK(bursts > 0);
  CHECK(sim.resorts() > 0);
  // A probe and scan restored from the memory of this step report what the running ones do.
  ks::ObserverMemory memory;
  scan.save(memory);
  ks::ParticleScan<2> restored_scan(sim, limits);
  restored_scan.load(memory, sim);
  ks::GridCrossingProbe<2> restored(spec, sim, restored_scan);
  restored.load(probe.save());
  ks::EventLog restored_log;
  for (int step = 0; step < 25; ++step) {
    sim.step();
    CHECK(observe(restored_scan, restored, restored_log) == observe(scan, probe, log));
  }
}

TEST_CASE("the small-mass probe finds the light nodes that carry force", "[probes]") {
  ks_test::SingleThread one;
  const ks::Scene scene = ks::load_scene(case_path("dam_break"));
  ks::Simulation<2> sim(scene);
  ks::ProbesSpec::SmallMass spec;
  spec.acceleration_g = 1e300;  // values only
  ks::GridScan<2> nodes(false, spec.mass_fraction);
  ks::SmallMassProbe<2> probe(spec, ks::scene_scales(scene), nodes);
  struct Watch final : ks::StageObserver<2> {
    ks::GridScan<2>& nodes;
    ks::SmallMassProbe<2>& probe;
    ks::EventLog log;
    int expected_count = 0;
    double expected_min = 0.0, expected_max = 0.0;
    Watch(ks::GridScan<2>& n, ks::SmallMassProbe<2>& p) : nodes(n), probe(p) {}
    void at_point(ks::StepPoint stage, const ks::Simulation<2>& sim) override {
      if (stage != ks::StepPoint::after_grid_update) return;
      nodes.update(sim);
      probe.observe(stage, sim, log);
      // Every physical node of the grid, not only the active box.
      const ks::Grid<2>& grid = sim.grid();
      expected_count = 0;
      expected_min = 1e300, expected_max = 0.0;
      for (int j = 0; j <= grid.cells[1]; ++j)
        for (int i = 0; i <= grid.cells[0]; ++i) {
          const int n = grid.index({i, j});
          const double m = grid.mass[n], f = grid.force[n].norm();
          if (m > 0.0 && m < 0.01 * sim.full_cell_mass() && f > 0.0) {
            ++expected_count;
            expected_min = std::min(expected_min, m / sim.full_cell_mass());
            expected_max = std::max(expected_max, f / m);
          }
        }
    }
  } watch(nodes, probe);
  sim.set_observer(&watch, {});
  int seen = 0;
  for (int s = 0; s < 300; ++s) {
    sim.step();
    std::vector<double> row;
    probe.append_values(row);
    REQUIRE(row[0] == watch.expected_count);
    if (watch.expected_count > 0) {
      ++seen;
      REQUIRE(row[1] == Approx(watch.expected_min));
      REQUIRE(row[2] == Approx(watch.expected_max / 9.81));
    }
  }
  CHECK(seen > 100);  // the falling column's surface has light nodes nearly every step
}

TEST_CASE("probe values and events are the same for any thread count", "[probes][determinism]") {
  std::vector<std::string> overrides = every_probe_on();
  overrides.push_back("materials.water.viscosity=0");
  const ks::Scene scene = ks::load_scene(case_path("dam_break"), overrides);
  auto record = [&](int threads) {
    const int previous = omp_get_max_threads();
    omp_set_num_threads(threads);
    ks::Simulation<2> sim(scene);
    ks::ProbeSet<2> probes(scene, sim);
    sim.set_observer(&probes, probes.needs());
    std::vector<double> values;
    for (int s = 0; s < 300; ++s) {
      sim.step();
      probes.append_values(values);
    }
    std::string events;
    for (const ks::Event& e : probes.log().events()) events += e.to_json().dump() + "\n";
    omp_set_num_threads(previous);
    return std::make_pair(values, events);
  };
  const auto one = record(1), two = record(2);
  CHECK_FALSE(one.second.empty());
  CHECK(one.second == two.second);
  REQUIRE(one.first.size() == two.first.size());
  for (std::size_t k = 0; k < one.first.size(); ++k) {
    if (std::isnan(one.first[k]) && std::isnan(two.first[k])) continue;
    REQUIRE(one.first[k] == two.first[k]);
  }
}

TEST_CASE("the energy probe splits the budget residual: the transfers' loss, PIC's at both", "[probes]") {
  ks_test::SingleThread one;
  // PIC: the grid velocity is a mass-weighted mean of the particles' (P2G) and the particles' a
  // weighted mean of the nodes' (G2P); by Jensen's inequality with weights that sum to one, neither
  // mean carries more kinetic energy than what it averages, so PIC loses at both transfers.
  for (const char* transfer : {"pic", "apic", "flip"}) {
    const ks::Scene scene =
        ks::load_scene(case_path("dam_break"), {std::string("solver.transfer=") + transfer});
    ks::Simulation<2> sim(scene);
    ks::ProbesSpec::Energy spec;
    ks::GridScan<2> nodes(true, 0.0);
    ks::EnergyProbe<2> probe(spec, sim, nodes);
    struct Watch final : ks::StageObserver<2> {
      ks::GridScan<2>& nodes;
      ks::EnergyProbe<2>& probe;
      ks::EventLog log;
      double particle_kinetic = 0.0, grid_kinetic = 0.0, updated_grid_kinetic = 0.0;
      Watch(ks::GridScan<2>& n, ks::EnergyProbe<2>& p) : nodes(n), probe(p) {}
      // Over the physical nodes; a wall node holds its mirror image too, so half of it is the domain's.
      static double kinetic(const ks::Grid<2>& grid, const std::vector<ks::Vec<2>>& v) {
        double k = 0.0;
        for (int j = 0; j <= grid.cells[1]; ++j)
          for (int i = 0; i <= grid.cells[0]; ++i) {
            const int n = grid.index({i, j});
            const double share =
                (i == 0 || i == grid.cells[0] ? 0.5 : 1.0) * (j == 0 || j == grid.cells[1] ? 0.5 : 1.0);
            k += share * 0.5 * grid.mass[n] * v[n].squaredNorm();
          }
        return k;
      }
      void at_point(ks::StepPoint stage, const ks::Simulation<2>& sim) override {
        if (stage == ks::StepPoint::after_grid_update) {  // v^n and v^{n+1} on the grid, the particles as P2G
                                                          // found them
          particle_kinetic = sim.measures().kinetic_energy;
          grid_kinetic = kinetic(sim.grid(), sim.grid().velocity);
          updated_grid_kinetic = kinetic(sim.grid(), sim.grid().velocity_new);
          nodes.update(sim);
        }
        if (probe.watches(stage)) probe.observe(stage, sim, log);
      }
    } watch(nodes, probe);
    sim.set_observer(&watch, {});
    const double initial = sim.measures().total_energy();
    double transfers = 0.0;
    for (int s = 0; s < 400; ++s) {
      sim.step();
      transfers += (watch.grid_kinetic - watch.particle_kinetic) +
                   (sim.measures().kinetic_energy - watch.updated_grid_kinetic);
      std::vector<double> row;
      probe.append_values(row);  // budget_residual, window_rise, residual_transfers, residual_rest
      REQUIRE(row[0] == Approx(sim.measures().total_energy() + sim.dissipated_energy() - initial));
      REQUIRE(row[2] == Approx(transfers).margin(1e-12));
      REQUIRE(row[2] + row[3] == Approx(row[0]).margin(1e-9));
      if (std::string(transfer) == "pic") {
        REQUIRE(watch.grid_kinetic <= watch.particle_kinetic * (1.0 + 1e-12));
        REQUIRE(sim.measures().kinetic_energy <= watch.updated_grid_kinetic * (1.0 + 1e-12));
      }
    }
    std::vector<double> row;
    probe.append_values(row);
    INFO(transfer << ": transfers " << row[2] << " J, rest " << row[3] << " J");
    CHECK(row[2] < 0.0);  // 0.35 s of collapse: every transfer dissipates
  }
}
