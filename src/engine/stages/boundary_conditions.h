#pragma once
// The walls' conditions on the grid velocities: every wall is a plane of symmetry (free slip, no
// penetration), realised by the method of images (engine/boundary/symmetry_planes.h): the normal component
// of v and v^{n+1} is zeroed on the wall nodes and the ghost nodes take the mirror images of their
// interior twins, which is what the particles near a wall interpolate. A team stage.
#include "engine/boundary/symmetry_planes.h"
#include "engine/simulation/model.h"

namespace ks {

template <int Dim>
void boundary_conditions(Model<Dim>& model, TeamBarrier& barrier) {
  mirror_into_ghosts_by_team(model.grid, model.bins, barrier, model.grid.velocity, model.grid.velocity_new);
}

}  // namespace ks
