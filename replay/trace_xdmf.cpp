// trace.xdmf: the index of trace.h5 that ParaView reads (trace.h, write_trace_xdmf).
#include <fmt/format.h>

#include "io/xdmf.h"
#include "replay/trace.h"

namespace ks {
namespace {

// A stage's place in its step, as the fraction of dt its time is past the step's start.
double stage_fraction(const std::string& stage) {
  const char* order[] = {"after_p2g", "after_grid_update", "after_g2p", "end_of_step"};
  for (int k = 0; k < 4; ++k)
    if (stage == order[k]) return (k + 1) / 4.0;
  return 1.0;
}

// The attributes of `stage`'s fields at record `step` of `items` items.
std::string stage_attributes(const std::string& file, const std::string& kind, const TraceStage& stage,
                             std::size_t steps, std::size_t step, std::size_t items, int dimension) {
  std::string attributes;
  for (const TraceField& field : stage.fields) {
    if (kind == "particles" && field.name == "position") continue;  // the geometry
    attributes += xdmf::attribute(field.name,
                                  {.file = file,
                                   .dataset = fmt::format("/{}/{}/{}", kind, stage.stage, field.name),
                                   .count = items,
                                   .components = field.components,
                                   .integer = field.integer,
                                   .records = steps,
                                   .record = step},
                                  dimension);
  }
  return attributes;
}

}  // namespace

void write_trace_xdmf(const std::filesystem::path& file, const Trace& trace) {
  const std::string h5 = file.filename().string();
  const std::size_t steps = trace.steps.size(), P = trace.particle_ids.size();
  const int dim = trace.dimension;
  const std::size_t N = trace.node_indices.size() / std::max(dim, 1);
  auto vertices = [&](const char* kind, std::size_t count) {
    return xdmf::data_item({.file = h5,
                            .dataset = fmt::format("/{}/vertex", kind),
                            .count = count,
                            .integer = true,
                            .is_unsigned = true});
  };
  const std::string particle_vertices = vertices("particles", P), node_vertices = vertices("nodes", N);
  const xdmf::Array node_positions{.file = h5, .dataset = "/nodes/position", .count = N, .components = dim};
  std::string members;
  for (std::size_t k = 0; k < steps; ++k) {
    std::string nodes = xdmf::attribute(
        "index", {.file = h5, .dataset = "/nodes/index", .count = N, .components = dim, .integer = true},
        dim);
    for (const TraceStage& stage : trace.nodes)
      nodes += stage_attributes(h5, "nodes", stage, steps, k, N, dim);
    for (const TraceStage& stage : trace.particles) {
      const std::string time = xdmf::time_tag(trace.time[k] + trace.dt[k] * stage_fraction(stage.stage));
      const xdmf::Array positions{.file = h5,
                                  .dataset = "/particles/" + stage.stage + "/position",
                                  .count = P,
                                  .components = dim,
                                  .records = steps,
                                  .record = k};
      const std::string grids =
          xdmf::point_grid(
              "particles", "", positions, particle_vertices, dim,
              xdmf::attribute(
                  "id",
                  {.file = h5, .dataset = "/particles/id", .count = P, .integer = true, .is_unsigned = true},
                  dim) +
                  stage_attributes(h5, "particles", stage, steps, k, P, dim)) +
          xdmf::point_grid("nodes", "", node_positions, node_vertices, dim, nodes);
      members +=
          xdmf::spatial_collection(fmt::format("step_{}_{}", trace.steps[k], stage.stage), time, grids);
    }
  }
  std::filesystem::path index = file;
  xdmf::write_document(index.replace_extension(".xdmf"), xdmf::temporal_document("trace", members));
}

}  // namespace ks
