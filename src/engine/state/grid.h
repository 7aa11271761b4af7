#pragma once
// The background grid: square cells of size h over [0, size], physical nodes 0..cells per axis, plus
// `ghost_layers` nodes beyond each wall that hold mirror images (boundary/symmetry_planes.h).
// Node fields are accumulated (mass, momentum, force) or derived (velocities) per step; only the node
// tiles that particles touch are cleared and updated (see ParticleBins).
#include <vector>

#include "engine/core/types.h"

namespace ks {

// A box of physical node indices, inclusive (ghosts are -ghost_layers.. and cells+1..).
template <int Dim>
struct NodeRange {
  IVec<Dim> lo, hi;
};

template <int Dim>
struct Grid {
  static constexpr int ghost_layers = 2;  // enough for every kernel's support (cubic: 2 beyond a wall)

  double h = 0.0;    // cell size, m
  IVec<Dim> cells;   // cells per axis
  IVec<Dim> nodes;   // nodes per axis including ghosts
  IVec<Dim> stride;  // linear index strides, x fastest

  std::vector<double> mass;            // kg
  std::vector<Vec<Dim>> momentum;      // kg m/s, then (after folding) the lumped momentum
  std::vector<Vec<Dim>> force;         // N, internal plus gravity
  std::vector<Vec<Dim>> velocity;      // p/m at the start of the step (FLIP's v^n), m/s
  std::vector<Vec<Dim>> velocity_new;  // after the force update, m/s
  std::vector<Vec<Dim>> velocity_aux;  // MUSL remap velocity or XPIC v*, when the scheme needs one
  std::vector<double> scalar;          // a scalar projection (nodal pressure smoothing), when needed

  Grid() = default;
  Grid(double cell_size, const IVec<Dim>& cell_count) : h(cell_size), cells(cell_count) {
    std::size_t count = 1;
    for (int d = 0; d < Dim; ++d) {
      nodes[d] = cells[d] + 1 + 2 * ghost_layers;
      stride[d] = static_cast<int>(count);
      count *= static_cast<std::size_t>(nodes[d]);
    }
    mass.assign(count, 0.0);
    momentum.assign(count, Vec<Dim>::Zero());
    force.assign(count, Vec<Dim>::Zero());
    velocity.assign(count, Vec<Dim>::Zero());
    velocity_new.assign(count, Vec<Dim>::Zero());
  }

  std::size_t node_count() const { return mass.size(); }
  NodeRange<Dim> all_nodes() const {
    return {IVec<Dim>::Constant(-ghost_layers), (cells.array() + ghost_layers).matrix()};
  }
  // Linear index of a physical node index (ghosts are -ghost_layers.. and cells+1..).
  int index(const IVec<Dim>& node) const { return ((node.array() + ghost_layers) * stride.array()).sum(); }
  // Calls f(i) with the linear index of every physical node, in increasing order (x runs, row by row).
  template <class F>
  void for_each_physical_node(F&& f) const {
    IVec<Dim> node = IVec<Dim>::Zero();
    for (;;) {
      const int row = index(node);
      for (int i = 0; i <= cells[0]; ++i) f(row + i);
      int d = 1;
      while (d < Dim && ++node[d] > cells[d]) node[d++] = 0;
      if (d == Dim) return;
    }
  }
  // The physical node index of a linear index: the inverse of index().
  IVec<Dim> node_of(int linear) const {
    IVec<Dim> node;
    for (int d = 0; d < Dim; ++d) node[d] = (linear / stride[d]) % nodes[d] - ghost_layers;
    return node;
  }
  bool is_physical(const IVec<Dim>& node) const {
    return (node.array() >= 0).all() && (node.array() <= cells.array()).all();
  }
  Vec<Dim> node_position(const IVec<Dim>& node) const { return node.template cast<double>() * h; }
};

// A node's velocity from its momentum, v_i = p_i / m_i (zero on a node without mass).
template <int Dim>
Vec<Dim> velocity_from_momentum(const Vec<Dim>& momentum, double mass) {
  return mass > 0.0 ? Vec<Dim>(momentum / mass) : Vec<Dim>::Zero();
}

}  // namespace ks
