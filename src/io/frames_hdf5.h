#pragma once
// Particle frames for visualisation: DIR/frames.h5 holds one group per frame and DIR/frames.xdmf indexes
// them as a time series that ParaView opens directly.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace H5 {
class H5File;
}

namespace ks {

// One per-particle field of a frame; data holds count * components doubles, particle-major.
struct FrameField {
  std::string name;
  int components;
  const double* data;
};

// HDF5 layout: /frames/NNNNNNNNN (step, 9 digits) with datasets `position` (count x dimension), `id`
// (count) and one per field (count, or count x components), attributes `step` and `time`; root
// attributes `dimension` and `format`; /connectivity/N holds 0..N-1, the XDMF topology of every frame
// of N particles. Every frame is flushed and indexed as soon as it is written, so a run that dies keeps
// the frames it wrote readable.
class FrameWriter {
 public:
  // Creates (truncates) DIR/STEM.h5 and DIR/STEM.xdmf; DIR must exist. dimension is 2 or 3.
  FrameWriter(const std::filesystem::path& dir, int dimension, const std::string& stem = "frames");
  ~FrameWriter();

  // Appends one frame: positions (count * dimension doubles, particle-major), ids (count) and extra
  // fields. Steps must be distinct.
  void write(std::int64_t step, double time, std::size_t count, const double* positions,
             const std::uint32_t* ids, const std::vector<FrameField>& fields);

  std::size_t frames_written() const { return frames_written_; }

 private:
  void append_xdmf_grid(const std::string& frame, double time, std::size_t count,
                        const std::string& connectivity, const std::vector<FrameField>& fields);
  void write_xdmf() const;

  std::filesystem::path h5_path_, xdmf_path_;
  int dimension_;
  std::unique_ptr<H5::H5File> file_;
  std::string xdmf_grids_;  // the <Grid> element of every frame written, in order
  std::size_t frames_written_ = 0;
};

// One frame read back: positions (count x dimension doubles, particle-major) and every other floating-point
// field by name (count x its components).
struct Frame {
  std::int64_t step = 0;
  double time = 0.0;
  std::size_t count = 0;
  std::vector<double> position;
  std::vector<std::uint32_t> id;
  std::map<std::string, std::vector<double>> fields;
};

// Reads the frames a FrameWriter wrote (reports/, tests). Throws IoError naming the file.
class FrameReader {
 public:
  explicit FrameReader(const std::filesystem::path& h5_file);
  ~FrameReader();
  int dimension() const { return dimension_; }
  // The frames' steps, ascending.
  const std::vector<std::int64_t>& steps() const { return steps_; }
  Frame read(std::int64_t step) const;

 private:
  std::filesystem::path path_;
  std::unique_ptr<H5::H5File> file_;
  int dimension_ = 0;
  std::vector<std::int64_t> steps_;
};

}  // namespace ks
