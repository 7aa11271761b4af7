// The kick detector against labelled runs (short versions of the closing note's table): runs that must be
// flagged are flagged no later than the first step at which a particle leaves the box or E + D has
// grown by 10 % of E(0) above its lowest value so far; runs that must stay clean give no kick event.
#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "engine/scene/scene.h"
#include "probes/probe_set.h"
#include "replay/replay.h"
#include "run/run_case.h"
#include "support.h"

namespace {

using ks_test::case_path;
using nlohmann::json;

struct LabelledRun {
  json summary;
  std::vector<json> events;
  std::vector<json> kicks;
  std::optional<long> energy_grew_10_percent, left_the_box;
};

// One column of series.csv by name, as numbers.
std::vector<std::vector<double>> read_series(const std::filesystem::path& file,
                                             std::vector<std::string>& header) {
  std::ifstream in(file);
  std::string line, cell;
  std::getline(in, line);
  std::stringstream names(line);
  while (std::getline(names, cell, ',')) header.push_back(cell);
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    std::stringstream values(line);
    std::vector<double> row;
    for (std::size_t c = 0; c + 1 < header.size() && std::getline(values, cell, ','); ++c)
      row.push_back(std::stod(cell));
    rows.push_back(row);
  }
  return rows;
}

// Runs a labelled case; `inspect` sees its output folder before it is removed.
LabelledRun run_labelled(
    const std::string& case_name, const std::vector<std::string>& overrides, const std::string& label,
    const std::function<void(const std::filesystem::path&, const LabelledRun&)>& inspect = {}) {
  const std::filesystem::path out =
      std::filesystem::temp_directory_path() / ks_test::unique_name("kickscope-labelled-" + label);
  std::filesystem::remove_all(out);
  std::vector<std::string> all = overrides;
  all.push_back("output.frame_interval=0");
  const ks::Scene scene = ks::load_scene(case_path(case_name), all);
  LabelledRun run;
  run.summary = ks::run_case(scene, {.out_dir = out, .case_name = case_name, .threads = 1}).summary;
  std::ifstream events(out / "events.jsonl");
  for (std::string line; std::getline(events, line);) {
    run.events.push_back(json::parse(line));
    if (run.events.back()["level"] == "kick") run.kicks.push_back(run.events.back());
  }
  std::vector<std::string> header;
  const auto rows = read_series(out / "series.csv", header);
  auto column = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  };
  const std::size_t step = column("step"), total = column("total_energy"),
                    dissipated = column("dissipated_energy"), outside = column("integrity.outside_domain");
  const double initial = rows.front()[total];
  double lowest = 1e300;
  for (const auto& row : rows) {
    const double budget = row[total] + row[dissipated];
    lowest = std::min(lowest, budget);
    if (!run.energy_grew_10_percent && budget - lowest > 0.1 * std::abs(initial))
      run.energy_grew_10_percent = static_cast<long>(row[step]);
    if (!run.left_the_box && row[outside] > 0) run.left_the_box = static_cast<long>(row[step]);
  }
  if (inspect) inspect(out, run);
  std::filesystem::remove_all(out);
  return run;
}

void require_flagged_in_time(const LabelledRun& run) {
  REQUIRE_FALSE(run.kicks.empty());
  const long onset = run.kicks.front()["step"];
  INFO("first kick at step " << onset << ": " << run.kicks.front()["message"].get<std::string>());
  REQUIRE((run.energy_grew_10_percent || run.left_the_box));
  if (run.energy_grew_10_percent) CHECK(onset <= *run.energy_grew_10_percent);
  if (run.left_the_box) CHECK(onset <= *run.left_the_box);
  CHECK(run.summary["first_kick"]["step"] == onset);
  CHECK(run.summary["events"]["by_probe"]["kick_detector"] == run.kicks.size());
}

}  // namespace

TEST_CASE("flagged: a dam break whose fixed time step is 13 times the stable one", "[kick][labelled]") {
  const LabelledRun run = run_labelled("dam_break", {"solver.dt=0.002"}, "dt-2e-3");
  CHECK(run.summary["status"] == "blew-up");
  require_flagged_in_time(run);
}

TEST_CASE("flagged: a dam break with dt 4 times the stable one kicks after 1 s", "[kick][labelled]") {
  const LabelledRun run = run_labelled("dam_break", {"solver.dt=0.00062"}, "dt-6.2e-4");
  CHECK(run.summary["status"] == "blew-up");
  require_flagged_in_time(run);
  CHECK(run.kicks.front()["time"].get<double>() > 1.0);
}

TEST_CASE("flagged: observation 1, the old wave speed sqrt(K / rho) kicks a quiet, once deformed region",
          "[kick][labelled]") {
  // CFL 0.3 on sqrt(K / rho): 0.8 on the true tangent speed. The flow has nearly come to rest at 2.4 s
  // when the region at the foot of the left wall, sheared hard by the surge's impact, kicks.
  // The replay of the kick finds the step's CFL number on the true wave speed above 1 before the kick,
  // and the tangent wave speed switched on from the same checkpoint removes it.
  json traced, remedied;
  const LabelledRun run =
      run_labelled("dam_break", {"solver.wave_speed=initial_K", "solver.cfl=0.3", "end_time=3"}, "initial-K",
                   [&](const std::filesystem::path& out, const LabelledRun& labelled) {
                     ks::ReplayRequest request;
                     request.run_dir = out;
                     for (std::size_t k = 0; k < labelled.events.size(); ++k)
                       if (labelled.events[k]["level"] == "kick" && !request.event)
                         request.event = static_cast<int>(k);
                     REQUIRE(request.event);
                     traced = ks::replay(request);
                     request.overrides = {"solver.wave_speed=tangent"};
                     remedied = ks::replay(request);
                   });
  CHECK(run.summary["status"] == "blew-up");
  require_flagged_in_time(run);
  const json& kick = run.kicks.front();
  CHECK(kick["time"].get<double>() > 2.0);
  CHECK(kick["details"]["hallmark"] == true);
  CHECK(kick["details"]["history"]["quiet"] == true);
  CHECK(kick["details"]["history"]["earlier_peak_grad_v"].get<double>() > 100.0);
  CHECK(kick["where"]["particle_count"].get<int>() > 10);
  CHECK(traced["kick_reproduced"] == true);
  const json& cfl = traced["trace"]["first_of_each"]["cfl"];
  REQUIRE(cfl.is_object());
  CHECK(cfl["step"].get<long>() < kick["step"].get<long>());
  CHECK(remedied["first_kick"].is_null());
  CHECK(remedied["status"] == "completed");
  CHECK(remedied["trace"]["first_of_each"].empty());
}

TEST_CASE("flagged: kicks injected into still water, once fresh and once into a quiet, once deformed region",
          "[kick][labelled]") {
  ks_test::SingleThread one;
  const ks::Scene scene = ks::load_scene(case_path("still_water"));
  ks::Simulation<2> sim(scene);
  ks::ProbeSet<2> probes(scene, sim);
  sim.set_observer(&probes, probes.needs());
  // Four particles at mid depth, side by side.
  std::vector<std::size_t> chosen;
  for (std::size_t p = 0; p < sim.particles().size() && chosen.size() < 4; ++p) {
    const ks::Vec<2>& x = sim.particles().position[p];
    if (std::abs(x[1] - 0.2025) < 1e-9 && x[0] > 0.2 && x[0] < 0.25) chosen.push_back(p);
  }
  REQUIRE(chosen.size() == 4);
  std::vector<std::uint32_t> ids;
  for (const std::size_t p : chosen) ids.push_back(sim.particles().id[p]);
  auto push = [&](double dv) {
    ks::Particles<2>& particles = sim.mutable_particles();
    for (std::size_t p = 0; p < particles.size(); ++p)
      if (std::find(ids.begin(), ids.end(), particles.id[p]) != ids.end()) particles.velocity[p][0] += dv;
  };
  // The kicks among the events from `first` on (every event's message goes into a failure's report).
  auto kicks_since = [&](std::size_t first) {
    std::vector<ks::Event> kicks;
    for (std::size_t k = first; k < probes.log().size(); ++k) {
      UNSCOPED_INFO(probes.log().events()[k].message);
      if (probes.log().events()[k].level == "kick") kicks.push_back(probes.log().events()[k]);
    }
    return kicks;
  };
  for (int s = 0; s < 100; ++s) sim.step();
  REQUIRE(kicks_since(0).empty());

  // A hard push (2 m/s in one step; what the transfers leave of it, about 5000 g): flagged at once, the
  // pushed particles in the region.
  push(2.0);
  const std::size_t before_first = probes.log().size();
  sim.step();
  const auto first = kicks_since(before_first);
  REQUIRE(first.size() == 1);
  CHECK(first.front().step == 101);
  CHECK(first.front().details["primary_trigger"] == "acceleration_g");
  std::vector<std::uint32_t> flagged = first.front().where["particle_ids"];
  for (const std::uint32_t id : ids) CHECK(std::find(flagged.begin(), flagged.end(), id) != flagged.end());

  // Pushed on for 30 more steps (the same disturbance: no new kick), the four particles shear their
  // neighbourhood; two quiet windows later it is quiet and "deformed earlier". A push ten times below the
  // strong threshold and above the hallmark's is the hallmark.
  for (int s = 0; s < 30; ++s) {
    push(0.3);
    sim.step();
  }
  CHECK(kicks_since(before_first).size() == 1);
  for (int s = 0; s < 500; ++s) sim.step();
  push(0.1);
  const std::size_t before_second = probes.log().size();
  sim.step();
  const auto second = kicks_since(before_second);
  REQUIRE(second.size() == 1);
  CHECK(second.front().details["primary_trigger"] == "quiet_deformed_acceleration_g");
  CHECK(second.front().details["hallmark"] == true);
}

TEST_CASE("clean: still water, the column oscillation and the default dam break give no kick",
          "[kick][labelled]") {
  for (const auto& [name, overrides] : std::vector<std::pair<std::string, std::vector<std::string>>>{
           {"still_water", {"end_time=0.2"}}, {"column_oscillation", {}}, {"dam_break", {"end_time=2"}}}) {
    INFO(name);
    const LabelledRun run = run_labelled(name, overrides, "clean-" + name);
    CHECK(run.summary["status"] == "completed");
    CHECK(run.kicks.empty());
    CHECK(run.summary["first_kick"].is_null());
    CHECK_FALSE(run.energy_grew_10_percent);
  }
}

TEST_CASE("policy stop_at_kick ends the run at the first kick with status kicked", "[kick][policy]") {
  const LabelledRun run =
      run_labelled("dam_break", {"solver.dt=0.002", "probes.policy=stop_at_kick"}, "stop");
  CHECK(run.summary["status"] == "kicked");
  CHECK(run.summary["steps"] == run.kicks.front()["step"]);
  for (const json& e : run.events)
    for (const char* key : {"step", "time", "probe", "signal", "level", "severity", "value", "threshold",
                            "where", "details", "message"})
      CHECK(e.contains(key));
}

namespace {

// A 4-particle droplet dropped from 0.55 m onto a 0.4 m layer at rest, the kick detector made sensitive
// enough (10 g, any earlier deformation) that the landing's deceleration of the surface (12 g) passes it. The
// events of the kick detector, and the droplet's particle ids.
std::vector<ks::Event> droplet_landing(bool explain_impacts, std::vector<std::uint32_t>& droplet) {
  ks_test::SingleThread one;
  nlohmann::json document = json::parse(std::ifstream(case_path("still_water")));
  document["domain"]["size"] = {0.4, 1.2};
  document["bodies"].push_back(
      {{"material", "water"}, {"min", {0.19, 0.95}}, {"max", {0.2, 0.96}}, {"particles_per_cell", 2}});
  const ks::Scene scene =
      ks::parse_scene(document,
                      {"materials.water.K=15000", "end_time=0.42", "output.frame_interval=0",
                       "probes.kick.acceleration_g=10", "probes.kick.deformed_grad_v=1e-9",
                       std::string("probes.kick.explain_impacts=") + (explain_impacts ? "true" : "false")},
                      "droplet");
  ks::Simulation<2> sim(scene);
  droplet.clear();
  for (std::size_t p = 0; p < sim.particles().size(); ++p)
    if (sim.particles().position[p][1] > 0.9) droplet.push_back(sim.particles().id[p]);
  ks::ProbeSet<2> probes(scene, sim);
  sim.set_observer(&probes, probes.needs());
  while (!sim.reached_end_time()) sim.step();
  std::vector<ks::Event> events;
  for (const ks::Event& e : probes.log().events()) {
    UNSCOPED_INFO(e.message);
    if (e.probe == "kick_detector") events.push_back(e);
  }
  return events;
}

}  // namespace

TEST_CASE("a droplet landing on water at rest is an impact, named with its arriving particle, not a kick",
          "[kick][labelled]") {
  std::vector<std::uint32_t> droplet;
  const std::vector<ks::Event> explained = droplet_landing(true, droplet);
  REQUIRE(droplet.size() == 4);
  REQUIRE_FALSE(explained.empty());
  for (const ks::Event& e : explained) {
    CHECK(e.signal == "impact");
    CHECK(e.level == "warning");
    CHECK(e.details["hallmark"] == false);
    const std::uint32_t arriving = e.details["impact"]["arriving_particle_id"];
    CHECK(std::find(droplet.begin(), droplet.end(), arriving) != droplet.end());
    // Free fall from 0.55 m above the surface: about sqrt(2 g 0.55) = 3.3 m/s on arrival.
    CHECK(e.details["impact"]["closing_speed"].get<double>() == Approx(3.3).epsilon(0.2));
  }
  // The same landing without the explanation: the surface's deceleration is a kick at the same step.
  const std::vector<ks::Event> raw = droplet_landing(false, droplet);
  REQUIRE_FALSE(raw.empty());
  CHECK(raw.front().level == "kick");
  CHECK(raw.front().step == explained.front().step);
}

TEST_CASE(
    "at 15 MPa a step four times the stable one is still a kick: the stiff-water arrest does not explain it",
    "[kick][labelled]") {
  // The stable step at 15 MPa (power law, c = 324 m/s) is about 6.1e-6 s; four times it is unstable. Its
  // first event comes before the energy rises (an acceleration over 1000 g, no energy from nowhere yet),
  // so the impact rule is asked, with u c / h in it: nothing arrives fast enough (u >= a h / c) to
  // explain it, and it stays a kick, the first of the run, before J crosses zero and the run blows up.
  const LabelledRun run = run_labelled(
      "dam_break", {"materials.water.K=15e6", "solver.dt=2.45e-5", "end_time=0.03"}, "stiff-dt4");
  CHECK(run.summary["status"] == "blew-up");
  REQUIRE_FALSE(run.kicks.empty());
  const json& first = run.kicks.front();
  CHECK(first["details"]["primary_trigger"] == "acceleration_g");
  CHECK(first["step"].get<long>() < run.summary["steps"].get<long>());
  for (const json& e : run.events) CHECK(e["signal"] != "impact");
}
