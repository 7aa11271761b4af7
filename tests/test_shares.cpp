// The parallel work split: Shares hands out every item exactly once whatever the team's size and takes
// from a partner as the cores' distance says, the cross-core round trip is measured, the bins' sort and
// partition stay right as the particles move between builds (and their node passes visit each touched node
// once), the coloured tiles reach each node in colour order with no barrier between colours, the team
// barrier holds, the partition follows the threads' pace, the walls' fold and mirror of several fields
// in one pass give the bits of one field at a time, by the bins' line owners the bits of the whole range,
// a one-thread region is no region, and gather_all reorders several arrays in one region.
#include <omp.h>

#include <algorithm>
#include <atomic>
#include <catch2/catch.hpp>
#include <chrono>
#include <cmath>
#include <numeric>
#include <random>
#include <thread>
#include <tuple>
#include <vector>

#include "engine/boundary/symmetry_planes.h"
#include "engine/executor/cross_core.h"
#include "engine/executor/gather.h"
#include "engine/executor/parallel_region.h"
#include "engine/executor/particle_bins.h"
#include "engine/executor/share_pace.h"
#include "engine/executor/shares.h"
#include "engine/executor/team_barrier.h"

namespace {

// Sets the thread count for a test and restores it.
class Threads {
 public:
  explicit Threads(int threads) : previous_(omp_get_max_threads()) { omp_set_num_threads(threads); }
  ~Threads() { omp_set_num_threads(previous_); }
  Threads(const Threads&) = delete;
  Threads& operator=(const Threads&) = delete;

 private:
  int previous_;
};

// How many times a team of `team` threads hands out each of the items the bounds cover.
std::vector<int> times_handed_out(const std::vector<std::ptrdiff_t>& bounds, int team, std::ptrdiff_t grain) {
  ks::Shares shares(bounds);
  std::vector<std::atomic<int>> times(bounds.back());
#pragma omp parallel num_threads(team)
  shares.run(grain, [&](std::ptrdiff_t begin, std::ptrdiff_t end) {
    for (std::ptrdiff_t i = begin; i < end; ++i) times[i].fetch_add(1);
  });
  return {times.begin(), times.end()};
}

ks::Grid<2> domain() {
  return ks::Grid<2>(0.01, ks::IVec<2>(40, 60));
}

std::vector<ks::Vec<2>> random_positions(std::mt19937_64& rng, int count, const ks::Vec<2>& lo,
                                         const ks::Vec<2>& hi) {
  std::vector<ks::Vec<2>> positions(count);
  for (ks::Vec<2>& x : positions)
    for (int d = 0; d < 2; ++d) x[d] = std::uniform_real_distribution<double>(lo[d], hi[d])(rng);
  return positions;
}

int tile_of(const ks::Vec<2>& x, const ks::Grid<2>& grid) {
  const int tiles_x = (grid.cells[0] + 3) / 4;
  int tile = 0, stride = 1;
  for (int d = 0; d < 2; ++d) {
    const int cell = std::clamp(static_cast<int>(std::floor(x[d] / grid.h)), 0, grid.cells[d] - 1);
    tile += cell / 4 * stride;
    stride *= tiles_x;
  }
  return tile;
}

// The nodes a particle at x touches with every kernel: those of its cell c, c - 1 .. c + 2 on each axis.
std::vector<int> stencil_nodes(const ks::Vec<2>& x, const ks::Grid<2>& grid) {
  const ks::IVec<2> cell = (x / grid.h).array().floor().cast<int>().matrix();
  std::vector<int> nodes;
  for (int b = -1; b <= 2; ++b)
    for (int a = -1; a <= 2; ++a) nodes.push_back(grid.index(cell + ks::IVec<2>(a, b)));
  return nodes;
}

// The bins after a build, against a stable sort by tile and the partition's promises.
void check_bins(const ks::ParticleBins<2>& bins, const std::vector<ks::Vec<2>>& positions,
                const ks::Grid<2>& grid, int threads) {
  const std::size_t n = positions.size();
  std::vector<std::uint32_t> expected(n);
  std::iota(expected.begin(), expected.end(), 0u);
  std::stable_sort(expected.begin(), expected.end(), [&](std::uint32_t a, std::uint32_t b) {
    return tile_of(positions[a], grid) < tile_of(positions[b], grid);
  });
  CHECK(bins.order() == expected);

  // Shares: one per thread, from 0 to n, each starting where a tile starts, within a tile of the shares'
  // fractions of the particles (which follow the threads' pace in the last scatters).
  const auto bounds = bins.particle_bounds();
  REQUIRE(bounds.size() == static_cast<std::size_t>(threads) + 1);
  CHECK(bounds.front() == 0);
  CHECK(bounds.back() == static_cast<std::ptrdiff_t>(n));
  const std::vector<double>& fractions = bins.share_fractions();
  REQUIRE(fractions.size() == static_cast<std::size_t>(threads));
  CHECK(std::accumulate(fractions.begin(), fractions.end(), 0.0) == Approx(1.0));
  double before = 0.0;
  for (int k = 1; k < threads; ++k) {
    INFO("share " << k);
    CHECK(bounds[k] >= bounds[k - 1]);
    // Share k starts at the first tile that starts at or after the shares before it's part.
    before += fractions[k - 1];
    const std::ptrdiff_t b = bounds[k], target = std::llround(static_cast<double>(n) * before);
    CHECK(b >= target);
    if (b > 0 && b < static_cast<std::ptrdiff_t>(n))
      CHECK(tile_of(positions[expected[b]], grid) != tile_of(positions[expected[b - 1]], grid));
    if (b > target)
      CHECK(tile_of(positions[expected[target]], grid) == tile_of(positions[expected[b - 1]], grid));
  }

  // Every particle once through the coloured tiles, every touched node once through the node pass.
  std::vector<std::atomic<int>> particle_visits(n);
  bins.for_each_tile_colored([&](const std::uint32_t* particles, std::ptrdiff_t count) {
    for (std::ptrdiff_t k = 0; k < count; ++k) particle_visits[particles[k]].fetch_add(1);
  });
  for (std::size_t p = 0; p < n; ++p) CHECK(particle_visits[p].load() == 1);
  std::vector<std::atomic<int>> node_visits(grid.node_count());
  bins.for_each_active_node(grid, [&](int i) { node_visits[i].fetch_add(1); });
  for (const ks::Vec<2>& x : positions)  // every node a particle touches visited, once
    for (const int i : stencil_nodes(x, grid)) CHECK(node_visits[i].load() == 1);
  for (std::size_t i = 0; i < grid.node_count(); ++i) CHECK(node_visits[i].load() <= 1);

  // The team's own-share node pass (inside a region, no help) visits the same nodes, once each, also when
  // the team is smaller than the partition.
  for (const int team : {threads, 1}) {
    INFO("team of " << team);
    std::vector<std::atomic<int>> own_visits(grid.node_count());
#pragma omp parallel num_threads(team)
    bins.for_each_own_active_node(grid, [&](int i) { own_visits[i].fetch_add(1); });
    for (std::size_t i = 0; i < grid.node_count(); ++i) CHECK(own_visits[i].load() == node_visits[i].load());
  }
}

// Items 0..199 in two shares, thread 1 held back until thread 0 is done: which thread worked each item.
std::vector<int> worked_by_with_thread_1_late(std::ptrdiff_t grain) {
  ks::Shares shares({0, 100, 200});
  std::vector<int> worked_by(200, -1);
  std::atomic<bool> first_done{false};
  int team = 0;
#pragma omp parallel num_threads(2)
  {
    const int thread = omp_get_thread_num();
#pragma omp single
    team = omp_get_num_threads();
    if (thread == 1)
      while (!first_done.load()) {
      }
    shares.run(grain, [&](std::ptrdiff_t begin, std::ptrdiff_t end) {
      for (std::ptrdiff_t i = begin; i < end; ++i) worked_by[i] = thread;
    });
    if (thread == 0) first_done.store(true);
  }
  REQUIRE(team == 2);
  return worked_by;
}

}  // namespace

TEST_CASE("Shares hands out every item exactly once, whatever the team and the grain", "[shares]") {
  const std::vector<std::vector<std::ptrdiff_t>> plans = {{0, 1000},    {0, 500, 1000},  {0, 10, 990, 1000},
                                                          {0, 0, 1000}, {0, 1000, 1000}, {0, 0, 0}};
  for (const auto& bounds : plans)
    for (int team = 1; team <= 4; ++team)
      for (const std::ptrdiff_t grain : {1, 7, 128, 5000}) {
        INFO("shares " << bounds.size() - 1 << " up to " << bounds.back() << ", team " << team << ", grain "
                       << grain);
        const std::vector<int> times = times_handed_out(bounds, team, grain);
        CHECK(std::all_of(times.begin(), times.end(), [](int t) { return t == 1; }));
      }
}

TEST_CASE("A thread done with its share takes all a partner left when the cores are near, half when far",
          "[shares]") {
  const bool verdict = ks::cross_core_is_cheap.load();
  for (const bool near : {true, false}) {
    INFO((near ? "near" : "far") << " cores");
    ks::cross_core_is_cheap.store(near);
    const std::vector<int> worked_by = worked_by_with_thread_1_late(10);
    const int taken_up_to = near ? 200 : 150;  // far: share 1's first half, the rest left to its owner
    for (int i = 0; i < 200; ++i) {
      INFO("item " << i);
      CHECK(worked_by[i] == (i < taken_up_to ? 0 : 1));
    }
  }
  ks::cross_core_is_cheap.store(verdict);
}

TEST_CASE("The cross-core round trip is measured between the two threads, and given up on a late partner",
          "[shares]") {
  // How long is the machine's to say (~70-550 ns here; milliseconds while another process holds the
  // cores), but two threads took part.
  CHECK(ks::team_round_trip_ns(200, 1.0) > 0.0);
  // No time to wait: given up at the first serve (no line returns within a nanosecond), and the partner
  // is let go instead of waiting for a serve that never comes.
  CHECK(std::isinf(ks::team_round_trip_ns(200, 0.0)));
  // Inside a parallel region the team is of one (no nested parallelism): nothing to measure, and the
  // verdict stays as it was.
  double nested = -1.0;
  const bool verdict = ks::cross_core_is_cheap.load();
  for (const bool cheap : {true, false}) {
    ks::cross_core_is_cheap.store(cheap);
#pragma omp parallel num_threads(2)
#pragma omp single
    nested = ks::refresh_cross_core_verdict();
    CHECK(nested == 0.0);
    CHECK(ks::cross_core_is_cheap.load() == cheap);  // a team of one has no say
  }
  ks::cross_core_is_cheap.store(verdict);
}

TEST_CASE("Shares::of takes the bounds that cover the items and equal shares otherwise", "[shares]") {
  const Threads two(2);
  const std::vector<std::ptrdiff_t> bounds = {0, 30, 100};
  const ks::Shares taken = ks::Shares::of(100, bounds);
  CHECK(taken.count() == 2);
  CHECK(taken.bound(1) == 30);
  const ks::Shares even = ks::Shares::of(120, bounds);  // bounds for another count
  CHECK(even.count() == 2);
  CHECK(even.bound(1) == 60);
  CHECK(ks::Shares::of(100, {}).bound(1) == 50);
}

TEST_CASE("The bins sort by tile and split the work right as the particles move between builds", "[shares]") {
  const ks::Grid<2> grid = domain();
  std::mt19937_64 rng(42);
  for (const int threads : {1, 2, 3}) {
    INFO(threads << " threads");
    const Threads team(threads);
    ks::ParticleBins<2> bins(grid);
    // Low in the box, then high (the tiles counted last time are all empty now), then spread over all
    // of it, then low again: the tile offsets outside each build's range must still be right.
    const std::vector<std::pair<ks::Vec<2>, ks::Vec<2>>> regions = {{{0.0, 0.0}, {0.4, 0.1}},
                                                                    {{0.1, 0.45}, {0.3, 0.6}},
                                                                    {{0.0, 0.0}, {0.4, 0.6}},
                                                                    {{0.0, 0.0}, {0.2, 0.05}}};
    for (const auto& [lo, hi] : regions) {
      INFO("particles in (" << lo.transpose() << ") .. (" << hi.transpose() << ")");
      const std::vector<ks::Vec<2>> positions = random_positions(rng, 3000, lo, hi);
      bins.build(positions, grid);
      check_bins(bins, positions, grid, threads);
    }
  }
}

TEST_CASE("The coloured tiles reach every node colour by colour and one at a time, with a thread held back",
          "[shares]") {
  const ks::Grid<2> grid = domain();
  const int tiles_x = (grid.cells[0] + 3) / 4;
  std::mt19937_64 rng(5);
  // Filled everywhere, so the shares border along whole rows of tiles; twice, so the second call's
  // progress counts follow the first's.
  const std::vector<ks::Vec<2>> positions = random_positions(rng, 4000, {0.0, 0.0}, {0.4, 0.6});
  for (const int threads : {2, 3}) {
    INFO(threads << " threads");
    const Threads team(threads);
    ks::ParticleBins<2> bins(grid);
    bins.build(positions, grid);
    for (int call = 0; call < 2; ++call) {
      INFO("call " << call);
      // Per node: the last tile that reached it and how many tiles are reaching it now.
      std::vector<std::atomic<int>> last_tile(grid.node_count()), reaching(grid.node_count());
      for (auto& tile : last_tile) tile.store(-1);
      std::atomic<int> out_of_order{0}, at_once{0}, tiles_done{0};
      const auto color_of = [&](int tile) { return (tile % tiles_x & 1) | (tile / tiles_x & 1) << 1; };
      bins.for_each_tile_colored([&](const std::uint32_t* particles, std::ptrdiff_t count) {
        const int tile = tile_of(positions[particles[0]], grid);
        std::vector<int> nodes;
        for (std::ptrdiff_t k = 0; k < count; ++k)
          for (const int i : stencil_nodes(positions[particles[k]], grid)) nodes.push_back(i);
        std::sort(nodes.begin(), nodes.end());
        nodes.erase(std::unique(nodes.begin(), nodes.end()), nodes.end());
        for (const int i : nodes) {
          if (reaching[i].fetch_add(1) != 0) at_once.fetch_add(1);
          const int before = last_tile[i].exchange(tile);
          if (before >= 0 && color_of(before) >= color_of(tile)) out_of_order.fetch_add(1);
        }
        // Thread 1 at a fraction of its partner's speed: with no waits, the partner would run ahead into
        // the next colour's tiles at the shares' border.
        if (omp_get_thread_num() == 1) std::this_thread::sleep_for(std::chrono::microseconds(300));
        for (const int i : nodes) reaching[i].fetch_sub(1);
        tiles_done.fetch_add(1);
      });
      CHECK(tiles_done.load() > 100);
      CHECK(out_of_order.load() == 0);
      CHECK(at_once.load() == 0);
    }
  }
}

TEST_CASE("The team barrier holds every thread until all have arrived, round after round", "[shares]") {
  for (const int team : {2, 3}) {
    INFO("team of " << team);
    const Threads threads(team);
    for (const int region_team : {team, team + 1}) {  // one more than planned for: libgomp's barrier
      INFO("region of " << region_team);
      ks::TeamBarrier barrier;
      std::vector<std::atomic<int>> round_of(region_team);
      std::atomic<int> early{0}, members{0};
#pragma omp parallel num_threads(region_team)
      {
        const int thread = omp_get_thread_num();
        members.fetch_add(1);
        for (int round = 1; round <= 50; ++round) {
          // The last thread late each round: a barrier that let the others through would show.
          if (thread == region_team - 1) std::this_thread::sleep_for(std::chrono::microseconds(100));
          round_of[thread].store(round);
          barrier.wait();
          for (int other = 0; other < region_team; ++other)
            if (round_of[other].load() != round) early.fetch_add(1);
          barrier.wait();
        }
      }
      REQUIRE(members.load() == region_team);
      CHECK(early.load() == 0);
    }
  }
}

TEST_CASE("The shares' parts of the particles move a tenth of the way to the threads' speeds", "[shares]") {
  const auto pace = [](std::vector<double> seconds_per_1000) {
    std::vector<ks::ThreadPace> threads;
    for (const double seconds : seconds_per_1000) threads.push_back({seconds, 1000});
    return threads;
  };
  // Equal speeds keep the split.
  CHECK(ks::next_share_fractions({0.5, 0.5}, pace({1e-3, 1e-3})) == std::vector<double>{0.5, 0.5});
  // Thread 1 at half the speed: even times need 2/3 and 1/3; one step goes a tenth of the way.
  std::vector<double> fractions = ks::next_share_fractions({0.5, 0.5}, pace({1e-3, 2e-3}));
  CHECK(fractions[0] == Approx(0.5 + 0.1 * (2.0 / 3.0 - 0.5)));
  CHECK(fractions[1] == Approx(0.5 - 0.1 * (2.0 / 3.0 - 0.5)));
  for (int step = 0; step < 200; ++step) fractions = ks::next_share_fractions(fractions, pace({1e-3, 2e-3}));
  CHECK(fractions[0] == Approx(2.0 / 3.0));
  // A thread that measured nothing (it took no part) leaves the split as it was.
  CHECK(ks::next_share_fractions({0.6, 0.4}, {{1e-3, 1000}, {0.0, 0}}) == std::vector<double>{0.6, 0.4});
  // However slow a thread looks, its share stays above a quarter of an equal one; three shares sum to 1.
  for (int step = 0; step < 200; ++step) fractions = ks::next_share_fractions(fractions, pace({1e-3, 1.0}));
  CHECK(fractions[1] == Approx(0.25 / 2));
  CHECK(fractions[0] + fractions[1] == Approx(1.0));
  const std::vector<double> three = ks::next_share_fractions({0.2, 0.3, 0.5}, pace({1e-3, 3e-3, 2e-3}));
  CHECK(std::accumulate(three.begin(), three.end(), 0.0) == Approx(1.0));
  CHECK(three[0] > 0.2);  // the fastest gains
}

TEST_CASE("Folding and mirroring several fields in one pass gives the bits of one field at a time",
          "[shares]") {
  const Threads two(2);
  ks::Grid<2> grid = domain();
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> value(-1.0, 1.0);
  for (std::size_t i = 0; i < grid.node_count(); ++i) {
    grid.mass[i] = value(rng) + 1.0;
    grid.momentum[i] = ks::Vec<2>(value(rng), value(rng));
    grid.force[i] = ks::Vec<2>(value(rng), value(rng));
  }
  ks::Grid<2> one_by_one = grid;
  ks::fold_into_domain(grid, grid.all_nodes(), grid.mass, grid.momentum, grid.force);
  ks::fold_into_domain(one_by_one, one_by_one.mass);
  ks::fold_into_domain(one_by_one, one_by_one.momentum);
  ks::fold_into_domain(one_by_one, one_by_one.force);
  CHECK(grid.mass == one_by_one.mass);
  CHECK(grid.momentum == one_by_one.momentum);
  CHECK(grid.force == one_by_one.force);

  ks::mirror_into_ghosts(grid, grid.all_nodes(), grid.momentum, grid.force);
  ks::mirror_into_ghosts(one_by_one, one_by_one.momentum);
  ks::mirror_into_ghosts(one_by_one, one_by_one.force);
  CHECK(grid.momentum == one_by_one.momentum);
  CHECK(grid.force == one_by_one.force);
}

TEST_CASE(
    "Folding and mirroring by the bins' line owners gives the bits of the whole range where particles read",
    "[shares]") {
  const ks::Grid<2> empty = domain();
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> value(-1.0, 1.0);
  for (const int threads : {2, 3}) {
    INFO(threads << " threads");
    const Threads team(threads);
    ks::ParticleBins<2> bins(empty);
    // Near every wall and corner, and a few far from all of them (lines whose walls hold nothing).
    std::vector<ks::Vec<2>> positions = random_positions(rng, 600, {0.0, 0.0}, {0.4, 0.03});
    for (const auto& [lo, hi] : std::vector<std::pair<ks::Vec<2>, ks::Vec<2>>>{{{0.0, 0.2}, {0.02, 0.3}},
                                                                               {{0.38, 0.1}, {0.4, 0.6}},
                                                                               {{0.1, 0.58}, {0.2, 0.6}},
                                                                               {{0.15, 0.35}, {0.25, 0.45}}})
      for (const ks::Vec<2>& x : random_positions(rng, 300, lo, hi)) positions.push_back(x);
    bins.build(positions, empty);
    // What the particles deposit: values on the nodes their stencils (cells c - 1 .. c + 2) reach.
    ks::Grid<2> by_owner = empty;
    std::vector<int> read_nodes;
    for (const ks::Vec<2>& x : positions)
      for (const int i : stencil_nodes(x, empty)) read_nodes.push_back(i);
    for (const int i : read_nodes) {
      by_owner.mass[i] = value(rng) + 1.0;
      by_owner.momentum[i] = ks::Vec<2>(value(rng), value(rng));
      by_owner.velocity[i] = ks::Vec<2>(value(rng), value(rng));
    }
    // A velocity next to the left wall on a row no particle reaches: its line is not the bins'.
    const int far_twin = empty.index(ks::IVec<2>(1, 40)), far_ghost = empty.index(ks::IVec<2>(-1, 40));
    by_owner.velocity[far_twin] = ks::Vec<2>(0.5, 0.5);
    ks::Grid<2> whole = by_owner;
    ks::fold_into_domain(by_owner, bins, by_owner.mass, by_owner.momentum);
    ks::fold_into_domain(whole, bins.active_range(), whole.mass, whole.momentum);
    ks::mirror_into_ghosts(by_owner, bins, by_owner.velocity);
    ks::mirror_into_ghosts(whole, bins.active_range(), whole.velocity);
    // The fold never writes ghosts, so every physical node is compared; the mirror where particles read.
    for (std::size_t i = 0; i < empty.node_count(); ++i) {
      if (!empty.is_physical(empty.node_of(static_cast<int>(i)))) continue;
      CHECK(by_owner.mass[i] == whole.mass[i]);
      CHECK(by_owner.momentum[i] == whole.momentum[i]);
    }
    for (const int i : read_nodes) CHECK(by_owner.velocity[i] == whole.velocity[i]);
    // Lines whose wall nodes no particle touched are left alone.
    CHECK(whole.velocity[far_ghost] == ks::Vec<2>(-0.5, 0.5));
    CHECK(by_owner.velocity[far_ghost] == ks::Vec<2>::Zero());
  }
}

TEST_CASE("A parallel region of one thread runs on the calling thread; a wider one and a nested one are opened",
          "[shares]") {
  constexpr int n = 1000;
  // f's view of its team, and the items its worksharing loop reached (each must be reached once).
  auto run = [](int& level, int& team, std::vector<int>& reached) {
    reached.assign(n, 0);
    ks::parallel_region([&] {
#pragma omp single
      level = omp_get_level(), team = omp_get_num_threads();  // a region of one counts as a level
#pragma omp for schedule(static)
      for (int k = 0; k < n; ++k) ++reached[k];
    });
  };
  int level = -1, team = 0;
  std::vector<int> reached;
  {
    const Threads one(1);
    run(level, team, reached);
    CHECK(level == 0);  // no region: libgomp's end-of-region wake-up is not paid
    CHECK(team == 1);
    CHECK(std::count(reached.begin(), reached.end(), 1) == n);
  }
  {
    const Threads two(2);
    run(level, team, reached);
    CHECK(level == 1);
    CHECK(team == 2);
    CHECK(std::count(reached.begin(), reached.end(), 1) == n);
  }
  {
    const Threads one(1);
    // Inside an active region of two a region of one is still opened, so the loop's items are the inner
    // team's and each outer thread reaches all of them.
    std::vector<int> outer_reached(2 * n, 0);
    std::atomic<int> inner_teams_of_one = 0;
#pragma omp parallel num_threads(2)
    {
      const int outer = omp_get_thread_num();
      ks::parallel_region([&] {
        inner_teams_of_one += omp_get_num_threads() == 1;
#pragma omp for schedule(static)
        for (int k = 0; k < n; ++k) ++outer_reached[outer * n + k];
      });
    }
    CHECK(inner_teams_of_one == 2);
    CHECK(std::count(outer_reached.begin(), outer_reached.end(), 1) == 2 * n);
  }
}

TEST_CASE("gather_all reorders arrays of several types in one region, and leaves an empty one empty",
          "[shares]") {
  constexpr std::size_t n = 3001;
  std::vector<std::uint32_t> source(n);
  std::iota(source.begin(), source.end(), 0u);
  std::shuffle(source.begin(), source.end(), std::mt19937(7));
  for (const int threads : {1, 2}) {
    const Threads team(threads);
    std::vector<ks::Vec<2>> vectors(n);
    std::vector<float> floats(n), none;
    std::vector<int> ints(n);
    for (std::size_t k = 0; k < n; ++k)
      vectors[k] = ks::Vec<2>(k, -double(k)), floats[k] = 0.5f * k, ints[k] = static_cast<int>(k);
    std::tuple<std::vector<ks::Vec<2>>, std::vector<float>, std::vector<float>, std::vector<int>> scratch;
    ks::gather_all(source, scratch, vectors, floats, none, ints);
    CHECK(none.empty());
    bool all = true;
    for (std::size_t k = 0; k < n; ++k)
      all &= vectors[k] == ks::Vec<2>(source[k], -double(source[k])) && floats[k] == 0.5f * source[k] &&
             ints[k] == static_cast<int>(source[k]);
    CHECK(all);
  }
}
