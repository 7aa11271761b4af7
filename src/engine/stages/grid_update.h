#pragma once
// The grid update: the nodal velocity from the momentum, v_i = p_i / m_i (never the momentum integrated on
// its own), then v_i^{n+1} = v_i + dt f_i / m_i, except on nodes lighter than solver.small_mass_fraction of
// a full cell, which keep v_i (a_i = f_i / m_i explodes where m_i is tiny). A team stage: each thread the
// node tiles of its own shares (ParticleBins).
#include "engine/simulation/model.h"

namespace ks {

// v^{n+1} of a node of mass m under force f.
template <int Dim>
Vec<Dim> accelerated_velocity(const Vec<Dim>& velocity, const Vec<Dim>& force, double mass, double min_mass,
                              double dt) {
  return mass > 0.0 && mass >= min_mass ? Vec<Dim>(velocity + (dt / mass) * force) : velocity;
}

// v_i and v_i^{n+1} of every node the particles touched; with `GravityAtNodes`, f_i + m_i g in place of f_i.
template <int Dim, bool GravityAtNodes>
void update_node_velocities(Model<Dim>& model) {
  Grid<Dim>& grid = model.grid;
  const double min_mass = model.min_acceleration_mass, dt = model.dt;
  const Vec<Dim> gravity = model.gravity;
  model.bins.for_each_own_active_node(grid, [&](int i) {
    const double m = grid.mass[i];
    grid.velocity[i] = velocity_from_momentum(grid.momentum[i], m);
    if constexpr (GravityAtNodes)
      grid.velocity_new[i] =
          accelerated_velocity(grid.velocity[i], Vec<Dim>(grid.force[i] + m * gravity), m, min_mass, dt);
    else
      grid.velocity_new[i] = accelerated_velocity(grid.velocity[i], grid.force[i], m, min_mass, dt);
  });
}

// The grid update of the explicit schemes: gravity is in f_i, scattered from the particles (stages/p2g.h).
template <int Dim>
void grid_update(Model<Dim>& model, TeamBarrier&) {
  update_node_velocities<Dim, false>(model);
}

// The implicit integrator's grid update: gravity as the body acceleration of every node's mass, m_i g, not
// scattered and folded with the walls' images (stages/p2g.h, BodyForce::at_nodes): an image's gravity
// points away from the fluid, so at the nodes within a kernel's reach of a floor the folded force falls
// short of m_i g, while the solve's pressure gradient on the MAC faces has no images to match it.
template <int Dim>
void grid_update_with_gravity(Model<Dim>& model, TeamBarrier&) {
  update_node_velocities<Dim, true>(model);
}

}  // namespace ks
