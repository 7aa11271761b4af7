// Determinism (docs/architecture.md, "Determinism"): the same scene gives bit-identical states at every
// step, whatever the OpenMP thread count and from one run to the next. Compared step by step through the
// state hash, so that a difference is caught where it starts, not only if it survives to the end.
#include <omp.h>
#include <xxhash.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "engine/scene/scene.h"
#include "engine/simulation/simulation.h"
#include "engine/state/state_hash.h"
#include "simulation_support.h"
#include "support.h"

namespace {

using ks_test::case_path;
using ks_test::granted_team_size;
using ks_test::hash_trajectory;
using ks_test::ThreadCount;

// The first step at which two trajectories differ (a missing step counts as a difference); -1 if none.
long first_difference(const std::vector<std::uint64_t>& a, const std::vector<std::uint64_t>& b) {
  for (std::size_t step = 0; step < std::max(a.size(), b.size()); ++step) {
    if (step >= a.size() || step >= b.size() || a[step] != b[step]) return static_cast<long>(step);
  }
  return -1;
}

void require_identical(const std::string& what, const std::vector<std::uint64_t>& a,
                       const std::vector<std::uint64_t>& b) {
  INFO(what << ": " << a.size() - 1 << " and " << b.size() - 1
            << " steps (left: the first step that differs)");
  CHECK(first_difference(a, b) == -1);
}

// 1 300 particles (three hash blocks, the last one short) with distinct values in every array.
ks::Particles<2> hash_test_particles() {
  ks::Particles<2> particles;
  for (int p = 0; p < 1300; ++p) {
    particles.position.emplace_back(0.001 * p, 0.002 * p + 0.5);
    particles.velocity.emplace_back(std::sin(p), std::cos(p));
    particles.mass.push_back(1.0 + 1e-3 * p);
    particles.reference_volume.push_back(2.0 + 1e-4 * p);
    particles.J.push_back(1.0 - 1e-5 * p);
    particles.id.push_back(static_cast<std::uint32_t>(p));
  }
  return particles;
}

std::uint64_t hash_on(int threads, const ks::Particles<2>& particles, const ks::Clock& clock) {
  ThreadCount team(threads);
  REQUIRE(granted_team_size() == threads);
  return ks::hash_state(particles, clock);
}

struct Variant {
  std::string name;
  std::vector<std::string> overrides;  // --set assignments on top of cases/dam_break.json
};

}  // namespace

TEST_CASE("the state hash sees every byte of every array and the clock, whatever the team", "[determinism]") {
  const ks::Particles<2> particles = hash_test_particles();
  const ks::Clock clock{0.25, 1234, 1e-4};
  const std::uint64_t reference = hash_on(1, particles, clock);
  CHECK(hash_on(2, particles, clock) == reference);
  // The definition itself (blocks of 512 particles, then the digests and the clock) is pinned: recorded
  // runs and checkpoints are checked against it.
  CHECK(ks::hash_hex(reference) == "97df927d62d5a92f");
  const auto changed = [&](auto&& change) {
    ks::Particles<2> copy = particles;
    ks::Clock clock_copy = clock;
    change(copy, clock_copy);
    return hash_on(2, copy, clock_copy) != reference;
  };
  using P = ks::Particles<2>&;
  using C = ks::Clock&;
  // One value in each array, in each block (first, last and the short last one) and the clock's fields.
  CHECK(changed([](P p, C) { p.position[0].x() += 1e-9; }));
  CHECK(changed([](P p, C) { p.velocity[511].y() += 1e-9; }));
  CHECK(changed([](P p, C) { p.mass[512] += 1e-9; }));
  CHECK(changed([](P p, C) { p.reference_volume[1023] += 1e-9; }));
  CHECK(changed([](P p, C) { p.J[1299] += 1e-9; }));
  CHECK(changed([](P p, C) { p.id[1024] += 1; }));
  CHECK(changed([](P p, C) { std::swap(p.mass[0], p.mass[1299]); }));  // the order counts
  CHECK(changed([](P, C c) { c.time += 1e-12; }));
  CHECK(changed([](P, C c) { c.step += 1; }));
  CHECK(changed([](P, C c) { c.last_dt *= 2.0; }));
  // An array the scene did not need is not there; once allocated, it counts.
  CHECK(changed([](P p, C) { p.affine.assign(p.size(), ks::Mat<2>::Zero()); }));
}

TEST_CASE("every xxHash3 loop the CPU can run is the library's on every length and alignment",
          "[determinism]") {
  // The state hash's blocks go through an AVX-512 or AVX2 loop where the CPU has one (state/xxh3_avx512.cpp,
  // state/xxh3_avx2.cpp); the recorded hashes are the library's. Lengths across xxHash3's short, medium
  // and long paths and its stripe and block boundaries (64 and 1024 bytes), starts off every alignment.
  std::vector<unsigned char> bytes(20000);
  std::uint64_t state = 0x9e3779b97f4a7c15ull;
  for (unsigned char& b : bytes) {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    b = static_cast<unsigned char>(state >> 56);
  }
  const std::vector<ks::Xxh3Loop> loops = ks::xxh3_loops();
  CHECK(std::string(loops.back().name) == "library");
  for (const ks::Xxh3Loop& loop : loops) {
    std::size_t mismatches = 0;
    for (std::size_t offset = 0; offset < 8; ++offset)
      for (std::size_t length = 0; length + offset <= bytes.size(); length += (length < 2100 ? 1 : 997)) {
        const std::uint64_t expected = XXH3_64bits(bytes.data() + offset, length);
        mismatches += loop.function(bytes.data() + offset, length) != expected;
        if (&loop == &loops.front()) mismatches += ks::hash_bytes(bytes.data() + offset, length) != expected;
      }
    INFO(loop.name);
    CHECK(mismatches == 0);
  }
}

TEST_CASE("the dam break is bit-identical at every step on 1 and 2 threads, and from run to run",
          "[determinism]") {
  // 0.3 s: the column has slumped and its front runs along the floor, so particles cross cells, the arrays
  // have been re-sorted some 190 times and the threads' tiles see changing particle sets.
  const ks::Scene scene = ks::load_scene(case_path("dam_break"), {"end_time=0.3", "output.frame_interval=0"});
  const std::vector<std::uint64_t> one_thread = hash_trajectory(scene, 1);
  const std::vector<std::uint64_t> two_threads = hash_trajectory(scene, 2);
  REQUIRE(one_thread.size() > 1000);  // the run went somewhere (some 1,900 steps)
  require_identical("1 thread against 2 threads", one_thread, two_threads);
  // Scheduling changes from run to run on the same team size; the result must not.
  require_identical("2 threads, run again", two_threads, hash_trajectory(scene, 2));
}

TEST_CASE("every solver variant is bit-identical at every step on 1 and 2 threads", "[determinism]") {
  // Each variant runs its own stage code: FLIP's subtraction, XPIC's extra G2P/P2G passes, MUSL's remap,
  // USF's early strain update of a full F, the cell-J (and its diffusion), packing and nodal-pressure passes,
  // the GIMP stencil, MLS-MPM's force and velocity gradient. 0.1 s, about 500 steps, is past the first
  // re-sorts and into the collapse.
  const Variant variant = GENERATE(values<Variant>({
      {"flip", {"solver.transfer=flip"}},
      {"xpic(2)", {"solver.transfer=xpic", "solver.xpic_order=2"}},
      {"musl", {"solver.scheme=musl"}},
      {"usf with F", {"solver.scheme=usf", "solver.deformation=F"}},
      {"cell_J", {"solver.stabilization=cell_J"}},
      {"cell_J with the packing correction",
       {"solver.stabilization=cell_J", "solver.packing_correction=0.5"}},
      {"cell_J with the packing correction filling gaps",
       {"solver.stabilization=cell_J", "solver.packing_correction=0.5", "solver.packing_fill_gaps=true"}},
      {"the investigation's fix: as above with the cell-to-cell J diffusion",
       {"solver.stabilization=cell_J", "solver.packing_correction=0.5", "solver.packing_fill_gaps=true",
        "solver.cell_J_diffusion=0.25"}},
      {"pressure_smoothing", {"solver.stabilization=pressure_smoothing"}},
      {"gimp", {"solver.kernel=gimp"}},
      {"MLS-MPM", {"solver.force=mls"}},
      {"MLS-MPM with bspline3, musl and F",
       {"solver.force=mls", "solver.kernel=bspline3", "solver.scheme=musl", "solver.deformation=F"}},
      {"MLS-MPM with usf", {"solver.force=mls", "solver.scheme=usf"}},
  }));
  std::vector<std::string> overrides{"end_time=0.1", "output.frame_interval=0"};
  overrides.insert(overrides.end(), variant.overrides.begin(), variant.overrides.end());
  const ks::Scene scene = ks::load_scene(case_path("dam_break"), overrides);
  const std::vector<std::uint64_t> one_thread = hash_trajectory(scene, 1);
  REQUIRE(one_thread.size() > 400);  // no early blow-up cut the comparison short
  require_identical(variant.name + ", 1 thread against 2 threads", one_thread, hash_trajectory(scene, 2));
}

TEST_CASE("the state hash the measures stage digests on its way is that of a pass of its own",
          "[determinism]") {
  // Every scheme ends its step with the measures stage: whatever runs before it, the digests it takes are
  // those of the particles the step leaves, on the steps asked for; the other steps hash on their own.
  const Variant variant = GENERATE(values<Variant>({
      {"the default", {}},
      {"flip", {"solver.transfer=flip"}},
      {"musl", {"solver.scheme=musl"}},
      {"usf with F", {"solver.scheme=usf", "solver.deformation=F"}},
      {"the investigation's fix",
       {"solver.stabilization=cell_J", "solver.packing_correction=0.5", "solver.packing_fill_gaps=true",
        "solver.cell_J_diffusion=0.25"}},
      {"the implicit integrator", {"solver.integrator=implicit_pressure"}},
  }));
  const int threads = GENERATE(1, 2);
  const std::int64_t every = GENERATE(1, 3);
  std::vector<std::string> overrides{"end_time=0.05", "output.frame_interval=0"};
  overrides.insert(overrides.end(), variant.overrides.begin(), variant.overrides.end());
  const ks::Scene scene = ks::load_scene(case_path("dam_break"), overrides);
  ThreadCount team(threads);
  ks::Simulation<2> sim(scene);
  sim.digest_state_every(every);
  int steps = 0, mismatches = 0;
  while (!sim.reached_end_time() && steps < 400) {
    sim.step();
    ++steps;
    mismatches += sim.state_hash() != ks::hash_state(sim.particles(), sim.clock());
  }
  INFO(variant.name << ", " << threads << " thread(s), digests every " << every << " steps, " << steps
                    << " steps");
  CHECK(steps >= 10);
  CHECK(mismatches == 0);
  // A state put back from elsewhere is hashed from its particles, not from the digests of the last step.
  const ks::Particles<2> earlier = sim.particles();
  const ks::Clock clock = sim.clock();
  sim.step();
  sim.restore(earlier, clock, sim.dissipated_energy(), sim.resorts());
  CHECK(sim.state_hash() == ks::hash_state(earlier, clock));
}
