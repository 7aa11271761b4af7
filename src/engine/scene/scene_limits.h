#pragma once
// The resource limits of a scene, checked when it is read, before anything is allocated: the grid's nodes,
// the particles its bodies make, the frames its end time asks for, and the steps its time step needs. A
// scene over a limit is bad input (SceneError naming the key), not a run that dies of memory or never
// ends. docs/scenes.md, "Limits".
#include <array>
#include <cstddef>
#include <vector>

#include "engine/scene/scene.h"

namespace ks {

inline constexpr double kMaxNodes = 5e7;      // grid nodes, ghost layers included
inline constexpr double kMaxParticles = 5e7;  // the particles of all bodies
inline constexpr double kMaxSteps = 1e9;      // end_time over the first step's dt
inline constexpr double kMaxFrames = 1e6;     // end_time over output.frame_interval

// Particles a body's lattice has along each axis: floor(width / spacing) with spacing h / ppc, in
// doubles so that no count overflows before it is checked.
std::vector<double> lattice_counts(const Scene& scene, const BodySpec& body);

// The grid, the bodies (each makes particles, none overlaps another, all of one fluid), the frames and a
// fixed dt against the limits. Throws SceneError.
void check_scene_limits(const Scene& scene);

// The first step's dt (the CFL rule's, known once the particles exist) must reach end_time within
// kMaxSteps: a dt of 0, or so small that t + dt == t, would never end the run. Throws SceneError at
// solver.dt.
void check_first_time_step(const Scene& scene, double dt);

}  // namespace ks
