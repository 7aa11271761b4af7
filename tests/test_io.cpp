// Output writers: HDF5 particle frames with their XDMF index, and per-step CSV series.
#include <H5Cpp.h>
#include <fmt/format.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "io/frames_hdf5.h"
#include "io/io_error.h"
#include "io/series_csv.h"

namespace {

namespace fs = std::filesystem;

// A fresh directory under the system temporary directory, removed with its contents at scope exit.
struct TempDir {
  fs::path path;
  TempDir() {
    std::random_device random;
    path = fs::temp_directory_path() / fmt::format("kickscope_test_io_{:08x}{:08x}", random(), random());
    if (!fs::create_directory(path)) throw std::runtime_error("temporary directory exists: " + path.string());
  }
  ~TempDir() {
    std::error_code ignored;
    fs::remove_all(path, ignored);
  }
};

std::string read_text(const fs::path& file) {
  std::ifstream in(file);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::size_t occurrences(const std::string& text, const std::string& needle) {
  std::size_t n = 0;
  for (auto at = text.find(needle); at != std::string::npos; at = text.find(needle, at + needle.size())) ++n;
  return n;
}

std::vector<std::string> split(const std::string& line, char separator) {
  std::vector<std::string> parts;
  std::istringstream in(line);
  for (std::string part; std::getline(in, part, separator);) parts.push_back(part);
  return parts;
}

template <class T>
struct Dataset {
  std::vector<hsize_t> dims;
  std::vector<T> values;
};

template <class T>
Dataset<T> read_dataset(const H5::H5File& file, const std::string& name, const H5::PredType& type) {
  const H5::DataSet dataset = file.openDataSet(name);
  const H5::DataSpace space = dataset.getSpace();
  Dataset<T> result;
  result.dims.resize(space.getSimpleExtentNdims());
  space.getSimpleExtentDims(result.dims.data());
  result.values.resize(space.getSimpleExtentNpoints());
  if (!result.values.empty()) dataset.read(result.values.data(), type);
  return result;
}

template <class T>
T read_attribute(const H5::H5Object& object, const std::string& name, const H5::PredType& type) {
  T value{};
  object.openAttribute(name).read(type, &value);
  return value;
}

// Values that differ per particle, component and frame, so a swapped index shows.
std::vector<double> field_values(std::size_t count, int components, int frame, double offset) {
  std::vector<double> values(count * components);
  for (std::size_t i = 0; i < values.size(); ++i) values[i] = offset + frame + 0.125 * static_cast<double>(i);
  return values;
}

}  // namespace

TEST_CASE("FrameWriter stores 2D frames as HDF5 groups and indexes every frame in the XDMF", "[io]") {
  const TempDir dir;
  const std::size_t count = 3;
  const std::int64_t steps[] = {0, 2, 10};
  const double times[] = {0.0, 0.25, 1.5};
  const std::vector<std::uint32_t> ids = {7, 3, 11};
  {
    ks::FrameWriter writer(dir.path, 2);
    for (int frame = 0; frame < 3; ++frame) {
      const auto position = field_values(count, 2, frame, 0.0);
      const auto velocity = field_values(count, 2, frame, 100.0);
      const auto pressure = field_values(count, 1, frame, 200.0);
      const auto stress = field_values(count, 4, frame, 300.0);
      writer.write(
          steps[frame], times[frame], count, position.data(), ids.data(),
          {{"velocity", 2, velocity.data()}, {"pressure", 1, pressure.data()}, {"stress", 4, stress.data()}});
    }
    CHECK(writer.frames_written() == 3);
  }

  const H5::H5File file((dir.path / "frames.h5").string(), H5F_ACC_RDONLY);
  CHECK(read_attribute<int>(file, "dimension", H5::PredType::NATIVE_INT) == 2);
  std::string format;
  file.openAttribute("format").read(file.openAttribute("format").getStrType(), format);
  CHECK(format == "kickscope-frames-1");

  for (int frame = 0; frame < 3; ++frame) {
    const std::string group_name = fmt::format("/frames/{:09d}", steps[frame]);
    INFO(group_name);
    const H5::Group group = file.openGroup(group_name);
    CHECK(read_attribute<std::int64_t>(group, "step", H5::PredType::NATIVE_INT64) == steps[frame]);
    CHECK(read_attribute<double>(group, "time", H5::PredType::NATIVE_DOUBLE) == times[frame]);

    const auto position = read_dataset<double>(file, group_name + "/position", H5::PredType::NATIVE_DOUBLE);
    CHECK(position.dims == std::vector<hsize_t>{count, 2});
    CHECK(position.values == field_values(count, 2, frame, 0.0));
    const auto id = read_dataset<std::uint32_t>(file, group_name + "/id", H5::PredType::NATIVE_UINT32);
    CHECK(id.dims == std::vector<hsize_t>{count});
    CHECK(id.values == ids);
    const auto velocity = read_dataset<double>(file, group_name + "/velocity", H5::PredType::NATIVE_DOUBLE);
    CHECK(velocity.dims == std::vector<hsize_t>{count, 2});
    CHECK(velocity.values == field_values(count, 2, frame, 100.0));
    const auto pressure = read_dataset<double>(file, group_name + "/pressure", H5::PredType::NATIVE_DOUBLE);
    CHECK(pressure.dims == std::vector<hsize_t>{count});
    CHECK(pressure.values == field_values(count, 1, frame, 200.0));
    const auto stress = read_dataset<double>(file, group_name + "/stress", H5::PredType::NATIVE_DOUBLE);
    CHECK(stress.dims == std::vector<hsize_t>{count, 4});
    CHECK(stress.values == field_values(count, 4, frame, 300.0));
  }

  // Frames of equal particle count share one vertex list.
  CHECK(file.openGroup("/connectivity").getNumObjs() == 1);
  const auto connectivity = read_dataset<std::uint32_t>(file, "/connectivity/3", H5::PredType::NATIVE_UINT32);
  CHECK(connectivity.values == std::vector<std::uint32_t>{0, 1, 2});

  const std::string xdmf = read_text(dir.path / "frames.xdmf");
  CHECK(occurrences(xdmf, R"(CollectionType="Temporal")") == 1);
  CHECK(occurrences(xdmf, R"(GridType="Uniform")") == 3);
  CHECK(occurrences(xdmf, "<Grid ") == 4);
  CHECK(occurrences(xdmf, "</Xdmf>") == 1);
  CHECK(occurrences(xdmf, R"(<Time Value="0.25"/>)") == 1);
  CHECK(occurrences(xdmf, R"(TopologyType="Polyvertex" NumberOfElements="3")") == 3);
  CHECK(occurrences(xdmf, "frames.h5:/connectivity/3</DataItem>") == 3);
  CHECK(occurrences(xdmf, R"(GeometryType="XY")") == 3);
  CHECK(occurrences(xdmf, "frames.h5:/frames/000000002/position</DataItem>") == 1);
  CHECK(occurrences(xdmf, "frames.h5:/frames/000000010/position</DataItem>") == 1);
  CHECK(occurrences(xdmf, R"(Name="id" AttributeType="Scalar")") == 3);
  CHECK(occurrences(xdmf,
                    R"(NumberType="UInt" Precision="4" Format="HDF">frames.h5:/frames/000000002/id<)") == 1);
  CHECK(occurrences(xdmf, R"(Name="velocity" AttributeType="Vector")") == 3);
  CHECK(occurrences(xdmf, R"(Name="pressure" AttributeType="Scalar")") == 3);
  CHECK(occurrences(xdmf, R"(Name="stress" AttributeType="Matrix")") == 3);
  CHECK_FALSE(fs::exists(dir.path / "frames.xdmf.tmp"));
}

TEST_CASE("FrameWriter in 3D keeps the XDMF index listing exactly the frames written so far", "[io]") {
  const TempDir dir;
  const std::vector<std::size_t> counts = {4, 2, 0};  // particles may leave the domain
  const std::vector<std::uint32_t> ids = {0, 1, 2, 3};
  ks::FrameWriter writer(dir.path, 3);
  CHECK(occurrences(read_text(dir.path / "frames.xdmf"), R"(GridType="Uniform")") == 0);
  for (int frame = 0; frame < 3; ++frame) {
    const auto position = field_values(counts[frame], 3, frame, 0.0);
    const auto velocity = field_values(counts[frame], 3, frame, 10.0);
    writer.write(frame, 0.5 * frame, counts[frame], position.data(), ids.data(),
                 {{"velocity", 3, velocity.data()}});
    const std::string xdmf = read_text(dir.path / "frames.xdmf");
    CHECK(occurrences(xdmf, R"(GridType="Uniform")") == writer.frames_written());
    CHECK(occurrences(xdmf, R"(GeometryType="XYZ")") == writer.frames_written());
    CHECK(occurrences(xdmf, R"(Name="velocity" AttributeType="Vector")") == writer.frames_written());
    CHECK(occurrences(xdmf, fmt::format(R"(NumberOfElements="{}")", counts[frame])) >= 1);
  }

  const H5::H5File file((dir.path / "frames.h5").string(), H5F_ACC_RDONLY);
  CHECK(read_attribute<int>(file, "dimension", H5::PredType::NATIVE_INT) == 3);
  for (int frame = 0; frame < 3; ++frame) {
    const std::string group_name = fmt::format("/frames/{:09d}", frame);
    INFO(group_name);
    const auto position = read_dataset<double>(file, group_name + "/position", H5::PredType::NATIVE_DOUBLE);
    CHECK(position.dims == std::vector<hsize_t>{counts[frame], 3});
    CHECK(position.values == field_values(counts[frame], 3, frame, 0.0));
    const auto velocity = read_dataset<double>(file, group_name + "/velocity", H5::PredType::NATIVE_DOUBLE);
    CHECK(velocity.dims == std::vector<hsize_t>{counts[frame], 3});
    CHECK(read_attribute<double>(file.openGroup(group_name), "time", H5::PredType::NATIVE_DOUBLE) ==
          0.5 * frame);
    const auto connectivity = read_dataset<std::uint32_t>(
        file, fmt::format("/connectivity/{}", counts[frame]), H5::PredType::NATIVE_UINT32);
    CHECK(connectivity.dims == std::vector<hsize_t>{counts[frame]});
  }
}

TEST_CASE("Frames written before a run dies stay readable, and the index lists them", "[io]") {
  const TempDir dir;
  const int frames = 3;
  const std::size_t count = 4;
  const std::vector<std::uint32_t> ids(count, 0);
  const pid_t child = fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    try {
      ks::FrameWriter writer(dir.path, 2);
      for (int frame = 0; frame < frames; ++frame) {
        const auto position = field_values(count, 2, frame, 0.0);
        writer.write(frame, 0.1 * frame, count, position.data(), ids.data(),
                     {{"pressure", 1, position.data()}});
      }
      std::_Exit(0);  // while the writer is alive: the HDF5 file is never closed, as in a crash
    } catch (...) {
      std::_Exit(1);
    }
  }
  int status = 0;
  REQUIRE(waitpid(child, &status, 0) == child);
  REQUIRE(WIFEXITED(status));
  REQUIRE(WEXITSTATUS(status) == 0);

  const H5::H5File file((dir.path / "frames.h5").string(), H5F_ACC_RDONLY);
  CHECK(file.openGroup("/frames").getNumObjs() == frames);
  CHECK(read_dataset<double>(file, fmt::format("/frames/{:09d}/position", frames - 1),
                             H5::PredType::NATIVE_DOUBLE)
            .values == field_values(count, 2, frames - 1, 0.0));
  CHECK(occurrences(read_text(dir.path / "frames.xdmf"), R"(GridType="Uniform")") == frames);
}

TEST_CASE("FrameWriter reports an unusable directory, a repeated step and a bad dimension", "[io]") {
  H5::Exception::dontPrint();  // the failures below are expected; keep HDF5's error stack off the log
  const TempDir dir;
  REQUIRE_THROWS_WITH(ks::FrameWriter(dir.path / "missing", 2), Catch::Contains("missing/frames.h5"));
  REQUIRE_THROWS_AS(ks::FrameWriter(dir.path, 4), std::invalid_argument);

  ks::FrameWriter writer(dir.path, 2);
  const std::vector<double> position = {0.0, 1.0};
  const std::uint32_t id = 0;
  writer.write(5, 0.1, 1, position.data(), &id, {});
  REQUIRE_THROWS_AS(writer.write(5, 0.2, 1, position.data(), &id, {}), ks::IoError);
  CHECK(writer.frames_written() == 1);
  CHECK(occurrences(read_text(dir.path / "frames.xdmf"), R"(GridType="Uniform")") == 1);
  REQUIRE_THROWS_AS(writer.write(6, 0.2, 1, position.data(), &id, {{"bad", 0, position.data()}}),
                    std::invalid_argument);
}

TEST_CASE("SeriesWriter writes a header and rows whose doubles parse back exactly", "[io]") {
  const TempDir dir;
  const fs::path file = dir.path / "series.csv";
  const std::vector<double> values = {0.1, 1e-300, 1.0 / 3.0, 123456789.0, -2.5e300};
  {
    ks::SeriesWriter series(file, {"time", "tiny", "third", "step", "energy"});
    series.row(values, "0123456789abcdef");
    series.row({0.0, 0.0, 0.0, 0.0, 0.0}, "fedcba9876543210");
    series.flush();
  }

  std::ifstream in(file);
  std::string header;
  std::string first;
  std::string second;
  std::string extra;
  REQUIRE(std::getline(in, header));
  REQUIRE(std::getline(in, first));
  REQUIRE(std::getline(in, second));
  CHECK_FALSE(std::getline(in, extra));
  CHECK(header == "time,tiny,third,step,energy,state_hash");

  const auto fields = split(first, ',');
  REQUIRE(fields.size() == values.size() + 1);
  for (std::size_t i = 0; i < values.size(); ++i) {
    INFO(fields[i]);
    CHECK(std::strtod(fields[i].c_str(), nullptr) == values[i]);
  }
  CHECK(fields[3] == "123456789");  // integer-valued columns stay readable
  CHECK(fields.back() == "0123456789abcdef");
  CHECK(split(second, ',').back() == "fedcba9876543210");
}

TEST_CASE("SeriesWriter rejects a row of the wrong width, a bad column name and an unusable path", "[io]") {
  const TempDir dir;
  ks::SeriesWriter series(dir.path / "series.csv", {"a", "b"});
  CHECK_THROWS_AS(series.row({1.0}, "0000000000000000"), std::invalid_argument);
  CHECK_THROWS_AS(series.row({1.0, 2.0, 3.0}, "0000000000000000"), std::invalid_argument);
  CHECK_THROWS_AS(ks::SeriesWriter(dir.path / "other.csv", {"a,b"}), std::invalid_argument);
  CHECK_THROWS_WITH(ks::SeriesWriter(dir.path / "missing" / "series.csv", {"a"}),
                    Catch::Contains("missing/series.csv"));
}
