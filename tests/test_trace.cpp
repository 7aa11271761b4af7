// The replay's deep diagnostics (replay/trace.h): what the trace records agrees with independent sums over
// the traced particles, the nodal force split adds up and puts the walls' reaction where the walls are,
// and tracing changes no bit of the trajectory; the stage-hash comparison (replay/stage_hashes.h).
#include <H5Cpp.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <map>

#include "engine/scene/scene.h"
#include "replay/stage_hashes.h"
#include "replay/trace.h"
#include "run/run_case.h"
#include "support.h"

namespace fs = std::filesystem;

namespace {

struct TracedRun {
  ks::Trace trace;
  std::string hash;
};

TracedRun traced_dam_break(const ks::TraceRegion& region, const std::vector<std::string>& extra = {}) {
  const fs::path out = fs::temp_directory_path() / ks_test::unique_name("kickscope-trace");
  fs::remove_all(out);
  std::vector<std::string> overrides = {"end_time=0.05", "output.frame_interval=0",
                                        "output.checkpoint_interval=0"};
  overrides.insert(overrides.end(), extra.begin(), extra.end());
  const ks::Scene scene = ks::load_scene(ks_test::case_path("dam_break"), overrides);
  ks::TraceRecorder<2> tracer(region, 3, 40, 45);
  ks::RunOptions options{.out_dir = out, .case_name = "dam", .threads = 1};
  const nlohmann::json summary =
      ks::run_scene<2>(scene, options, {&tracer, ks::TraceRecorder<2>::needs()}).summary;
  fs::remove_all(out);
  return {tracer.trace(), summary["state_hash"]};
}

double norm2(const std::vector<double>& v, std::size_t at) {
  return std::hypot(v[at], v[at + 1]);
}

}  // namespace

TEST_CASE("a trace agrees with sums over its particles, and its force split adds up", "[trace]") {
  ks_test::SingleThread one;
  // Inside the column, away from the walls: nodes x 67..84, y 7..24; the particles in that box.
  const TracedRun run = traced_dam_break({{0.7, 0.1}, {0.8, 0.2}, {}});
  const ks::Trace& trace = run.trace;
  REQUIRE(trace.steps == std::vector<std::int64_t>{40, 41, 42, 43, 44, 45});
  const std::size_t P = trace.particle_ids.size(), N = trace.node_indices.size() / 2, S = trace.steps.size();
  CHECK(P >= 34 * 33);  // 2 x 2 particles a cell in the 17 x 17-cell box (they have fallen a little)
  CHECK(N == 18 * 18);
  for (const ks::TraceStage& stage : trace.particles)
    for (const ks::TraceField& field : stage.fields) CHECK(field.values.size() == S * P * field.components);

  const ks::TraceStage& p2g = trace.particles[0];
  const std::vector<double>& weights = p2g.field("weights").values;
  const std::vector<double>& base = p2g.field("base_node").values;
  const std::vector<double>& mass = p2g.field("mass").values;
  const std::vector<double>& J = p2g.field("J").values;
  const std::vector<double>& pressure = p2g.field("pressure").values;
  for (std::size_t k = 0; k < S * P; ++k) {
    double sum = 0.0;
    for (int j = 0; j < 9; ++j) sum += weights[k * 9 + j];
    CHECK(sum == Approx(1.0).epsilon(1e-12));  // a partition of unity
    // Power law P = K (J^-gamma - 1).
    CHECK(pressure[k] == Approx(15000.0 * (std::pow(J[k], -7.0) - 1.0)).epsilon(1e-9).margin(1e-9));
  }

  // The grid's mass at nodes two cells inside the box, whose every contributor was traced, rebuilt from
  // the recorded weights; and gravity's share of the force is that mass times g.
  const ks::TraceStage& nodes = trace.nodes[0];
  std::map<std::pair<int, int>, std::size_t> node_at;
  for (std::size_t n = 0; n < N; ++n) node_at[{trace.node_indices[2 * n], trace.node_indices[2 * n + 1]}] = n;
  for (std::size_t s = 0; s < S; ++s) {
    std::vector<double> rebuilt(N, 0.0);
    for (std::size_t p = 0; p < P; ++p) {
      const std::size_t k = s * P + p;
      for (int j = 0; j < 9; ++j) {
        const auto node =
            node_at.find({static_cast<int>(base[2 * k]) + j % 3, static_cast<int>(base[2 * k + 1]) + j / 3});
        if (node != node_at.end()) rebuilt[node->second] += weights[k * 9 + j] * mass[k];
      }
    }
    int checked = 0;
    for (std::size_t n = 0; n < N; ++n) {
      const int i = trace.node_indices[2 * n], j = trace.node_indices[2 * n + 1];
      if (i < 69 || i > 82 || j < 9 || j > 22) continue;
      const std::size_t k = s * N + n;
      const double m = nodes.field("mass").values[k];
      CHECK(rebuilt[n] == Approx(m).epsilon(1e-12));
      CHECK(nodes.field("force_gravity").values[2 * k + 1] == Approx(-9.81 * m).epsilon(1e-12));
      // No wall near: the split is the whole force (what is left is rounding of terms of the size of
      // the weight).
      CHECK(norm2(nodes.field("force_boundary").values, 2 * k) <= 1e-10 * 9.81 * m);
      CHECK(nodes.field("force_viscous").values.size() == 2 * S * N);
      ++checked;
    }
    CHECK(checked == 14 * 14);
  }
}

TEST_CASE("at the floor the trace's boundary force is the walls' upward reaction", "[trace]") {
  ks_test::SingleThread one;
  const TracedRun run = traced_dam_break({{0.7, 0.0}, {0.8, 0.03}, {}});
  const ks::Trace& trace = run.trace;
  const std::size_t N = trace.node_indices.size() / 2, S = trace.steps.size();
  const ks::TraceStage& nodes = trace.nodes[0];
  int floor_nodes = 0;
  for (std::size_t s = 0; s < S; ++s)
    for (std::size_t n = 0; n < N; ++n) {
      const int i = trace.node_indices[2 * n], j = trace.node_indices[2 * n + 1];
      if (j != 0 || i < 72 || i > 78) continue;
      const std::size_t k = s * N + n;
      const double boundary_y = nodes.field("force_boundary").values[2 * k + 1];
      const double gravity_y = nodes.field("force_gravity").values[2 * k + 1];
      CHECK(boundary_y > 0.1 * std::abs(gravity_y));  // the floor pushes up
      ++floor_nodes;
    }
  CHECK(floor_nodes == 7 * static_cast<int>(S));
}

TEST_CASE("tracing changes no bit of the run", "[trace]") {
  ks_test::SingleThread one;
  const fs::path out = fs::temp_directory_path() / ks_test::unique_name("kickscope-untraced");
  const ks::Scene scene =
      ks::load_scene(ks_test::case_path("dam_break"),
                     {"end_time=0.05", "output.frame_interval=0", "output.checkpoint_interval=0"});
  const nlohmann::json plain =
      ks::run_case(scene, {.out_dir = out, .case_name = "dam", .threads = 1}).summary;
  fs::remove_all(out);
  CHECK(traced_dam_break({{0.7, 0.1}, {0.8, 0.2}, {}}).hash == plain["state_hash"]);
  // The same with a scheme that has stages in another order.
  const ks::Scene usf = ks::load_scene(
      ks_test::case_path("dam_break"),
      {"end_time=0.05", "output.frame_interval=0", "output.checkpoint_interval=0", "solver.scheme=usf"});
  const nlohmann::json plain_usf =
      ks::run_case(usf, {.out_dir = out, .case_name = "dam", .threads = 1}).summary;
  fs::remove_all(out);
  CHECK(traced_dam_break({{0.7, 0.1}, {0.8, 0.2}, {}}, {"solver.scheme=usf"}).hash ==
        plain_usf["state_hash"]);
}

TEST_CASE("two stage-hash records are told apart at the first stage that differs", "[trace]") {
  ks::StageHashes a, b;
  a.particles[5] = b.particles[5] = {1, 2, 3, 4};
  a.grid[5] = b.grid[5] = {5, 6, 7, 8};
  a.particles[6] = b.particles[6] = {9, 9, 9, 9};
  a.grid[6] = {1, 1, 1, 1};
  b.grid[6] = {1, 2, 1, 1};  // the grid after the update differs
  CHECK_FALSE(ks::first_divergence(a, a));
  const auto divergence = ks::first_divergence(a, b);
  REQUIRE(divergence);
  CHECK(divergence->step == 6);
  CHECK(divergence->stage == ks::StepPoint::after_grid_update);
  CHECK_FALSE(divergence->in_particles);
  b.grid[6] = a.grid[6];
  b.particles[6][3] = 0;
  CHECK(ks::first_divergence(a, b)->stage == ks::StepPoint::end_of_step);
  CHECK(ks::first_divergence(a, b)->in_particles);
}
