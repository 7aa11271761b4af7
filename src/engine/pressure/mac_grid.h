#pragma once
// The staggered (MAC) layout of the implicit integrator's pressure on the MPM grid (Harlow & Welch 1965):
// pressures at the cell centres, the normal velocity of each cell face at the face's centre. A face of axis
// a at node line i lies between cells i - 1 and i along a; its normal velocity is the mass-weighted mean of
// the MPM grid's velocities at its 2^(d-1) corner nodes. With the divergence of a cell the sum of its faces'
// outflow and the gradient on a face the difference of its two cells, the Laplacian D G is the compact
// (2d + 1)-point stencil, which has no checkerboard in its null space, and the projection is exact: the
// corrected face velocities are divergence free to the solver's tolerance.
// Cells carry one ghost layer beyond each wall for the kernel-weighted fields (a wall is a plane of
// symmetry: a ghost cell is the image of its interior twin); faces on a wall carry no flux.
#include <cstddef>
#include <vector>

#include "engine/core/index_box.h"
#include "engine/core/types.h"

namespace ks {

template <int Dim>
class MacGrid {
 public:
  MacGrid(double h, const IVec<Dim>& cells) : h_(h), cells_(cells) {
    std::size_t count = 1;
    for (int d = 0; d < Dim; ++d) {
      stride_[d] = static_cast<int>(count);
      count *= static_cast<std::size_t>(cells[d] + 2);
    }
    cell_count_ = count;
    for (int a = 0; a < Dim; ++a) {
      std::size_t faces = 1;
      for (int d = 0; d < Dim; ++d) {
        face_stride_[a][d] = static_cast<int>(faces);
        faces *= static_cast<std::size_t>(d == a ? cells[d] + 1 : cells[d]);
      }
      face_count_[a] = faces;
    }
  }

  double h() const { return h_; }
  const IVec<Dim>& cells() const { return cells_; }
  // Cells -1 .. cells along each axis (the ghost layers included).
  std::size_t cell_count() const { return cell_count_; }
  int cell(const IVec<Dim>& c) const {
    int index = 0;
    for (int d = 0; d < Dim; ++d) index += (c[d] + 1) * stride_[d];
    return index;
  }
  int cell_stride(int axis) const { return stride_[axis]; }
  bool is_interior(const IVec<Dim>& c) const {
    for (int d = 0; d < Dim; ++d)
      if (c[d] < 0 || c[d] >= cells_[d]) return false;
    return true;
  }
  Vec<Dim> cell_centre(const IVec<Dim>& c) const { return (c.template cast<double>().array() + 0.5).matrix() * h_; }
  // The interior twin of a ghost cell across its wall (itself for an interior cell).
  IVec<Dim> twin(IVec<Dim> c) const {
    for (int d = 0; d < Dim; ++d) {
      if (c[d] < 0) c[d] = -1 - c[d];
      if (c[d] >= cells_[d]) c[d] = 2 * cells_[d] - 1 - c[d];
    }
    return c;
  }

  // Faces of axis a: index c with c[a] in 0 .. cells[a], the others in 0 .. cells - 1.
  std::size_t face_count(int axis) const { return face_count_[axis]; }
  int face(int axis, const IVec<Dim>& c) const {
    int index = 0;
    for (int d = 0; d < Dim; ++d) index += c[d] * face_stride_[axis][d];
    return index;
  }
  bool is_wall_face(int axis, const IVec<Dim>& c) const { return c[axis] == 0 || c[axis] == cells_[axis]; }

  // Fills the ghost cells of a cell field by linear extrapolation from the two interior cells next to
  // them, axis by axis (corner ghosts from ghosts): a linear field stays linear up to the walls.
  void extrapolate_into_ghosts(std::vector<double>& field) const {
    for (int a = 0; a < Dim; ++a) {
      IVec<Dim> lo = IVec<Dim>::Constant(-1), hi = cells_;
      lo[a] = hi[a] = 0;
      for_each_index_in_box(lo, hi, [&](const IVec<Dim>& c) {
        for (const bool lower : {true, false}) {
          IVec<Dim> ghost = c, first = c, second = c;
          ghost[a] = lower ? -1 : cells_[a];
          first[a] = lower ? 0 : cells_[a] - 1;
          second[a] = lower ? 1 : cells_[a] - 2;
          field[cell(ghost)] = 2.0 * field[cell(first)] - field[cell(second)];
        }
      });
    }
  }

  // f(c) for every interior cell, x fastest.
  template <class F>
  void for_each_interior_cell(F&& f) const {
    for_each_index_in_box<Dim>(IVec<Dim>::Zero(), cells_ - IVec<Dim>::Ones(), f);
  }

 private:
  double h_;
  IVec<Dim> cells_;
  int stride_[Dim];
  int face_stride_[Dim][Dim];
  std::size_t cell_count_ = 0;
  std::size_t face_count_[Dim] = {};
};

}  // namespace ks
