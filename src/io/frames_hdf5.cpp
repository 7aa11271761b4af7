#include "io/frames_hdf5.h"

#include <H5Cpp.h>
#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <numeric>
#include <stdexcept>
#include <string_view>

#include "io/hdf5_attributes.h"
#include "io/io_error.h"
#include "io/xdmf.h"

namespace ks {
namespace {

constexpr std::string_view kFormat = "kickscope-frames-1";

// Writes a count (x components) dataset; a 1-component field stays one-dimensional.
void write_dataset(H5::Group& group, const std::string& name, const H5::PredType& type, std::size_t count,
                   int components, const void* data) {
  const hsize_t dims[2] = {count, static_cast<hsize_t>(components)};
  const H5::DataSpace space(components == 1 ? 1 : 2, dims);
  const H5::DataSet dataset = group.createDataSet(name, type, space);
  if (count > 0) dataset.write(data, type);  // an empty frame has no buffer to write
}

// Vertex i of the polyvertex is particle i (xdmf::point_grid); frames with the same particle count share one
// list.
std::string connectivity_dataset(H5::H5File& file, std::size_t count) {
  std::string name = fmt::format("/connectivity/{}", count);
  if (!file.nameExists(name)) {
    std::vector<std::uint32_t> vertices(count);
    std::iota(vertices.begin(), vertices.end(), std::uint32_t{0});
    write_dataset(file, name, H5::PredType::NATIVE_UINT32, count, 1, vertices.data());
  }
  return name;
}

}  // namespace

FrameWriter::FrameWriter(const std::filesystem::path& dir, int dimension, const std::string& stem)
    : h5_path_(dir / (stem + ".h5")), xdmf_path_(dir / (stem + ".xdmf")), dimension_(dimension) {
  if (dimension != 2 && dimension != 3) {
    throw std::invalid_argument(fmt::format("FrameWriter: dimension must be 2 or 3, got {}", dimension));
  }
  try {
    H5::Exception::dontPrint();  // a failure is reported once, as an IoError, not as HDF5's stack
    file_ = std::make_unique<H5::H5File>(h5_path_.string(), H5F_ACC_TRUNC);
    write_scalar(*file_, "dimension", H5::PredType::NATIVE_INT, dimension_);
    write_string(*file_, "format", std::string(kFormat));
    file_->createGroup("frames");
    file_->createGroup("connectivity");
    file_->flush(H5F_SCOPE_LOCAL);
  } catch (const H5::Exception& e) {
    throw IoError(fmt::format("{}: cannot create frame file: {}", h5_path_.string(), e.getDetailMsg()));
  }
  write_xdmf();
}

FrameWriter::~FrameWriter() {
  try {
    file_->close();
  } catch (const H5::Exception&) {
    // A file HDF5 failed to close (a full disk) stays open inside HDF5 whatever its handle does: the
    // handle is let go instead of closing it again, which would print HDF5's complaint on stderr.
    (void)file_.release();
  }
}

void FrameWriter::write(std::int64_t step, double time, std::size_t count, const double* positions,
                        const std::uint32_t* ids, const std::vector<FrameField>& fields) {
  for (const FrameField& field : fields) {
    if (field.components < 1) {
      throw std::invalid_argument(
          fmt::format("FrameWriter: field '{}' has {} components", field.name, field.components));
    }
  }
  const std::string frame = fmt::format("{:09d}", step);
  std::string connectivity;
  try {
    H5::Group group = file_->createGroup("frames/" + frame);
    write_scalar(group, "step", H5::PredType::NATIVE_INT64, step);
    write_scalar(group, "time", H5::PredType::NATIVE_DOUBLE, time);
    write_dataset(group, "position", H5::PredType::NATIVE_DOUBLE, count, dimension_, positions);
    write_dataset(group, "id", H5::PredType::NATIVE_UINT32, count, 1, ids);
    for (const FrameField& field : fields) {
      write_dataset(group, field.name, H5::PredType::NATIVE_DOUBLE, count, field.components, field.data);
    }
    connectivity = connectivity_dataset(*file_, count);
    file_->flush(H5F_SCOPE_LOCAL);
  } catch (const H5::Exception& e) {
    const int why = errno;  // the system's reason, which HDF5's message leaves out
    throw IoError(fmt::format("{}: cannot write frame of step {}: {} ({})", h5_path_.string(), step,
                              e.getDetailMsg(), std::strerror(why)));
  }
  append_xdmf_grid(frame, time, count, connectivity, fields);
  ++frames_written_;
  write_xdmf();
}

void FrameWriter::append_xdmf_grid(const std::string& frame, double time, std::size_t count,
                                   const std::string& connectivity, const std::vector<FrameField>& fields) {
  const std::string file = h5_path_.filename().string(), group = "/frames/" + frame + "/";
  std::string attributes = xdmf::attribute(
      "id", {.file = file, .dataset = group + "id", .count = count, .integer = true, .is_unsigned = true},
      dimension_);
  for (const FrameField& field : fields)
    attributes += xdmf::attribute(
        field.name,
        {.file = file, .dataset = group + field.name, .count = count, .components = field.components},
        dimension_);
  xdmf_grids_ += xdmf::point_grid(
      "step_" + frame, xdmf::time_tag(time),
      {.file = file, .dataset = group + "position", .count = count, .components = dimension_},
      xdmf::data_item(
          {.file = file, .dataset = connectivity, .count = count, .integer = true, .is_unsigned = true}),
      dimension_, attributes);
}

void FrameWriter::write_xdmf() const {
  xdmf::write_document(xdmf_path_, xdmf::temporal_document("frames", xdmf_grids_));
}

FrameReader::FrameReader(const std::filesystem::path& h5_file) : path_(h5_file) {
  if (!std::filesystem::exists(h5_file)) throw IoError(fmt::format("{}: no frame file", h5_file.string()));
  try {
    file_ = std::make_unique<H5::H5File>(h5_file.string(), H5F_ACC_RDONLY);
    file_->openAttribute("dimension").read(H5::PredType::NATIVE_INT, &dimension_);
    const H5::Group frames = file_->openGroup("frames");
    for (hsize_t i = 0; i < frames.getNumObjs(); ++i) steps_.push_back(std::stoll(frames.getObjnameByIdx(i)));
  } catch (const H5::Exception& e) {
    throw IoError(fmt::format("{}: cannot read frame file: {}", h5_file.string(), e.getDetailMsg()));
  }
  std::sort(steps_.begin(), steps_.end());
}

FrameReader::~FrameReader() = default;

Frame FrameReader::read(std::int64_t step) const {
  Frame frame;
  frame.step = step;
  const std::string name = fmt::format("frames/{:09d}", step);
  try {
    const H5::Group group = file_->openGroup(name);
    group.openAttribute("time").read(H5::PredType::NATIVE_DOUBLE, &frame.time);
    for (hsize_t i = 0; i < group.getNumObjs(); ++i) {
      const std::string field = group.getObjnameByIdx(i);
      const H5::DataSet dataset = group.openDataSet(field);
      const H5::DataSpace space = dataset.getSpace();
      hsize_t dims[2] = {0, 1};
      space.getSimpleExtentDims(dims);
      frame.count = dims[0];
      const std::size_t values = static_cast<std::size_t>(space.getSimpleExtentNpoints());
      if (field == "id") {
        frame.id.resize(values);
        if (values > 0) dataset.read(frame.id.data(), H5::PredType::NATIVE_UINT32);
        continue;
      }
      std::vector<double>& data = field == "position" ? frame.position : frame.fields[field];
      data.resize(values);
      if (values > 0) dataset.read(data.data(), H5::PredType::NATIVE_DOUBLE);
    }
  } catch (const H5::Exception& e) {
    throw IoError(fmt::format("{}: cannot read {}: {}", path_.string(), name, e.getDetailMsg()));
  }
  return frame;
}

}  // namespace ks
