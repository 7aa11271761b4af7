// The per-run metrics of summary.json (run/run_metrics.h), each against a computation of its own: the
// energy budget against series.csv, the late hydrostatic error of still water against zero, the
// checkerboard index of a constant and of a particle-scale alternating pressure, the column's period
// against 4 H / c, Martin & Moyce's surge front, and the metrics' independence of the probes.
#include <catch2/catch.hpp>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "engine/analysis/pressure_noise.h"
#include "engine/core/errors.h"
#include "engine/scene/scene.h"
#include "engine/simulation/simulation.h"
#include "run/run_case.h"
#include "run/run_metrics.h"
#include "support.h"

namespace {

using ks_test::case_path;
using ks_test::SingleThread;
using ks_test::TemporaryFolder;

// The metrics of a whole run of `scene`, measured as the run loop measures them.
nlohmann::json metrics_of_run(const ks::Scene& scene) {
  ks::Simulation<2> sim(scene);
  ks::RunMetrics<2> metrics(scene, sim, sim.measures().total_energy());
  while (!sim.reached_end_time()) {
    sim.step();
    metrics.after_step(sim);
    if (!sim.measures().blow_up_reason.empty()) break;
  }
  return metrics.json(scene);
}

// The columns of a CSV file by header name.
std::map<std::string, std::vector<double>> read_series(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> names;
  for (std::stringstream header(line); std::getline(header, line, ',');) names.push_back(line);
  std::map<std::string, std::vector<double>> columns;
  while (std::getline(in, line)) {
    std::stringstream row(line);
    for (std::size_t k = 0; k < names.size() && std::getline(row, line, ','); ++k)
      if (names[k] != "state_hash") columns[names[k]].push_back(std::stod(line));
  }
  return columns;
}

}  // namespace

TEST_CASE("still water's late hydrostatic error and checkerboard index are near zero", "[metrics]") {
  SingleThread one;
  const nlohmann::json still = metrics_of_run(ks::load_scene(case_path("still_water"), {"end_time=0.05"}));
  INFO(still.dump());
  REQUIRE(still["late_samples"].get<int>() >= 2);
  CHECK(still["hydrostatic_error_late"].get<double>() < 2e-3);
  CHECK(still["checkerboard_index_late"].get<double>() < 5e-3);
  // At rest the dynamic column weight is the static one; the lattice fills the space its volumes say.
  CHECK(still["hydrostatic_error_dynamic_late"].get<double>() < 2e-3);
  CHECK(still["packing_overfill_late"].get<double>() < 1e-6);
  CHECK(still["energy_budget_error"].get<double>() < 1e-6);
  CHECK(still["time_survived"].get<double>() == Approx(0.05));
  // The same measure on a dam break 0.05 s after release, far from rest: the column-weight reference
  // is no longer the pressure (the metric can tell the two apart).
  const nlohmann::json falling = metrics_of_run(ks::load_scene(case_path("dam_break"), {"end_time=0.05"}));
  INFO(falling.dump());
  CHECK(falling["hydrostatic_error_late"].get<double>() > 50 * still["hydrostatic_error_late"].get<double>());
}

TEST_CASE("the dynamic column weight holds where the static one fails: a column oscillating on its spring",
          "[metrics]") {
  SingleThread one;
  // Released stress-free, the column falls onto its own compression and rings about equilibrium: its
  // pressures are off the static column weight by the accelerations, which the dynamic column weight
  // counts (a 1D column has no side tractions, so the balance is exact but for the discretisation).
  const nlohmann::json column = metrics_of_run(ks::load_scene(case_path("column_oscillation")));
  INFO(column.dump());
  REQUIRE(column["late_samples"].get<int>() >= 2);
  const double static_error = column["hydrostatic_error_late"].get<double>();
  const double dynamic_error = column["hydrostatic_error_dynamic_late"].get<double>();
  CHECK(static_error > 0.05);
  CHECK(dynamic_error < 0.1 * static_error);
}

TEST_CASE("the checkerboard index is 0 for a constant pressure and the amplitude for a particle checkerboard",
          "[metrics]") {
  SingleThread one;
  const ks::Scene scene = ks::load_scene(case_path("still_water"));
  ks::Simulation<2> sim(scene);
  const ks::SceneScales scales = ks::scene_scales(scene);
  ks::PressureNoise<2> noise(scene, scales);
  ks::Particles<2>& particles = sim.mutable_particles();
  for (double& J : particles.J) J = 0.999;
  CHECK(noise.measure(sim).checkerboard_index == Approx(0.0).margin(1e-12));

  // J alternating between two values from one particle to its neighbours (spacing h / 2): the B-spline
  // projection, three nodes wide, averages it out, so P - P~ is the half difference almost everywhere.
  const double spacing = scene.cell_size / 2;
  for (std::size_t p = 0; p < particles.size(); ++p) {
    const long ix = std::lround(particles.position[p][0] / spacing - 0.5);
    const long iy = std::lround(particles.position[p][1] / spacing - 0.5);
    particles.J[p] = (ix + iy) % 2 == 0 ? 0.999 : 0.998;
  }
  const std::vector<double> pressure = sim.particle_pressures();
  const double half_difference = 0.5 * std::abs(pressure.front() - pressure[1]);
  const double checkerboard = noise.measure(sim).checkerboard_index * scales.hydrostatic_scale;
  INFO("P - P~ RMS " << checkerboard << " Pa, half the difference " << half_difference << " Pa");
  CHECK(checkerboard == Approx(half_difference).epsilon(0.1));
}

TEST_CASE("the column's oscillation period metric is within 3 % of 4 H / c", "[metrics]") {
  SingleThread one;
  const nlohmann::json m = metrics_of_run(ks::load_scene(case_path("column_oscillation")));
  INFO(m.dump());
  const double quarter_wave = 4.0 * 0.2 / std::sqrt(7.0 * 1e5 / 1000.0);  // H = 0.2 m, gamma K / rho0
  CHECK(m["reference"] == "column_oscillation");
  CHECK(m["oscillation_period_reference"].get<double>() == Approx(quarter_wave).epsilon(1e-12));
  CHECK(m["oscillation_period"].get<double>() == Approx(quarter_wave).epsilon(0.03));
  CHECK(m["oscillation_period_error"].get<double>() ==
        Approx(std::abs(m["oscillation_period"].get<double>() / quarter_wave - 1.0)).epsilon(1e-12));
}

TEST_CASE("the Martin & Moyce case compares its surge front at all 15 of their times", "[metrics]") {
  SingleThread one;
  // 1 cm cells (10 per column width) keep the test short; the case itself has 5 mm.
  const nlohmann::json m =
      metrics_of_run(ks::load_scene(case_path("martin_moyce"), {"domain.cell_size=0.01"}));
  INFO(m.dump());
  CHECK(m["surge_front_points"] == 15);
  // A front that did not move (Z = 1) would be off by 1.8 a RMS, one moving at Ritter's 2 sqrt(g H) by 1.1 a.
  CHECK(m["surge_front_error"].get<double>() < 0.5);
  // Half way, only the data points up to T = 1.63 have been reached.
  const nlohmann::json half =
      metrics_of_run(ks::load_scene(case_path("martin_moyce"), {"domain.cell_size=0.01", "end_time=0.12"}));
  CHECK(half["surge_front_points"] == 5);
}

TEST_CASE("the martin_moyce reference refuses a column that is not a by 2a against the wall", "[metrics]") {
  try {
    ks::load_scene(case_path("martin_moyce"), {"bodies[0].max=[0.1,0.3]"});
    FAIL("accepted");
  } catch (const ks::SceneError& error) {
    CHECK(error.path() == "reference");
  }
}

TEST_CASE("a run that blows up early has no late metrics and survived until the step before", "[metrics]") {
  SingleThread one;
  const nlohmann::json m = metrics_of_run(ks::load_scene(case_path("dam_break"), {"solver.dt=0.002"}));
  INFO(m.dump());
  CHECK(m["hydrostatic_error_late"].is_null());
  CHECK(m["checkerboard_index_late"].is_null());
  CHECK(m["late_samples"] == 0);
  CHECK(m["time_survived"].get<double>() == Approx(0.008));  // step 4 of 0.002 s; step 5 blew up
}

TEST_CASE("summary metrics: the energy budget error is series.csv's, and the probes change no metric",
          "[metrics]") {
  SingleThread one;
  TemporaryFolder with("kickscope-metrics-probes"), without("kickscope-metrics-bare");
  const std::vector<std::string> overrides = {"end_time=0.02", "output.frame_interval=0",
                                              "output.checkpoint_interval=0"};
  const ks::Scene scene = ks::load_scene(case_path("dam_break"), overrides);
  std::vector<std::string> bare = overrides;
  bare.push_back("probes.enabled=false");
  nlohmann::json probed =
      ks::run_case(scene, {.out_dir = with.path, .case_name = "dam", .threads = 1}).summary["metrics"];
  nlohmann::json unprobed = ks::run_case(ks::load_scene(case_path("dam_break"), bare),
                                         {.out_dir = without.path, .case_name = "dam", .threads = 1})
                                .summary["metrics"];

  const auto series = read_series(with.path / "series.csv");
  const double E0 = series.at("total_energy").front();
  double worst = 0.0;
  for (std::size_t k = 0; k < series.at("total_energy").size(); ++k)
    worst =
        std::max(worst, std::abs(series.at("total_energy")[k] + series.at("dissipated_energy")[k] - E0) / E0);
  CHECK(probed["energy_budget_error"].get<double>() == Approx(worst).epsilon(1e-9));
  CHECK(probed["energy_budget_error"].get<double>() > 0.0);
  CHECK(probed["peak_memory_bytes"].get<long long>() > 1'000'000);

  probed.erase("peak_memory_bytes");
  unprobed.erase("peak_memory_bytes");
  // The energy probe adds its own figure, the transfers' part of the residual, and changes no other.
  CHECK(probed["energy_residual_transfers"].get<double>() < 0.0);  // APIC's round trip dissipates
  CHECK_FALSE(unprobed.contains("energy_residual_transfers"));
  probed.erase("energy_residual_transfers");
  CHECK(probed == unprobed);
}
