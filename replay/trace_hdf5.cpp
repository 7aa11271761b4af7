// trace.h5: the layout is in the README ("trace.h5"). Deflate-compressed chunks, one step per chunk, and
// no object timestamps, so that replaying a window twice writes the same bytes.
#include <H5Cpp.h>
#include <fmt/format.h>

#include <numeric>

#include "io/hdf5_attributes.h"
#include "io/io_error.h"
#include "replay/trace.h"

namespace ks {
namespace {

constexpr const char* kFormat = "kickscope-trace-1";

// A JSON value as an attribute: strings, numbers, and arrays of numbers.
void write_json_attribute(H5::H5Object& object, const std::string& name, const nlohmann::json& value) {
  if (value.is_string()) return write_string(object, name, value.get<std::string>());
  if (value.is_number_integer())
    return write_scalar(object, name, H5::PredType::NATIVE_INT64, value.get<std::int64_t>());
  if (value.is_number()) return write_scalar(object, name, H5::PredType::NATIVE_DOUBLE, value.get<double>());
  if (value.is_array() && !value.empty()) {
    const hsize_t count = value.size();
    const bool integers =
        std::all_of(value.begin(), value.end(), [](const auto& v) { return v.is_number_integer(); });
    if (integers) {
      const std::vector<std::int64_t> numbers = value.get<std::vector<std::int64_t>>();
      object.createAttribute(name, H5::PredType::NATIVE_INT64, H5::DataSpace(1, &count))
          .write(H5::PredType::NATIVE_INT64, numbers.data());
    } else {
      const std::vector<double> numbers = value.get<std::vector<double>>();
      object.createAttribute(name, H5::PredType::NATIVE_DOUBLE, H5::DataSpace(1, &count))
          .write(H5::PredType::NATIVE_DOUBLE, numbers.data());
    }
    return;
  }
  write_string(object, name, value.dump());  // anything else, as JSON text
}

H5::DSetCreatPropList chunked(int rank, const hsize_t* dims) {
  H5::DSetCreatPropList properties;
  H5Pset_obj_track_times(properties.getId(), false);
  bool empty = false;
  for (int r = 0; r < rank; ++r) empty = empty || dims[r] == 0;
  if (empty) return properties;
  std::vector<hsize_t> chunk(dims, dims + rank);
  chunk[0] = 1;  // one step (or one row) per chunk
  properties.setChunk(rank, chunk.data());
  properties.setDeflate(4);
  return properties;
}

template <class T>
void write_dataset(H5::Group& group, const std::string& name, const H5::PredType& type,
                   std::vector<hsize_t> dims, const std::vector<T>& data, const std::string& unit,
                   const std::string& description) {
  if (dims.back() == 1 && dims.size() > 1) dims.pop_back();  // a scalar per item stays [step][item]
  const H5::DataSpace space(static_cast<int>(dims.size()), dims.data());
  H5::DataSet dataset =
      group.createDataSet(name, type, space, chunked(static_cast<int>(dims.size()), dims.data()));
  if (!data.empty()) dataset.write(data.data(), type);
  if (!unit.empty()) write_string(dataset, "unit", unit);
  if (!description.empty()) write_string(dataset, "description", description);
}

H5::Group create_group(H5::Group& parent, const std::string& name) {
  const hid_t properties = H5Pcreate(H5P_GROUP_CREATE);  // the C++ API (1.10) has no group property list
  H5Pset_obj_track_times(properties, false);
  const hid_t group = H5Gcreate2(parent.getId(), name.c_str(), H5P_DEFAULT, properties, H5P_DEFAULT);
  H5Pclose(properties);
  if (group < 0) throw H5::GroupIException("create_group", "cannot create " + name);
  H5::Group wrapped(group);
  H5Gclose(group);  // the wrapper holds its own reference
  return wrapped;
}

void write_stages(H5::Group& kind, const std::vector<TraceStage>& stages, std::size_t steps,
                  std::size_t items) {
  for (const TraceStage& stage : stages) {
    H5::Group group = create_group(kind, stage.stage);
    for (const TraceField& field : stage.fields) {
      const std::vector<hsize_t> dims = {steps, items, static_cast<hsize_t>(field.components)};
      if (field.values.size() != steps * items * field.components)
        throw IoError(fmt::format("trace: {}/{} holds {} values, expected {}", stage.stage, field.name,
                                  field.values.size(), steps * items * field.components));
      if (field.integer) {
        const std::vector<std::int32_t> values(field.values.begin(), field.values.end());
        write_dataset(group, field.name, H5::PredType::NATIVE_INT32, dims, values, field.unit,
                      field.description);
      } else {
        write_dataset(group, field.name, H5::PredType::NATIVE_DOUBLE, dims, field.values, field.unit,
                      field.description);
      }
    }
  }
}

// 0..count-1: the polyvertex of trace.xdmf, one vertex an item.
void write_vertices(H5::Group& group, std::size_t count) {
  std::vector<std::uint32_t> vertices(count);
  std::iota(vertices.begin(), vertices.end(), std::uint32_t{0});
  write_dataset(group, "vertex", H5::PredType::NATIVE_UINT32, {count}, vertices, "1",
                "0..count-1, the vertices of the items' polyvertex in trace.xdmf");
}

}  // namespace

void write_trace(const std::filesystem::path& file, const Trace& trace, const nlohmann::json& context) {
  try {
    H5::Exception::dontPrint();
    H5::FileCreatPropList create;
    H5Pset_obj_track_times(create.getId(), false);  // the root group's
    H5::FileAccPropList access;
    H5::H5File h5(file.string(), H5F_ACC_TRUNC, create, access);
    H5::Group root = h5.openGroup("/");
    write_string(root, "format", kFormat);
    write_string(
        root, "what",
        "kickscope replay trace: the particles and nodes of an event's region at every stage of "
        "every traced step; /particles/STAGE/FIELD and /nodes/STAGE/FIELD are [step][item][component], "
        "the steps are /steps/step, the items /particles/id and /nodes/index");
    for (const auto& [name, value] : trace.attributes.items()) write_json_attribute(root, name, value);
    for (const auto& [name, value] : context.items()) write_json_attribute(root, name, value);
    const std::size_t steps = trace.steps.size(), P = trace.particle_ids.size();
    const std::size_t N = trace.node_indices.size() / std::max(trace.dimension, 1);
    const hsize_t dim = static_cast<hsize_t>(trace.dimension);

    H5::Group step_group = create_group(root, "steps");
    write_dataset(step_group, "step", H5::PredType::NATIVE_INT64, {steps}, trace.steps, "1",
                  "the step number (the clock's step once the step is done)");
    write_dataset(step_group, "time", H5::PredType::NATIVE_DOUBLE, {steps}, trace.time, "s",
                  "time at the step's start");
    write_dataset(step_group, "dt", H5::PredType::NATIVE_DOUBLE, {steps}, trace.dt, "s", "the step's size");
    write_dataset(step_group, "effective_cfl", H5::PredType::NATIVE_DOUBLE, {steps}, trace.effective_cfl, "1",
                  "dt c_tangent / h");

    H5::Group particles = create_group(root, "particles");
    write_dataset(particles, "id", H5::PredType::NATIVE_UINT32, {P}, trace.particle_ids, "1",
                  "the traced particles' ids, followed through re-sorts");
    write_stages(particles, trace.particles, steps, P);
    write_vertices(particles, P);

    H5::Group nodes = create_group(root, "nodes");
    write_dataset(nodes, "index", H5::PredType::NATIVE_INT32, {N, dim},
                  std::vector<std::int32_t>(trace.node_indices.begin(), trace.node_indices.end()), "1",
                  "physical node indices, x fastest");
    write_dataset(nodes, "position", H5::PredType::NATIVE_DOUBLE, {N, dim}, trace.node_positions, "m", "x_i");
    write_stages(nodes, trace.nodes, steps, N);
    write_vertices(nodes, N);
    h5.close();
  } catch (const H5::Exception& error) {
    throw IoError(fmt::format("{}: cannot write the trace: {}", file.string(), error.getDetailMsg()));
  }
}

}  // namespace ks
