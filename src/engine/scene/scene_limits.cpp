#include "engine/scene/scene_limits.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>

#include "engine/core/errors.h"
#include "engine/state/grid.h"

namespace ks {
namespace {

std::string body_path(std::size_t b) {
  return fmt::format("bodies[{}]", b);
}

void check_grid(const Scene& scene) {
  double nodes = 1.0;
  std::vector<double> cells;
  for (const double side : scene.domain_size) {
    cells.push_back(std::round(side / scene.cell_size));
    nodes *= cells.back() + 1.0 + 2.0 * Grid<3>::ghost_layers;
  }
  require(std::ranges::all_of(cells, [](double c) { return c >= 1.0; }), "domain.cell_size",
          "a cell size giving at least one cell along every side of domain.size", scene.cell_size);
  if (nodes > kMaxNodes)
    throw SceneError("domain.cell_size", fmt::format("a grid of at most {:g} nodes (the limit)", kMaxNodes),
                     fmt::format("{:g} nodes ({} cells)", nodes, fmt::join(cells, " x ")));
}

// Two boxes share a volume when they overlap along every axis.
bool overlap(const BodySpec& a, const BodySpec& b) {
  for (std::size_t d = 0; d < a.min.size(); ++d)
    if (std::min(a.max[d], b.max[d]) <= std::max(a.min[d], b.min[d])) return false;
  return true;
}

void check_bodies(const Scene& scene) {
  double total = 0.0;
  for (std::size_t b = 0; b < scene.bodies.size(); ++b) {
    const BodySpec& body = scene.bodies[b];
    require(body.material_index == scene.bodies.front().material_index, body_path(b) + ".material",
            "the material of bodies[0] (one fluid per scene)", body.material);
    for (std::size_t earlier = 0; earlier < b; ++earlier)
      if (overlap(scene.bodies[earlier], body))
        throw SceneError(
            body_path(b),
            fmt::format("a box that does not overlap {} (the fluid there would have twice "
                        "its density)",
                        body_path(earlier)),
            fmt::format("min {} max {}", nlohmann::json(body.min).dump(), nlohmann::json(body.max).dump()));
    const std::vector<double> counts = lattice_counts(scene, body);
    const double spacing = scene.cell_size / body.particles_per_cell;
    for (std::size_t d = 0; d < counts.size(); ++d)
      if (counts[d] < 1.0)
        throw SceneError(body_path(b),
                         fmt::format("a box at least one particle spacing (h / particles_per_cell = {:g} m) "
                                     "wide along every axis",
                                     spacing),
                         fmt::format("{:g} m along axis {}", body.max[d] - body.min[d], d));
    double particles = 1.0;
    for (const double count : counts) particles *= count;
    total += particles;
    if (total > kMaxParticles)
      throw SceneError(
          body_path(b), fmt::format("at most {:g} particles in all bodies (the limit)", kMaxParticles),
          fmt::format("{:g} particles ({} along the axes of this body)", total, fmt::join(counts, " x ")));
  }
}

void check_steps(const Scene& scene, double dt, const std::string& rule) {
  const double steps = scene.end_time / dt;
  if (!(dt > 0.0) || !(steps <= kMaxSteps))
    throw SceneError("solver.dt",
                     fmt::format("a time step that reaches end_time ({:g} s) in at most {:g} steps",
                                 scene.end_time, kMaxSteps),
                     fmt::format("dt = {:g} s ({})", dt, rule));
}

}  // namespace

std::vector<double> lattice_counts(const Scene& scene, const BodySpec& body) {
  const double spacing = scene.cell_size / body.particles_per_cell;
  std::vector<double> counts;
  for (std::size_t d = 0; d < body.min.size(); ++d)
    counts.push_back(std::floor((body.max[d] - body.min[d]) / spacing + 1e-9));
  return counts;
}

void check_scene_limits(const Scene& scene) {
  check_grid(scene);
  check_bodies(scene);
  const double interval = scene.output.frame_interval;
  if (interval > 0.0 && !(scene.end_time / interval <= kMaxFrames))
    throw SceneError("output.frame_interval",
                     fmt::format("0 or an interval giving at most {:g} frames up to end_time ({:g} s)",
                                 kMaxFrames, scene.end_time),
                     fmt::format("{:g}", interval));
  if (scene.solver.fixed_dt) check_steps(scene, *scene.solver.fixed_dt, "fixed");
}

void check_first_time_step(const Scene& scene, double dt) {
  if (scene.solver.fixed_dt) return;
  check_steps(scene, dt,
              fmt::format("the CFL rule with cfl {:g} and h {:g} m", scene.solver.cfl, scene.cell_size));
}

}  // namespace ks
