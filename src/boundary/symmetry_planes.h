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
#include "state/grid.h"

namespace ks {

namespace detail {
// Calls f(first index of the line) for every line of nodes along `axis` that crosses `range`, the lines
// shared among the threads of the enclosing parallel region (each line's nodes are its own). No barrier
// at the end: the caller places it (for_each_wall_axis).
template <int Dim, class F>
void for_each_line(const Grid<Dim>& grid, const NodeRange<Dim>& range, int axis, F&& f) {
  constexpr int G = Grid<Dim>::ghost_layers;
  if constexpr (Dim == 2) {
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

// In a parallel region: f(axis, lower_wall, upper_wall) for each axis whose walls `range` reaches, in
// order, one axis done by every thread before the next starts (corner ghosts are images of images);
// after the last, the region's end is the barrier.
template <int Dim, class F>
void for_each_wall_axis(const Grid<Dim>& grid, const NodeRange<Dim>& range, F&& f) {
  bool after_an_axis = false;
  for (int axis = 0; axis < Dim; ++axis) {
    const bool lower_wall = near_lower_wall(range, axis);
    const bool upper_wall = near_upper_wall(grid, range, axis);
    if (!lower_wall && !upper_wall) continue;
    if (after_an_axis) {
#pragma omp barrier
    }
    f(axis, lower_wall, upper_wall);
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
// between two), and take several fields in one pass.

// Adds ghost-node contributions onto their mirror nodes (scalars: mass; vectors: momentum, force).
// `range` bounds the nodes particles touched this step; nodes outside it hold nothing.
template <int Dim, class... T>
void fold_into_domain(const Grid<Dim>& grid, const NodeRange<Dim>& range, std::vector<T>&... fields) {
  constexpr int G = Grid<Dim>::ghost_layers;
#pragma omp parallel
  detail::for_each_wall_axis(grid, range, [&](int axis, bool lower_wall, bool upper_wall) {
    const int s = grid.stride[axis];
    const int upper = G + grid.cells[axis];
    detail::for_each_line(grid, range, axis, [&](int line) {
      const auto fold_line = [&](auto& field) {
        if (lower_wall) {
          for (int k = 1; k <= G; ++k)
            detail::fold_one(field[line + (G + k) * s], field[line + (G - k) * s], axis);
          detail::self_fold(field[line + G * s], axis);
        }
        if (upper_wall) {
          for (int k = 1; k <= G; ++k)
            detail::fold_one(field[line + (upper - k) * s], field[line + (upper + k) * s], axis);
          detail::self_fold(field[line + upper * s], axis);
        }
      };
      (fold_line(fields), ...);
    });
  });
}

template <int Dim, class T>
void fold_into_domain(const Grid<Dim>& grid, std::vector<T>& field) {
  fold_into_domain(grid, grid.all_nodes(), field);
}

// Sets ghost nodes to the mirror image of their interior twins and zeroes normal components on walls.
template <int Dim, class... T>
void mirror_into_ghosts(const Grid<Dim>& grid, const NodeRange<Dim>& range, std::vector<T>&... fields) {
  constexpr int G = Grid<Dim>::ghost_layers;
#pragma omp parallel
  detail::for_each_wall_axis(grid, range, [&](int axis, bool lower_wall, bool upper_wall) {
    const int s = grid.stride[axis];
    const int upper = G + grid.cells[axis];
    detail::for_each_line(grid, range, axis, [&](int line) {
      const auto mirror_line = [&](auto& field) {
        if (lower_wall) {
          detail::on_wall(field[line + G * s], axis);
          for (int k = 1; k <= G; ++k)
            field[line + (G - k) * s] = detail::mirrored(field[line + (G + k) * s], axis);
        }
        if (upper_wall) {
          detail::on_wall(field[line + upper * s], axis);
          for (int k = 1; k <= G; ++k)
            field[line + (upper + k) * s] = detail::mirrored(field[line + (upper - k) * s], axis);
        }
      };
      (mirror_line(fields), ...);
    });
  });
}

template <int Dim, class T>
void mirror_into_ghosts(const Grid<Dim>& grid, std::vector<T>& field) {
  mirror_into_ghosts(grid, grid.all_nodes(), field);
}

}  // namespace ks
