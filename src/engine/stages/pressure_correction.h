#pragma once
// The pressure correction of the grid velocities: v^{n+1} = u* - dt grad p / rho at the nodes. A node's
// correction along axis a is the mean of those of the faces of axis a it is a corner of (2^(d-1) of them),
// over the faces with liquid on a side: a node at a free surface takes the correction of the liquid's
// faces, not a share of the air's zero. The nodes beyond the surface that the particles' stencils still
// reach (two layers for the quadratic B-spline's 1.5 cells) have no such face; they take the mean
// correction of their neighbours that have one, layer by layer (the velocity extrapolation into the air of
// free-surface projection methods, Bridson 2015, ch. 4), so that the G2P does not hand the surface
// particles the uncorrected gravity of their outer nodes. Nodes without mass are left alone; the walls'
// conditions follow as a stage of their own.
#include <cstdint>

#include "engine/core/index_box.h"
#include "engine/simulation/model.h"

namespace ks {

namespace detail {

// Calls f(node) for every physical node of the grid, x fastest.
template <int Dim, class F>
void for_each_node(const Grid<Dim>& grid, F&& f) {
  for_each_index_in_box<Dim>(IVec<Dim>::Zero(), grid.cells, f);
}

// The mean correction along axis a of the faces of axis a through `node` with liquid on a side, or false.
template <int Dim>
bool face_mean_correction(const PressureFields<Dim>& f, const IVec<Dim>& node, int a, double& correction) {
  const MacGrid<Dim>& cells = f.grid;
  double sum = 0.0;
  int faces = 0;
  for (int k = 0; k < (1 << (Dim - 1)); ++k) {
    IVec<Dim> face = node;
    bool inside = true;
    for (int d = 0, bit = 0; d < Dim; ++d) {
      if (d == a) continue;
      face[d] -= (k >> bit++) & 1;
      inside = inside && face[d] >= 0 && face[d] < cells.cells()[d];
    }
    if (!inside || cells.is_wall_face(a, face)) continue;
    IVec<Dim> below = face;
    --below[a];
    if (f.unknown[cells.cell(face)] < 0 && f.unknown[cells.cell(below)] < 0) continue;
    sum += f.face_correction[a][cells.face(a, face)];
    ++faces;
  }
  if (faces == 0) return false;
  correction = sum / faces;
  return true;
}

constexpr int surface_band_layers = 2;

}  // namespace detail

template <int Dim>
void pressure_correction(Model<Dim>& model) {
  PressureFields<Dim>& f = *model.pressure_fields;
  Grid<Dim>& grid = model.grid;
  // known[i] bit a: node i has its correction along axis a.
  detail::for_each_node(grid, [&](const IVec<Dim>& node) {
    const int i = grid.index(node);
    f.node_known[i] = 0;
    f.node_correction[i].setZero();
    if (grid.mass[i] <= 0.0) return;
    for (int a = 0; a < Dim; ++a)
      if (detail::face_mean_correction(f, node, a, f.node_correction[i][a])) f.node_known[i] |= 1u << a;
  });
  for (int layer = 0; layer < detail::surface_band_layers; ++layer) {
    f.node_known_before = f.node_known;
    detail::for_each_node(grid, [&](const IVec<Dim>& node) {
      const int i = grid.index(node);
      if (grid.mass[i] <= 0.0) return;
      for (int a = 0; a < Dim; ++a) {
        if (f.node_known_before[i] & (1u << a)) continue;
        double sum = 0.0;
        int known = 0;
        for (int d = 0; d < Dim; ++d)
          for (const int step : {-1, 1}) {
            IVec<Dim> next = node;
            next[d] += step;
            if (next[d] < 0 || next[d] > grid.cells[d]) continue;
            const int j = grid.index(next);
            if (!(f.node_known_before[j] & (1u << a))) continue;
            sum += f.node_correction[j][a];
            ++known;
          }
        if (known == 0) continue;
        f.node_correction[i][a] = sum / known;
        f.node_known[i] |= 1u << a;
      }
    });
  }
  detail::for_each_node(grid, [&](const IVec<Dim>& node) {
    const int i = grid.index(node);
    if (grid.mass[i] > 0.0) grid.velocity_new[i] += f.node_correction[i];
  });
}

}  // namespace ks
