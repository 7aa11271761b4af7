#pragma once
// All four (six) walls are planes of symmetry (the problem statement's boundary condition), realised
// exactly by the method of images: the fluid beyond a wall is the mirror image of the fluid inside.
// - fold: what particles deposited on ghost nodes beyond a wall is what their images deposit on the
//   mirrored interior nodes, so it is added there, with the normal component of vectors negated; a wall
//   node receives its own mirror image (mass doubles, normal momentum and force cancel).
// - mirror: after the grid update, ghost nodes take the mirrored values of their interior twins, so
//   interpolation near a wall sees the symmetric field (normal velocity odd, tangential even).
// The result is no penetration and free slip, for every kernel, whatever its support.
// Axes are folded in order, so corner ghosts (images of images) land on the right node.
#include <omp.h>

#include "engine/executor/parallel_region.h"
#include "engine/executor/team_barrier.h"
#include "engine/state/grid.h"

namespace ks {

namespace detail {
// Which lines of a wall a thread of the enclosing parallel region does: given a NodeRange, every line
// crossing it, in equal runs; given the step's bins (ParticleBins: active_range() and node_owner()), each
// line of their range goes to the share that owns the node tile of its wall node (the thread whose core
// holds those nodes since the scatter), and a line whose wall node no particle touched is skipped: its
// ghosts and wall node hold nothing, and no particle reads its ghosts (a particle that touches a ghost
// touches the wall node too).
template <class Lines>
concept ByOwner = requires(const Lines& lines) {
  lines.active_range();
  lines.node_owner(lines.active_range().lo);
};

template <int Dim, class Lines>
const NodeRange<Dim>& range_of(const Lines& lines) {
  if constexpr (ByOwner<Lines>)
    return lines.active_range();
  else
    return lines;
}

// Calls f(first index of the line) for every line of nodes along `axis` that is this thread's (above), on
// the wall at node `wall` of that axis. No barrier at the end: the caller places it (for_each_wall_line).
template <int Dim, class Lines, class F>
void for_each_line(const Grid<Dim>& grid, const Lines& lines, int axis, int wall, F&& f) {
  constexpr int G = Grid<Dim>::ghost_layers;
  const NodeRange<Dim>& range = range_of<Dim>(lines);
  if constexpr (ByOwner<Lines>) {
    const int thread = omp_get_thread_num(), team = omp_get_num_threads();
    const auto visit = [&](IVec<Dim> node) {
      node[axis] = wall;
      const int owner = lines.node_owner(node);
      if (owner >= 0 && owner % team == thread) {
        node[axis] = -G;
        f(grid.index(node));
      }
    };
    if constexpr (Dim == 2) {
      for (int j = range.lo[1 - axis]; j <= range.hi[1 - axis]; ++j) visit(IVec<2>::Constant(j));
    } else {
      const int a = (axis + 1) % 3, b = (axis + 2) % 3;
      for (int j = range.lo[a]; j <= range.hi[a]; ++j)
        for (int k = range.lo[b]; k <= range.hi[b]; ++k) {
          IVec<3> node;
          node[a] = j, node[b] = k;
          visit(node);
        }
    }
  } else if constexpr (Dim == 2) {
    const int other = 1 - axis;
#pragma omp for schedule(static) nowait
    for (int j = range.lo[other]; j <= range.hi[other]; ++j) f((j + G) * grid.stride[other]);
  } else {
    const int a = (axis + 1) % 3, b = (axis + 2) % 3;
#pragma omp for collapse(2) schedule(static) nowait
    for (int j = range.lo[a]; j <= range.hi[a]; ++j)
      for (int k = range.lo[b]; k <= range.hi[b]; ++k) f((j + G) * grid.stride[a] + (k + G) * grid.stride[b]);
  }
}

// Whether `range` reaches the ghosts or mirror nodes of the lower / upper wall along `axis`.
template <int Dim>
bool near_lower_wall(const NodeRange<Dim>& range, int axis) {
  return range.lo[axis] <= Grid<Dim>::ghost_layers;
}
template <int Dim>
bool near_upper_wall(const Grid<Dim>& grid, const NodeRange<Dim>& range, int axis) {
  return range.hi[axis] >= grid.cells[axis] - Grid<Dim>::ghost_layers;
}

// In a parallel region: f(axis, line, lower) for this thread's lines (for_each_line) of each wall that
// the lines' range reaches, axis by axis in order, one axis done by every thread before the next starts
// (corner ghosts are images of images: the team waits at `barrier`); after the last, the caller places
// the barrier.
template <int Dim, class Lines, class F>
void for_each_wall_line(const Grid<Dim>& grid, const Lines& lines, TeamBarrier& barrier, F&& f) {
  const NodeRange<Dim>& range = range_of<Dim>(lines);
  bool after_an_axis = false;
  for (int axis = 0; axis < Dim; ++axis) {
    const bool lower_wall = near_lower_wall(range, axis);
    const bool upper_wall = near_upper_wall(grid, range, axis);
    if (!lower_wall && !upper_wall) continue;
    if (after_an_axis) barrier.wait();
    if (lower_wall) for_each_line(grid, lines, axis, 0, [&](int line) { f(axis, line, true); });
    // The two walls' nodes on a line are apart unless the axis has at most 2 G cells: then the upper wall
    // waits for the lower, as on a line the fold goes in that order.
    if (lower_wall && upper_wall && grid.cells[axis] <= 2 * Grid<Dim>::ghost_layers) barrier.wait();
    if (upper_wall)
      for_each_line(grid, lines, axis, grid.cells[axis], [&](int line) { f(axis, line, false); });
    after_an_axis = true;
  }
}

template <int Dim>
Vec<Dim> reflected(Vec<Dim> v, int axis) {
  v[axis] = -v[axis];
  return v;
}

inline void fold_one(double& into, double from, int) {
  into += from;
}
template <int Dim>
void fold_one(Vec<Dim>& into, const Vec<Dim>& from, int axis) {
  into += reflected(from, axis);
}
inline void self_fold(double& value, int) {
  value *= 2.0;
}
template <int Dim>
void self_fold(Vec<Dim>& value, int axis) {
  value *= 2.0;
  value[axis] = 0.0;
}
inline double mirrored(double value, int) {
  return value;
}
template <int Dim>
Vec<Dim> mirrored(const Vec<Dim>& value, int axis) {
  return reflected(value, axis);
}
inline void on_wall(double&, int) {}
template <int Dim>
void on_wall(Vec<Dim>& value, int axis) {
  value[axis] = 0.0;
}
}  // namespace detail

// The fold and the mirror run the lines of an axis in parallel and the axes one after the other (a barrier
// between two), and take several fields in one pass. The _by_team forms are called by every thread of an
// enclosing parallel region, with its barrier, and end without one; the others are a region of their own.

// Adds ghost-node contributions onto their mirror nodes (scalars: mass; vectors: momentum, force), on the
// lines `lines` gives (a NodeRange bounding the nodes that hold anything, or the step's bins).
template <int Dim, class Lines, class... T>
void fold_into_domain_by_team(const Grid<Dim>& grid, const Lines& lines, TeamBarrier& barrier,
                              std::vector<T>&... fields) {
  constexpr int G = Grid<Dim>::ghost_layers;
  detail::for_each_wall_line(grid, lines, barrier, [&](int axis, int line, bool lower) {
    const int s = grid.stride[axis];
    const int wall = lower ? G : G + grid.cells[axis], inward = lower ? s : -s;
    const auto fold_line = [&](auto& field) {
      for (int k = 1; k <= G; ++k)
        detail::fold_one(field[line + wall * s + k * inward], field[line + wall * s - k * inward], axis);
      detail::self_fold(field[line + wall * s], axis);
    };
    (fold_line(fields), ...);
  });
}

template <int Dim, class Lines, class... T>
void fold_into_domain(const Grid<Dim>& grid, const Lines& lines, std::vector<T>&... fields) {
  TeamBarrier barrier;
  parallel_region([&] { fold_into_domain_by_team(grid, lines, barrier, fields...); });
}

template <int Dim, class T>
void fold_into_domain(const Grid<Dim>& grid, std::vector<T>& field) {
  fold_into_domain(grid, grid.all_nodes(), field);
}

// Sets ghost nodes to the mirror image of their interior twins and zeroes normal components on walls.
template <int Dim, class Lines, class... T>
void mirror_into_ghosts_by_team(const Grid<Dim>& grid, const Lines& lines, TeamBarrier& barrier,
                                std::vector<T>&... fields) {
  constexpr int G = Grid<Dim>::ghost_layers;
  detail::for_each_wall_line(grid, lines, barrier, [&](int axis, int line, bool lower) {
    const int s = grid.stride[axis];
    const int wall = lower ? G : G + grid.cells[axis], inward = lower ? s : -s;
    const auto mirror_line = [&](auto& field) {
      detail::on_wall(field[line + wall * s], axis);
      for (int k = 1; k <= G; ++k)
        field[line + wall * s - k * inward] = detail::mirrored(field[line + wall * s + k * inward], axis);
    };
    (mirror_line(fields), ...);
  });
}

template <int Dim, class Lines, class... T>
void mirror_into_ghosts(const Grid<Dim>& grid, const Lines& lines, std::vector<T>&... fields) {
  TeamBarrier barrier;
  parallel_region([&] { mirror_into_ghosts_by_team(grid, lines, barrier, fields...); });
}

template <int Dim, class T>
void mirror_into_ghosts(const Grid<Dim>& grid, std::vector<T>& field) {
  mirror_into_ghosts(grid, grid.all_nodes(), field);
}

}  // namespace ks
