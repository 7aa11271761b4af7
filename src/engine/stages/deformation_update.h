#pragma once
// The deformation update as a stage of its own: L_p = sum_i v_i (grad w_ip)^T gathered from the grid
// velocity the scheme names, then J (or F) updated by the solver's rule
// (engine/transfers/deformation_update.h). USF deforms the particles with v^n before it forms their stress;
// MUSL with its remapped velocity, in the gather that moves them. USL deforms them in its G2P (stages/g2p.h),
// with v^{n+1}.
#include "engine/stages/g2p.h"

namespace ks {

template <int Dim>
void deformation_update(Model<Dim>& model, GridVelocity deforming) {
  g2p<Dim, G2PParts{.deformation = true}>(model, deforming);
}

}  // namespace ks
