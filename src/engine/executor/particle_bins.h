#pragma once
// Particles binned by tiles of 4^d cells, for a deterministic parallel P2G: tiles are coloured by the
// parity of their coordinates, and tiles of one colour are two tiles apart, so no two of them touch a
// common node (a particle in cell c touches nodes c-1..c+2 with every kernel). A node gets its
// contributions colour by colour, at most one tile's of each, and each tile's particles in array order, so
// in the same order whatever the thread count: bit-identical results without atomics (docs/architecture.md,
// "Determinism"). The bins also give the node tiles touched this step, so the grid is cleared and updated
// only there, and the step's partition of the work among the threads: share k is a run of particle tiles
// holding a part of the particles in proportion to thread k's measured speed (engine/executor/share_pace.h),
// with their positions in the array (the arrays are in tile order) and the node tiles about them. Every pass
// of the step splits by it, so a thread finds its particles and nodes in its own core's cache from pass to
// pass (engine/executor/shares.h). In the passes over particles a thread slowed by the host for a moment gets
// help; the scatter's tiles and the scatter region's node passes have none (their order is kept by progress
// counts and team barriers), and the partition's next split evens the threads' times out instead.
#include <omp.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "engine/core/fast_floor.h"
#include "engine/executor/parallel_region.h"
#include "engine/executor/share_pace.h"
#include "engine/executor/shares.h"
#include "engine/executor/spin_wait.h"
#include "engine/executor/team_barrier.h"
#include "engine/state/grid.h"

namespace ks {

template <int Dim>
class ParticleBins {
 public:
  static constexpr int tile_cells = 4;
  static constexpr int colors = 1 << Dim;

  explicit ParticleBins(const Grid<Dim>& grid) : cells_(grid.cells), active_range_(grid.all_nodes()) {
    particle_tile_count_ = 1;
    node_tile_count_ = 1;
    for (int d = 0; d < Dim; ++d) {
      particle_tiles_[d] = (grid.cells[d] + tile_cells - 1) / tile_cells;
      // Node tile s holds physical nodes 4s-4..4s-1 (so ghosts -2, -1 are in tile 0); particle tile t
      // touches node tiles t..t+2.
      node_tiles_[d] = particle_tiles_[d] + 2;
      particle_tile_count_ *= particle_tiles_[d];
      node_tile_count_ *= node_tiles_[d];
    }
    tile_begin_.assign(particle_tile_count_ + 1, 0);
    counted_tiles_ = {0, particle_tile_count_ - 1};  // before the first build, every entry is to be set
    node_tile_marked_.assign(node_tile_count_, 0);
    node_tile_owner_.assign(node_tile_count_, -1);
    partition();
  }

  // Counting sort of the particles by tile, stable (array order within a tile), so the order does not
  // depend on how the threads split the work: each sorts a contiguous share, offsets go tile by tile.
  void build(const std::vector<Vec<Dim>>& position, const Grid<Dim>& grid) {
    const std::size_t n = position.size();
    tile_of_.resize(n);
    order_.resize(n);
    const double inv_h = 1.0 / grid.h;
    TeamBarrier barrier;
    parallel_region([&] {
      const int threads = omp_get_num_threads(), thread = omp_get_thread_num();
      // The counts are all zero between builds (each share clears what it used); a new team size starts
      // them afresh.
      if (thread == 0 && share_counts_.size() != static_cast<std::size_t>(threads) * particle_tile_count_) {
        share_counts_.assign(static_cast<std::size_t>(threads) * particle_tile_count_, 0u);
        share_tile_range_.resize(threads);
      }
      barrier.wait();
      std::uint32_t* counts = share_counts_.data() + static_cast<std::size_t>(thread) * particle_tile_count_;
      // The last step's share of the particles, which this thread's core holds; a share per thread, in
      // array order, as the stable sort needs.
      const bool same_split = particle_bounds_.size() == static_cast<std::size_t>(threads) + 1 &&
                              particle_bounds_.back() == static_cast<std::ptrdiff_t>(n);
      const std::size_t first = same_split ? particle_bounds_[thread] : n * thread / threads;
      const std::size_t last = same_split ? particle_bounds_[thread + 1] : n * (thread + 1) / threads;
      // Counted by runs of one tile: the arrays are in tile order since the last re-sort, and a run's
      // count kept in a register spares a chain of increments through memory, one per particle.
      // The tiles particles are in span a small part of the domain's: the prefix sums run over that range.
      std::uint32_t run_tile = 0, run = 0;
      std::uint32_t lowest = std::numeric_limits<std::uint32_t>::max(), highest = 0;
      for (std::size_t p = first; p < last; ++p) {
        int tile = 0, stride = 1;
        for (int d = 0; d < Dim; ++d) {
          const int cell = std::clamp(fast_floor(position[p][d] * inv_h), 0, grid.cells[d] - 1);
          tile += (cell / tile_cells) * stride;
          stride *= particle_tiles_[d];
        }
        tile_of_[p] = static_cast<std::uint32_t>(tile);
        if (tile_of_[p] != run_tile) {
          counts[run_tile] += run;
          run_tile = tile_of_[p];
          run = 0;
          lowest = std::min(lowest, run_tile), highest = std::max(highest, run_tile);
        }
        ++run;
      }
      counts[run_tile] += run;
      if (first < last) lowest = std::min(lowest, tile_of_[first]), highest = std::max(highest, run_tile);
      share_tile_range_[thread] = {lowest, highest};
      barrier.wait();
      if (thread == 0) {
        // Tiles below the range start at slot 0 and those above at n; of the entries outside it, only
        // those inside the last build's range can hold anything else.
        std::uint32_t lo = std::numeric_limits<std::uint32_t>::max(), hi = 0;
        for (const auto& [share_lo, share_hi] : share_tile_range_)
          lo = std::min(lo, share_lo), hi = std::max(hi, share_hi);
        if (lo > hi) lo = hi = 0;  // no particles
        for (int t = counted_tiles_[0]; t < static_cast<int>(lo); ++t) tile_begin_[t] = 0;
        for (int t = hi + 1; t <= counted_tiles_[1]; ++t) tile_begin_[t] = static_cast<std::uint32_t>(n);
        counted_tiles_ = {static_cast<int>(lo), static_cast<int>(hi)};
        std::uint32_t next = 0;
        for (int t = lo; t <= static_cast<int>(hi); ++t) {
          tile_begin_[t] = next;
          for (int share = 0; share < threads; ++share) {
            std::uint32_t& count = share_counts_[static_cast<std::size_t>(share) * particle_tile_count_ + t];
            const std::uint32_t share_count = count;
            count = next;  // becomes this share's first slot in tile t
            next += share_count;
          }
        }
        tile_begin_[particle_tile_count_] = next;
      }
      barrier.wait();
      const int lo = counted_tiles_[0], hi = counted_tiles_[1];
      // The same by runs: the next free slot of the run's tile stays in a register.
      run_tile = 0;
      std::uint32_t slot = counts[0];
      for (std::size_t p = first; p < last; ++p) {
        if (tile_of_[p] != run_tile) {
          counts[run_tile] = slot;
          run_tile = tile_of_[p];
          slot = counts[run_tile];
        }
        order_[slot++] = static_cast<std::uint32_t>(p);
      }
      std::fill(counts + lo, counts + hi + 1, 0u);
    });
    collect_tiles();
  }

  // After the particle arrays were permuted into bin order, the bins list particles 0..n-1.
  void reset_order_to_identity() {
    for (std::size_t k = 0; k < order_.size(); ++k) order_[k] = static_cast<std::uint32_t>(k);
  }
  const std::vector<std::uint32_t>& order() const {
    return order_;
  }
  // The bounding box of the nodes touched this step (fold and mirror need go no further).
  const NodeRange<Dim>& active_range() const {
    return active_range_;
  }
  // Where each thread's share of the particle array begins, one more entry than threads (the last is the
  // particle count; all zero before the first build, which Shares::of takes for equal shares).
  std::span<const std::ptrdiff_t> particle_bounds() const {
    return particle_bounds_;
  }
  // The part of the particles each share holds (before the rounding to whole tiles).
  const std::vector<double>& share_fractions() const {
    return share_fractions_;
  }
  // The share that owns the node tile of physical node `node` (ghosts included) this step, -1 when no
  // particle touched that tile.
  int node_owner(const IVec<Dim>& node) const {
    int index = 0, stride = 1;
    for (int d = 0; d < Dim; ++d) {
      index += (node[d] + tile_cells) / tile_cells * stride;  // node tile s holds nodes 4s-4..4s-1
      stride *= node_tiles_[d];
    }
    return node_tile_owner_[index];
  }
  std::size_t particle_bytes() const {
    return (tile_of_.capacity() + order_.capacity()) * sizeof(std::uint32_t);
  }

  // Calls f(particles, count) with the particle indices of every tile, colour by colour, in parallel (a
  // tile per call: the caller's particle loop is its own, and inlined), in a region of its own.
  template <class F>
  void for_each_tile_colored(F&& f) const {
    const std::uint32_t pass = begin_colored_pass();
    parallel_region([&] { tiles_colored_by_team(pass, f); });
  }

  // The same in two parts, for a pass that shares its region with others: begin_colored_pass() before
  // the region (serial), then tiles_colored_by_team(pass, f) by every thread of the region; it ends
  // without a barrier.
  // A thread takes its share's tiles of each colour, those at the share's edge first (the tiles next to
  // another share's), and moves on to the next colour without waiting for the team: only an edge tile
  // waits, until every other share is done with its edge tiles of the colour before. A node two shares
  // touch thus still gets its colours in order, and a thread a little behind its partner in one colour
  // costs it nothing. The shares are far apart, so threads do not write to the same cache lines.
  // Each thread's time on the tiles and their particles go to its pace (engine/executor/share_pace.h):
  // the scatter is the step's largest pass, and the next partition follows the threads' speed in it.
  std::uint32_t begin_colored_pass() const {
    const int shares = static_cast<int>(color_bounds_[0].size()) - 1;
    if (edge_progress_.size() != static_cast<std::size_t>(shares)) {
      edge_progress_ = std::vector<ProgressCount>(shares);
      edge_epoch_ = 0;
    }
    // Share s's count after its edge tiles of colour c in this pass: pass + c + 1.
    const std::uint32_t pass = edge_epoch_;
    edge_epoch_ += colors;
    return pass;
  }
  template <class F>
  void tiles_colored_by_team(std::uint32_t pass, F&& f) const {
    using WallClock = std::chrono::steady_clock;
    WallClock::duration working{};
    std::int64_t particles = 0;
    const int shares = static_cast<int>(color_bounds_[0].size()) - 1;
    const int thread = omp_get_thread_num(), team = omp_get_num_threads();
    const auto run_tiles = [&](const std::vector<int>& tiles, std::ptrdiff_t begin, std::ptrdiff_t end) {
      for (std::ptrdiff_t i = begin; i < end; ++i) {
        const int t = tiles[i];
        const std::ptrdiff_t count = tile_begin_[t + 1] - tile_begin_[t];
        f(order_.data() + tile_begin_[t], count);
        particles += count;
      }
    };
    for (int color = 0; color < colors; ++color) {
      const std::vector<int>& tiles = tiles_by_color_[color];
      for (int s = thread; s < shares; s += team) {
        if (color > 0)
          for (int other = 0; other < shares; ++other)
            if (other != s) wait_for_count(edge_progress_[other], pass + color);
        const WallClock::time_point start = WallClock::now();
        run_tiles(tiles, color_bounds_[color][s], color_edge_end_[color][s]);
        publish_count(edge_progress_[s], pass + color + 1);
        run_tiles(tiles, color_edge_end_[color][s], color_bounds_[color][s + 1]);
        working += WallClock::now() - start;
      }
    }
    if (static_cast<std::size_t>(thread) < pace_.size()) {
      pace_[thread].seconds += std::chrono::duration<double>(working).count();
      pace_[thread].particles += particles;
    }
  }

  // Calls f(linear node index) for every node of the node tiles touched this step, in parallel.
  template <class F>
  void for_each_active_node(const Grid<Dim>& grid, F&& f) const {
    for_each_active_tile([&](std::ptrdiff_t i) { for_tile_nodes(grid, i, f); });
  }

  // The same from inside a parallel region, by every thread of its team: each visits the node tiles of the
  // shares it owns and takes none of its partners', so the team needs no shared state and no barrier
  // (work for a region that does something else too).
  template <class F>
  void for_each_own_active_node(const Grid<Dim>& grid, F&& f) const {
    const int shares = static_cast<int>(node_bounds_.size()) - 1, team = omp_get_num_threads();
    for (int s = omp_get_thread_num(); s < shares; s += team)
      for (std::ptrdiff_t i = node_bounds_[s]; i < node_bounds_[s + 1]; ++i) for_tile_nodes(grid, i, f);
  }

  // How many node tiles particles touched this step.
  std::size_t active_node_tile_count() const { return active_node_tiles_.size(); }
  // Calls f(k, lo, hi) for every node tile touched this step, in parallel as for_each_active_node: k is the
  // tile's place among them in increasing tile order (the same for any thread count), [lo, hi) its nodes,
  // ghosts included, clipped to the grid's.
  template <class F>
  void for_each_active_node_tile(const Grid<Dim>& grid, F&& f) const {
    for_each_active_tile([&](std::ptrdiff_t i) {
      IVec<Dim> lo, hi;
      tile_nodes(grid, i, lo, hi);
      f(i, lo, hi);
    });
  }

 private:
  // Calls g(i) for every active node tile i, in a parallel region of its own. A node costs a few
  // nanoseconds: each thread claims its whole share at once (a thread that has not started when its
  // partner is done loses it to the partner).
  template <class G>
  void for_each_active_tile(G&& g) const {
    Shares shares(node_bounds_);
    parallel_region([&] {
      shares.run(active_node_tiles_.size(), [&](std::ptrdiff_t begin, std::ptrdiff_t end) {
        for (std::ptrdiff_t i = begin; i < end; ++i) g(i);
      });
    });
  }
  // The node range [lo, hi) of active node tile i, clipped to the grid (ghosts included).
  void tile_nodes(const Grid<Dim>& grid, std::ptrdiff_t i, IVec<Dim>& lo, IVec<Dim>& hi) const {
    int rest = active_node_tiles_[i];
    for (int d = 0; d < Dim; ++d) {
      const int tile = rest % node_tiles_[d];
      rest /= node_tiles_[d];
      lo[d] = std::max(tile * tile_cells - tile_cells, -Grid<Dim>::ghost_layers);
      hi[d] = std::min(tile * tile_cells, grid.cells[d] + Grid<Dim>::ghost_layers + 1);
    }
  }
  template <class F>
  void for_tile_nodes(const Grid<Dim>& grid, std::ptrdiff_t i, F& f) const {
    IVec<Dim> lo, hi;
    tile_nodes(grid, i, lo, hi);
    if constexpr (Dim == 2) {
      for (int y = lo[1]; y < hi[1]; ++y) {
        const int row = grid.index(IVec<2>(lo[0], y));
        for (int x = 0; x < hi[0] - lo[0]; ++x) f(row + x);
      }
    } else {
      for (int z = lo[2]; z < hi[2]; ++z)
        for (int y = lo[1]; y < hi[1]; ++y) {
          const int row = grid.index(IVec<3>(lo[0], y, z));
          for (int x = 0; x < hi[0] - lo[0]; ++x) f(row + x);
        }
    }
  }

  void collect_tiles() {
    for (auto& list : tiles_by_color_) list.clear();
    for (const int t : active_node_tiles_) node_tile_owner_[t] = -1;
    active_node_tiles_.clear();
    marked_node_tiles_ = {node_tile_count_, -1};
    for (int t = counted_tiles_[0]; t <= counted_tiles_[1]; ++t) {
      if (tile_begin_[t] == tile_begin_[t + 1]) continue;
      IVec<Dim> tile;
      int rest = t, color = 0;
      for (int d = 0; d < Dim; ++d) {
        tile[d] = rest % particle_tiles_[d];
        rest /= particle_tiles_[d];
        color |= (tile[d] & 1) << d;
      }
      tiles_by_color_[color].push_back(t);
      // A particle in tile t touches nodes 4t-1..4t+5: node tiles t..t+2.
      mark_node_tiles(tile);
    }
    IVec<Dim> lo = node_tiles_, hi = IVec<Dim>::Constant(-1);
    for (int t = marked_node_tiles_[0]; t <= marked_node_tiles_[1]; ++t)
      if (node_tile_marked_[t]) {
        active_node_tiles_.push_back(t);
        node_tile_marked_[t] = 0;
        int rest = t;
        for (int d = 0; d < Dim; ++d) {
          lo[d] = std::min(lo[d], rest % node_tiles_[d]);
          hi[d] = std::max(hi[d], rest % node_tiles_[d]);
          rest /= node_tiles_[d];
        }
      }
    for (int d = 0; d < Dim; ++d) {
      active_range_.lo[d] = std::max(lo[d] * tile_cells - tile_cells, -Grid<Dim>::ghost_layers);
      active_range_.hi[d] = std::min(hi[d] * tile_cells - 1, cells_[d] + Grid<Dim>::ghost_layers);
    }
    partition();
  }

  // Share k: the particle tiles from the first whose particles start at or after the shares before k's
  // fractions of them (equal ones at first or for a new team size, then following the threads' pace since
  // the last partition); the colours' tiles and the node tiles split where those tiles begin (a node tile
  // goes with the particle tile at its centre: node tile s holds the nodes of particle tile s - 1).
  void partition() {
    const int threads = omp_get_max_threads();
    if (pace_.size() == static_cast<std::size_t>(threads) && share_fractions_.size() == pace_.size())
      share_fractions_ = next_share_fractions(share_fractions_, pace_);
    else
      share_fractions_.assign(threads, 1.0 / threads);
    pace_.assign(threads, ThreadPace{});
    const std::uint64_t n = tile_begin_.back();
    std::vector<int> first_tile(threads + 1);
    particle_bounds_.resize(threads + 1);
    double before = 0.0;  // the fraction of the particles in the shares before k
    for (int k = 0; k <= threads; ++k) {
      const auto first_particle = static_cast<std::uint64_t>(std::llround(n * before));
      first_tile[k] = k == threads
                          ? particle_tile_count_
                          : static_cast<int>(
                                std::lower_bound(tile_begin_.begin(), tile_begin_.end() - 1, first_particle) -
                                tile_begin_.begin());
      particle_bounds_[k] = tile_begin_[first_tile[k]];
      if (k < threads) before += share_fractions_[k];
    }
    for (int color = 0; color < colors; ++color) {
      std::vector<int>& tiles = tiles_by_color_[color];
      color_bounds_[color].resize(threads + 1);
      for (int k = 0; k <= threads; ++k)
        color_bounds_[color][k] = std::lower_bound(tiles.begin(), tiles.end(), first_tile[k]) - tiles.begin();
      // Each share's edge tiles to the front of its run of the colour's tiles.
      color_edge_end_[color].resize(threads);
      for (int k = 0; k < threads; ++k) {
        const auto run_begin = tiles.begin() + color_bounds_[color][k];
        const auto edge_end =
            std::stable_partition(run_begin, tiles.begin() + color_bounds_[color][k + 1],
                                  [&](int t) { return at_share_edge(t, first_tile[k], first_tile[k + 1]); });
        color_edge_end_[color][k] = edge_end - tiles.begin();
      }
    }
    node_bounds_.resize(threads + 1);
    for (int k = 0; k <= threads; ++k) {
      if (k == 0 || k == threads) {  // the ghost layers' tiles before the first particle tile go to share 0
        node_bounds_[k] = k == 0 ? 0 : static_cast<std::ptrdiff_t>(active_node_tiles_.size());
        continue;
      }
      IVec<Dim> start;  // the coordinates of share k's first particle tile
      for (int d = 0, rest = first_tile[k]; d < Dim; ++d) {
        start[d] = rest % particle_tiles_[d];
        rest /= particle_tiles_[d];
      }
      // Node tiles in index order are in the lexicographic order of their coordinates, highest axis first.
      const auto before_start = [&](int node_tile) {
        IVec<Dim> centre;
        for (int d = 0, rest = node_tile; d < Dim; ++d) {
          centre[d] = rest % node_tiles_[d] - 1;
          rest /= node_tiles_[d];
        }
        for (int d = Dim - 1; d >= 0; --d)
          if (centre[d] != start[d]) return centre[d] < start[d];
        return false;
      };
      node_bounds_[k] =
          std::partition_point(active_node_tiles_.begin(), active_node_tiles_.end(), before_start) -
          active_node_tiles_.begin();
    }
    for (int k = 0; k < threads; ++k)
      for (std::ptrdiff_t i = node_bounds_[k]; i < node_bounds_[k + 1]; ++i)
        node_tile_owner_[active_node_tiles_[i]] = static_cast<std::int16_t>(k);
  }

  // Whether particle tile t of the share of tiles [first, end) touches a node that a tile with particles
  // of another share touches: one of its neighbours (tiles one apart on every axis) is such a tile.
  bool at_share_edge(int t, int first, int end) const {
    // A neighbour's index differs from t's by at most `reach`, so a tile that far inside has none outside.
    int reach = 0, stride = 1;
    for (int d = 0; d < Dim; ++d) {
      reach += stride;
      stride *= particle_tiles_[d];
    }
    if (t - first >= reach && end - 1 - t >= reach) return false;
    IVec<Dim> tile;
    for (int d = 0, rest = t; d < Dim; ++d) {
      tile[d] = rest % particle_tiles_[d];
      rest /= particle_tiles_[d];
    }
    constexpr int neighbours = Dim == 2 ? 9 : 27;
    for (int k = 0; k < neighbours; ++k) {
      int rest = k, index = 0;
      bool inside = true;
      stride = 1;
      for (int d = 0; d < Dim; ++d) {
        const int coordinate = tile[d] + rest % 3 - 1;
        rest /= 3;
        inside = inside && coordinate >= 0 && coordinate < particle_tiles_[d];
        index += coordinate * stride;
        stride *= particle_tiles_[d];
      }
      if (inside && (index < first || index >= end) && tile_begin_[index] != tile_begin_[index + 1])
        return true;
    }
    return false;
  }

  void mark_node_tiles(const IVec<Dim>& tile) {
    constexpr int neighbours = Dim == 2 ? 9 : 27;
    for (int k = 0; k < neighbours; ++k) {
      int rest = k, index = 0, stride = 1;
      for (int d = 0; d < Dim; ++d) {
        index += (tile[d] + rest % 3) * stride;
        rest /= 3;
        stride *= node_tiles_[d];
      }
      node_tile_marked_[index] = 1;
      marked_node_tiles_[0] = std::min(marked_node_tiles_[0], index);
      marked_node_tiles_[1] = std::max(marked_node_tiles_[1], index);
    }
  }

  IVec<Dim> cells_, particle_tiles_, node_tiles_;
  NodeRange<Dim> active_range_;
  int particle_tile_count_ = 0, node_tile_count_ = 0;
  std::vector<std::uint32_t> tile_of_, order_, tile_begin_, share_counts_;
  std::array<std::vector<int>, colors> tiles_by_color_;
  std::vector<std::array<std::uint32_t, 2>> share_tile_range_;  // per share: its lowest and highest tile
  std::array<int, 2> counted_tiles_{0, 0};       // the tiles the last build counted (all others are empty)
  std::array<int, 2> marked_node_tiles_{0, -1};  // the lowest and highest node tile marked
  std::vector<int> active_node_tiles_;
  std::vector<std::uint8_t> node_tile_marked_;
  std::vector<std::int16_t> node_tile_owner_;  // per node tile: the share it is in, -1 when not active
  // The partition (partition()): share bounds in the particle array, in each colour's tile list and in
  // the active node tiles.
  std::vector<std::ptrdiff_t> particle_bounds_, node_bounds_;
  std::array<std::vector<std::ptrdiff_t>, colors> color_bounds_;
  std::array<std::vector<std::ptrdiff_t>, colors> color_edge_end_;  // per share: where its edge tiles end
  // How far each share is through the scatter's colours (for_each_tile_colored).
  mutable std::vector<ProgressCount> edge_progress_;
  mutable std::uint32_t edge_epoch_ = 0;
  // The part of the particles each share gets, and the threads' pace since the last partition (written by
  // the scatter, which only reads the bins otherwise).
  std::vector<double> share_fractions_;
  mutable std::vector<ThreadPace> pace_;
};

}  // namespace ks
