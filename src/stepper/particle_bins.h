#pragma once
// Particles binned by tiles of 4^d cells, for a deterministic parallel P2G: tiles are coloured by the
// parity of their coordinates, and tiles of one colour are two tiles apart, so no two of them touch a
// common node (a particle in cell c touches nodes c-1..c+2 with every kernel). Colours run in a fixed
// order and each tile's particles in array order, so every node receives its contributions in the same
// order whatever the thread count: bit-identical results without atomics (ARCHITECTURE.md).
// The bins also give the node tiles touched this step, so the grid is cleared and updated only there.
#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "core/fast_floor.h"
#include "state/grid.h"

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
    node_tile_marked_.assign(node_tile_count_, 0);
  }

  // Counting sort of the particles by tile, stable (array order within a tile), so the order does not
  // depend on how the threads split the work: each sorts a contiguous share, offsets go tile by tile.
  void build(const std::vector<Vec<Dim>>& position, const Grid<Dim>& grid) {
    const std::size_t n = position.size();
    tile_of_.resize(n);
    order_.resize(n);
    const double inv_h = 1.0 / grid.h;
#pragma omp parallel
    {
      const int threads = omp_get_num_threads(), thread = omp_get_thread_num();
#pragma omp single
      share_counts_.assign(static_cast<std::size_t>(threads) * particle_tile_count_, 0u);
      std::uint32_t* counts = share_counts_.data() + static_cast<std::size_t>(thread) * particle_tile_count_;
      const std::size_t first = n * thread / threads, last = n * (thread + 1) / threads;
      // Counted by runs of one tile: the arrays are in tile order since the last re-sort, and a run's
      // count kept in a register spares a chain of increments through memory, one per particle.
      std::uint32_t run_tile = 0, run = 0;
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
        }
        ++run;
      }
      counts[run_tile] += run;
#pragma omp barrier
#pragma omp single
      {
        std::uint32_t next = 0;
        for (int t = 0; t < particle_tile_count_; ++t) {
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
    }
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
  std::size_t particle_bytes() const {
    return (tile_of_.capacity() + order_.capacity()) * sizeof(std::uint32_t);
  }

  // Calls f(particles, count) with the particle indices of every tile, colour by colour, tiles of a
  // colour in parallel (a tile per call: the caller's particle loop is its own, and inlined). Each thread
  // takes a contiguous run of the colour's tiles holding an equal share of its particles: balanced, and
  // the runs are far apart, so threads do not write to the same cache lines. Any split gives the same
  // result, as tiles of one colour touch disjoint nodes.
  template <class F>
  void for_each_tile_colored(F&& f) const {
#pragma omp parallel
    {
      const int threads = omp_get_num_threads(), thread = omp_get_thread_num();
      for (int color = 0; color < colors; ++color) {
        const std::vector<int>& tiles = tiles_by_color_[color];
        const std::vector<std::uint32_t>& before = particles_before_[color];
        const std::uint32_t total = before.back();
        const std::uint32_t from = static_cast<std::uint32_t>(std::uint64_t(total) * thread / threads);
        const std::uint32_t to = static_cast<std::uint32_t>(std::uint64_t(total) * (thread + 1) / threads);
        // The tiles whose first particle falls in [from, to).
        const auto first = std::lower_bound(before.begin(), before.end() - 1, from) - before.begin();
        const auto last = std::lower_bound(before.begin(), before.end() - 1, to) - before.begin();
        for (auto i = first; i < last; ++i) {
          const int t = tiles[i];
          f(order_.data() + tile_begin_[t], std::ptrdiff_t(tile_begin_[t + 1] - tile_begin_[t]));
        }
#pragma omp barrier
      }
    }
  }

  // Calls f(linear node index) for every node of the node tiles touched this step, in parallel.
  template <class F>
  void for_each_active_node(const Grid<Dim>& grid, F&& f) const {
    const int count = static_cast<int>(active_node_tiles_.size());
#pragma omp parallel for schedule(static)
    for (int i = 0; i < count; ++i) {
      IVec<Dim> tile;
      int rest = active_node_tiles_[i];
      for (int d = 0; d < Dim; ++d) {
        tile[d] = rest % node_tiles_[d];
        rest /= node_tiles_[d];
      }
      IVec<Dim> lo, hi;  // physical node range [lo, hi) of the tile, clipped to the grid
      for (int d = 0; d < Dim; ++d) {
        lo[d] = std::max(tile[d] * tile_cells - tile_cells, -Grid<Dim>::ghost_layers);
        hi[d] = std::min(tile[d] * tile_cells, grid.cells[d] + Grid<Dim>::ghost_layers + 1);
      }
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
  }

 private:
  void collect_tiles() {
    for (auto& list : tiles_by_color_) list.clear();
    for (auto& list : particles_before_) list.assign(1, 0u);
    active_node_tiles_.clear();
    for (int t = 0; t < particle_tile_count_; ++t) {
      if (tile_begin_[t] == tile_begin_[t + 1]) continue;
      IVec<Dim> tile;
      int rest = t, color = 0;
      for (int d = 0; d < Dim; ++d) {
        tile[d] = rest % particle_tiles_[d];
        rest /= particle_tiles_[d];
        color |= (tile[d] & 1) << d;
      }
      tiles_by_color_[color].push_back(t);
      particles_before_[color].push_back(particles_before_[color].back() + tile_begin_[t + 1] -
                                         tile_begin_[t]);
      // A particle in tile t touches nodes 4t-1..4t+5: node tiles t..t+2.
      mark_node_tiles(tile);
    }
    IVec<Dim> lo = node_tiles_, hi = IVec<Dim>::Constant(-1);
    for (int t = 0; t < node_tile_count_; ++t)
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
    }
  }

  IVec<Dim> cells_, particle_tiles_, node_tiles_;
  NodeRange<Dim> active_range_;
  int particle_tile_count_ = 0, node_tile_count_ = 0;
  std::vector<std::uint32_t> tile_of_, order_, tile_begin_, share_counts_;
  std::array<std::vector<int>, colors> tiles_by_color_;
  // particles_before_[c][i]: particles in the first i tiles of colour c (one more entry than tiles).
  std::array<std::vector<std::uint32_t>, colors> particles_before_;
  std::vector<int> active_node_tiles_;
  std::vector<std::uint8_t> node_tile_marked_;
};

}  // namespace ks
