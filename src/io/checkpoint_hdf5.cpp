#include "io/checkpoint_hdf5.h"

#include <H5Cpp.h>
#include <fmt/format.h>

#include <algorithm>
#include <regex>
#include <string_view>
#include <system_error>
#include <type_traits>

#include "engine/state/state_hash.h"
#include "io/hdf5_attributes.h"
#include "io/io_error.h"

namespace ks {
namespace {

constexpr const char* kFormat = "kickscope-checkpoint-1";

// An array's element as HDF5 sees it: ids are 32-bit unsigned, everything else a block of doubles.
template <class T>
const H5::PredType& element_type() {
  if constexpr (std::is_same_v<T, std::uint32_t>)
    return H5::PredType::NATIVE_UINT32;
  else
    return H5::PredType::NATIVE_DOUBLE;
}
template <class T>
constexpr hsize_t components() {
  if constexpr (std::is_same_v<T, std::uint32_t>)
    return 1;
  else
    return sizeof(T) / sizeof(double);
}

}  // namespace

std::filesystem::path checkpoint_name(std::int64_t step) {
  return fmt::format("checkpoint-{:09d}.h5", step);
}

std::int64_t checkpoint_step(const std::filesystem::path& file) {
  return std::stoll(file.filename().string().substr(std::string_view("checkpoint-").size(), 9));
}

std::vector<std::filesystem::path> list_checkpoints(const std::filesystem::path& dir) {
  static const std::regex name(R"(checkpoint-\d{9}\.h5)");
  std::vector<std::filesystem::path> files;
  std::error_code error;
  for (const auto& entry : std::filesystem::directory_iterator(dir, error))
    if (entry.is_regular_file() && std::regex_match(entry.path().filename().string(), name))
      files.push_back(entry.path());
  std::sort(files.begin(), files.end());  // fixed-width step numbers: by name is by step
  return files;
}

template <int Dim>
void write_checkpoint(const std::filesystem::path& file, const Checkpoint<Dim>& checkpoint) {
  const std::filesystem::path temporary = file.string() + ".tmp";
  try {
    H5::Exception::dontPrint();
    H5::H5File h5(temporary.string(), H5F_ACC_TRUNC);
    write_string(h5, "format", kFormat);
    write_string(
        h5, "what",
        fmt::format("kickscope checkpoint of scene '{}' at step {}, t = {:.9g} s: every particle array "
                    "and the clock; a resumed run continues bit for bit",
                    checkpoint.scene.value("name", ""), checkpoint.clock.step, checkpoint.clock.time));
    write_string(h5, "kickscope_version", checkpoint.version);
    write_scalar(h5, "dimension", H5::PredType::NATIVE_INT, Dim);
    write_scalar(h5, "step", H5::PredType::NATIVE_INT64, checkpoint.clock.step);
    write_scalar(h5, "time", H5::PredType::NATIVE_DOUBLE, checkpoint.clock.time);
    write_scalar(h5, "last_dt", H5::PredType::NATIVE_DOUBLE, checkpoint.clock.last_dt);
    write_scalar(h5, "dissipated_energy", H5::PredType::NATIVE_DOUBLE, checkpoint.dissipated_energy);
    write_scalar(h5, "initial_energy", H5::PredType::NATIVE_DOUBLE, checkpoint.initial_energy);
    write_scalar(h5, "resorts", H5::PredType::NATIVE_UINT64, checkpoint.resorts);
    write_string(h5, "state_hash", checkpoint.state_hash);
    write_string(h5, "scene", checkpoint.scene.dump());
    H5::Group group = h5.createGroup("particles");
    checkpoint.particles.for_each_typed_array([&](const char* name, const auto& array) {
      using T = typename std::decay_t<decltype(array)>::value_type;
      if (array.empty()) return;
      const hsize_t dims[2] = {array.size(), components<T>()};
      const H5::DataSpace space(2, dims);
      group.createDataSet(name, element_type<T>(), space).write(array.data(), element_type<T>());
    });
    H5::Group observers = h5.createGroup("observers");
    for (const auto& [name, values] : checkpoint.observers.arrays) {
      const hsize_t count = values.size();
      if (count == 0) continue;
      observers.createDataSet(name, H5::PredType::NATIVE_DOUBLE, H5::DataSpace(1, &count))
          .write(values.data(), H5::PredType::NATIVE_DOUBLE);
    }
    const std::string text = checkpoint.observers.values.dump();
    const hsize_t length = text.size();
    observers.createDataSet("values", H5::PredType::NATIVE_CHAR, H5::DataSpace(1, &length))
        .write(text.data(), H5::PredType::NATIVE_CHAR);
    h5.close();
  } catch (const H5::Exception& error) {
    throw IoError(fmt::format("{}: cannot write checkpoint: {}", temporary.string(), error.getDetailMsg()));
  }
  std::error_code error;
  std::filesystem::rename(temporary, file, error);
  if (error)
    throw CheckpointError(
        fmt::format("cannot rename {} to {}: {}", temporary.string(), file.string(), error.message()));
}

int checkpoint_dimension(const std::filesystem::path& file) {
  try {
    H5::Exception::dontPrint();
    const H5::H5File h5(file.string(), H5F_ACC_RDONLY);
    if (read_string(h5, "format") != kFormat)
      throw CheckpointError(fmt::format("{}: not a kickscope checkpoint", file.string()));
    return read_scalar<int>(h5, "dimension", H5::PredType::NATIVE_INT);
  } catch (const H5::Exception& error) {
    throw CheckpointError(fmt::format("{}: unreadable checkpoint ({})", file.string(), error.getDetailMsg()));
  }
}

template <int Dim>
Checkpoint<Dim> read_checkpoint(const std::filesystem::path& file) {
  if (checkpoint_dimension(file) != Dim)
    throw CheckpointError(fmt::format("{}: a checkpoint of another dimension than {}", file.string(), Dim));
  Checkpoint<Dim> checkpoint;
  try {
    H5::Exception::dontPrint();
    const H5::H5File h5(file.string(), H5F_ACC_RDONLY);
    checkpoint.version = read_string(h5, "kickscope_version");
    checkpoint.clock.step = read_scalar<std::int64_t>(h5, "step", H5::PredType::NATIVE_INT64);
    checkpoint.clock.time = read_scalar<double>(h5, "time", H5::PredType::NATIVE_DOUBLE);
    checkpoint.clock.last_dt = read_scalar<double>(h5, "last_dt", H5::PredType::NATIVE_DOUBLE);
    checkpoint.dissipated_energy = read_scalar<double>(h5, "dissipated_energy", H5::PredType::NATIVE_DOUBLE);
    checkpoint.initial_energy = read_scalar<double>(h5, "initial_energy", H5::PredType::NATIVE_DOUBLE);
    checkpoint.resorts = read_scalar<std::uint64_t>(h5, "resorts", H5::PredType::NATIVE_UINT64);
    checkpoint.state_hash = read_string(h5, "state_hash");
    checkpoint.scene = nlohmann::json::parse(read_string(h5, "scene"));
    const H5::Group group = h5.openGroup("particles");
    checkpoint.particles.for_each_typed_array([&](const char* name, auto& array) {
      using T = typename std::decay_t<decltype(array)>::value_type;
      if (!group.nameExists(name)) return;
      const H5::DataSet dataset = group.openDataSet(name);
      hsize_t dims[2] = {0, 0};
      const H5::DataSpace space = dataset.getSpace();
      if (space.getSimpleExtentNdims() != 2)
        throw CheckpointError(fmt::format("{}: /particles/{} is not 2D", file.string(), name));
      space.getSimpleExtentDims(dims);
      if (dims[1] != components<T>())
        throw CheckpointError(fmt::format("{}: /particles/{} has {} components, expected {}", file.string(),
                                          name, dims[1], components<T>()));
      array.resize(dims[0]);
      dataset.read(array.data(), element_type<T>());
    });
    const H5::Group observers = h5.openGroup("observers");
    for (hsize_t k = 0; k < observers.getNumObjs(); ++k) {
      const std::string name = observers.getObjnameByIdx(k);
      const H5::DataSet dataset = observers.openDataSet(name);
      const hssize_t count = dataset.getSpace().getSimpleExtentNpoints();
      if (name == "values") {
        std::string text(static_cast<std::size_t>(count), '\0');
        dataset.read(text.data(), H5::PredType::NATIVE_CHAR);
        checkpoint.observers.values = nlohmann::json::parse(text);
      } else {
        std::vector<double>& values = checkpoint.observers.arrays[name];
        values.resize(static_cast<std::size_t>(count));
        dataset.read(values.data(), H5::PredType::NATIVE_DOUBLE);
      }
    }
  } catch (const H5::Exception& error) {
    throw CheckpointError(fmt::format("{}: unreadable checkpoint ({})", file.string(), error.getDetailMsg()));
  } catch (const nlohmann::json::exception& error) {
    throw CheckpointError(
        fmt::format("{}: the scene it holds is not JSON ({})", file.string(), error.what()));
  }
  const std::string recomputed = hash_hex(hash_state(checkpoint.particles, checkpoint.clock));
  if (recomputed != checkpoint.state_hash)
    throw CheckpointError(fmt::format("{}: corrupt checkpoint (its particles hash to {}, it records {})",
                                      file.string(), recomputed, checkpoint.state_hash));
  return checkpoint;
}

template void write_checkpoint<2>(const std::filesystem::path&, const Checkpoint<2>&);
template void write_checkpoint<3>(const std::filesystem::path&, const Checkpoint<3>&);
template Checkpoint<2> read_checkpoint<2>(const std::filesystem::path&);
template Checkpoint<3> read_checkpoint<3>(const std::filesystem::path&);

}  // namespace ks
