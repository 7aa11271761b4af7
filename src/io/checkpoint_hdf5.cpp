#include "io/checkpoint_hdf5.h"

#include <H5Cpp.h>
#include <fmt/format.h>
#include <xxhash.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <optional>
#include <regex>
#include <string_view>
#include <system_error>
#include <type_traits>

#include "engine/core/errors.h"
#include "engine/core/json_input.h"
#include "engine/scene/scene_limits.h"
#include "engine/state/state_hash.h"
#include "io/atomic_file.h"
#include "io/hdf5_attributes.h"
#include "io/io_error.h"

namespace ks {
namespace {

constexpr const char* kFormat = "kickscope-checkpoint-2";
// The file: a header of kHeaderBytes (an HDF5 user block, which HDF5 skips), then the HDF5 image. The
// header's first line is kFormat, its second the xxHash3-128 digest of the image and the image's size.
constexpr std::size_t kHeaderBytes = checkpoint_header_bytes;
constexpr std::size_t kCoreIncrement = 1 << 20;

std::string image_digest(std::string_view image) {
  const XXH128_hash_t digest = XXH3_128bits(image.data(), image.size());
  return fmt::format("{:016x}{:016x}", digest.high64, digest.low64);
}

}  // namespace

std::string checkpoint_header(std::string_view image) {
  std::string text = fmt::format(
      "{}\ndigest xxh3-128 {} bytes {}\nAn HDF5 file follows this {}-byte header (h5dump reads the whole "
      "file); the digest covers every byte of it.\n",
      kFormat, image_digest(image), image.size(), kHeaderBytes);
  text.resize(kHeaderBytes, '\0');
  return text;
}

namespace {

// The HDF5 image of a checkpoint file, once its header's digest and size match it. Throws CheckpointError.
std::string verified_image(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw CheckpointError(fmt::format("{}: cannot open the checkpoint", file.string()));
  std::string bytes{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  if (bytes.size() <= kHeaderBytes)
    throw CheckpointError(fmt::format("{}: truncated checkpoint ({} bytes)", file.string(), bytes.size()));
  const std::string_view text(bytes.data(), kHeaderBytes);
  // Format 1 was a bare HDF5 file (it starts with HDF5's signature), its format an attribute in it; the
  // bytes are only searched for that name, not parsed, as they are not verified.
  constexpr std::string_view kHdf5Signature("\x89HDF\r\n\x1a\n", 8);
  if (text.starts_with(kHdf5Signature) && bytes.find("kickscope-checkpoint-1") != std::string::npos)
    throw CheckpointError(fmt::format(
        "{}: a checkpoint of format kickscope-checkpoint-1, written by an older kickscope, which this one "
        "does not read (it reads {}, whose digest covers the whole file): run the case again, or resume it "
        "with the kickscope that wrote it",
        file.string(), kFormat));
  if (!text.starts_with(std::string(kFormat) + "\n"))
    throw CheckpointError(fmt::format("{}: not a {} file", file.string(), kFormat));
  const std::string_view image = std::string_view(bytes).substr(text.size());
  const std::string expected = checkpoint_header(image);
  if (text != expected.substr(0, text.size()))
    throw CheckpointError(fmt::format(
        "{}: corrupt checkpoint (its {} bytes after the header hash to {}; the header records otherwise)",
        file.string(), image.size(), image_digest(image)));
  return std::string(image);
}

// An HDF5 file held in memory (the core driver, never written to disk by HDF5 itself).
H5::FileAccPropList in_memory() {
  H5::FileAccPropList access;
  access.setCore(kCoreIncrement, false);
  return access;
}

// The core driver refuses an image under the name of a file that exists, so HDF5 gets a name of its own.
H5::H5File open_image(const std::string& image, const std::filesystem::path& file) {
  H5::FileAccPropList access = in_memory();
  if (H5Pset_file_image(access.getId(), const_cast<char*>(image.data()), image.size()) < 0)
    throw CheckpointError(fmt::format("{}: cannot hand its image to HDF5", file.string()));
  return H5::H5File(file.string() + " (in memory)", H5F_ACC_RDONLY, H5::FileCreatPropList::DEFAULT, access);
}

// The image of an HDF5 file built in memory.
std::string image_of(const H5::H5File& h5) {
  const ssize_t size = H5Fget_file_image(h5.getId(), nullptr, 0);
  std::string image(size > 0 ? static_cast<std::size_t>(size) : 0, '\0');
  if (size <= 0 || H5Fget_file_image(h5.getId(), image.data(), image.size()) != size)
    throw H5::FileIException("H5Fget_file_image", "cannot take the checkpoint's image");
  return image;
}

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

// The checkpoint's HDF5 content: the root attributes, /particles and /observers.
template <int Dim>
void write_content(H5::H5File& h5, const Checkpoint<Dim>& checkpoint) {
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
}

template <int Dim>
void write_checkpoint(const std::filesystem::path& file, const Checkpoint<Dim>& checkpoint) {
  std::string image;
  try {
    H5::Exception::dontPrint();
    H5::FileCreatPropList create;
    create.setUserblock(kHeaderBytes);
    H5::H5File h5(file.string(), H5F_ACC_TRUNC, create, in_memory());
    write_content(h5, checkpoint);
    h5.flush(H5F_SCOPE_GLOBAL);
    image = image_of(h5);
  } catch (const H5::Exception& error) {
    throw CheckpointError(
        fmt::format("{}: cannot build the checkpoint: {}", file.string(), error.getDetailMsg()));
  }
  write_file_atomically(file, checkpoint_header(image) + image);
}

int checkpoint_dimension(const std::filesystem::path& file) {
  const std::string image = verified_image(file);
  try {
    H5::Exception::dontPrint();
    const H5::H5File h5 = open_image(image, file);
    if (read_string(h5, "format") != kFormat)
      throw CheckpointError(fmt::format("{}: not a kickscope checkpoint", file.string()));
    return read_scalar<int>(h5, "dimension", H5::PredType::NATIVE_INT);
  } catch (const H5::Exception& error) {
    throw CheckpointError(fmt::format("{}: unreadable checkpoint ({})", file.string(), error.getDetailMsg()));
  }
}

namespace {

// The elements a dataset holds, refused unless they fit the image they come from (a size read from a
// damaged file must not become an allocation).
hsize_t element_count(const H5::DataSet& dataset, std::size_t element_bytes, const std::string& image,
                      const std::filesystem::path& file, const std::string& name) {
  const hssize_t count = dataset.getSpace().getSimpleExtentNpoints();
  if (count < 0 || static_cast<double>(count) * element_bytes > static_cast<double>(image.size()))
    throw CheckpointError(
        fmt::format("{}: {} claims {} elements, more than the file holds", file.string(), name, count));
  return static_cast<hsize_t>(count);
}

template <int Dim>
void read_particles(const H5::Group& group, Particles<Dim>& particles, const std::string& image,
                    const std::filesystem::path& file) {
  std::optional<hsize_t> count;
  particles.for_each_typed_array([&](const char* name, auto& array) {
    using T = typename std::decay_t<decltype(array)>::value_type;
    if (!group.nameExists(name)) return;
    const H5::DataSet dataset = group.openDataSet(name);
    const H5::DataSpace space = dataset.getSpace();
    hsize_t dims[2] = {0, 0};
    if (space.getSimpleExtentNdims() != 2)
      throw CheckpointError(fmt::format("{}: /particles/{} is not 2D", file.string(), name));
    space.getSimpleExtentDims(dims);
    if (dims[1] != components<T>())
      throw CheckpointError(fmt::format("{}: /particles/{} has {} components, expected {}", file.string(),
                                        name, dims[1], components<T>()));
    element_count(dataset, sizeof(T) / components<T>(), image, file, std::string("/particles/") + name);
    if (count.value_or(dims[0]) != dims[0])
      throw CheckpointError(fmt::format("{}: /particles/{} has {} particles, the arrays before it {}",
                                        file.string(), name, dims[0], *count));
    count = dims[0];
    array.resize(dims[0]);
    dataset.read(array.data(), element_type<T>());
  });
  // Every run has particles and these arrays of them (the others depend on the scene, which the resume
  // compares): without one there is no state to continue, nor one the state hash can be formed of.
  if (particles.position.empty() || particles.velocity.empty() || particles.mass.empty() ||
      particles.reference_volume.empty() || particles.J.empty() || particles.id.empty())
    throw CheckpointError(
        fmt::format("{}: /particles lacks one of the arrays every run has (position, velocity, mass, "
                    "reference_volume, J, id)",
                    file.string()));
  // The ids are 0..n-1 in some order (a run seeds them so and re-sorting permutes them); the probes index
  // with them.
  std::vector<bool> seen(particles.id.size(), false);
  for (const std::uint32_t id : particles.id) {
    if (id >= seen.size() || seen[id])
      throw CheckpointError(fmt::format("{}: /particles/id holds {}, which is not one of 0..{} once",
                                        file.string(), id, seen.size() - 1));
    seen[id] = true;
  }
}

void read_observers(const H5::Group& observers, ObserverMemory& memory, const std::string& image,
                    const std::filesystem::path& file) {
  for (hsize_t k = 0; k < observers.getNumObjs(); ++k) {
    const std::string name = observers.getObjnameByIdx(k);
    const H5::DataSet dataset = observers.openDataSet(name);
    if (name == "values") {
      std::string text(element_count(dataset, 1, image, file, "/observers/values"), '\0');
      dataset.read(text.data(), H5::PredType::NATIVE_CHAR);
      memory.values = parse_json(text, file.string() + ": /observers/values");
    } else {
      std::vector<double>& values = memory.arrays[name];
      values.resize(element_count(dataset, sizeof(double), image, file, "/observers/" + name));
      dataset.read(values.data(), H5::PredType::NATIVE_DOUBLE);
    }
  }
}

}  // namespace

template <int Dim>
Checkpoint<Dim> read_checkpoint(const std::filesystem::path& file) {
  const std::string image = verified_image(file);
  Checkpoint<Dim> checkpoint;
  try {
    H5::Exception::dontPrint();
    const H5::H5File h5 = open_image(image, file);
    if (read_string(h5, "format") != kFormat)
      throw CheckpointError(fmt::format("{}: not a kickscope checkpoint", file.string()));
    if (read_scalar<int>(h5, "dimension", H5::PredType::NATIVE_INT) != Dim)
      throw CheckpointError(fmt::format("{}: a checkpoint of another dimension than {}", file.string(), Dim));
    checkpoint.version = read_string(h5, "kickscope_version");
    checkpoint.clock.step = read_scalar<std::int64_t>(h5, "step", H5::PredType::NATIVE_INT64);
    checkpoint.clock.time = read_scalar<double>(h5, "time", H5::PredType::NATIVE_DOUBLE);
    checkpoint.clock.last_dt = read_scalar<double>(h5, "last_dt", H5::PredType::NATIVE_DOUBLE);
    // A clock no run has (the probes and the series count the steps on from it).
    const Clock& clock = checkpoint.clock;
    if (!(clock.step >= 0 && static_cast<double>(clock.step) <= kMaxSteps) ||
        !(std::isfinite(clock.time) && clock.time >= 0.0) ||
        !(std::isfinite(clock.last_dt) && clock.last_dt >= 0.0))
      throw CheckpointError(fmt::format("{}: a clock no run has (step {}, t = {} s, last dt {} s)",
                                        file.string(), clock.step, clock.time, clock.last_dt));
    checkpoint.dissipated_energy = read_scalar<double>(h5, "dissipated_energy", H5::PredType::NATIVE_DOUBLE);
    checkpoint.initial_energy = read_scalar<double>(h5, "initial_energy", H5::PredType::NATIVE_DOUBLE);
    checkpoint.resorts = read_scalar<std::uint64_t>(h5, "resorts", H5::PredType::NATIVE_UINT64);
    checkpoint.state_hash = read_string(h5, "state_hash");
    checkpoint.scene = parse_json(read_string(h5, "scene"), file.string() + ": scene");
    read_particles(h5.openGroup("particles"), checkpoint.particles, image, file);
    read_observers(h5.openGroup("observers"), checkpoint.observers, image, file);
  } catch (const H5::Exception& error) {
    throw CheckpointError(fmt::format("{}: unreadable checkpoint ({})", file.string(), error.getDetailMsg()));
  } catch (const SceneError& error) {
    throw CheckpointError(fmt::format("{}: holds no JSON where it should ({})", file.string(), error.what()));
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
