#pragma once
// XDMF 3 documents over kickscope's HDF5 files, for ParaView's XDMF readers: each grid is a set of points
// (a polyvertex, one vertex a point) with attributes, and grids are gathered in temporal collections.
// The documents only point into the HDF5 files; they hold no data of their own.
#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>

namespace ks::xdmf {

// A dataset of an HDF5 file as a grid reads it: [count][components] (a 1-component field may be [count]),
// or one record of a [records][count][components] dataset when `records` > 0: the slab at `record`.
struct Array {
  std::string file;  // the HDF5 file's name, relative to the document
  std::string dataset;
  std::size_t count = 0;
  int components = 1;
  bool integer = false;  // a 32-bit integer type, else 64-bit floating point
  bool is_unsigned = false;
  std::size_t records = 0, record = 0;
};

// The DataItem reading `array` (a HyperSlab of one record, when the dataset holds several).
std::string data_item(const Array& array);

// An attribute on the points: scalar, vector (dimension components) or matrix (any other count).
std::string attribute(std::string_view name, const Array& array, int dimension);

// A grid of the points at `positions` ([count][dimension]) carrying `attributes` (attribute()s), with
// `time` (time_tag()) or nothing before them. `vertices` is the DataItem of its polyvertex: `count`
// integers, a permutation of 0..count-1 (one vertex a point); without it ParaView's XDMF 3 readers build
// no cells and draw nothing.
std::string point_grid(std::string_view name, std::string_view time, const Array& positions,
                       const std::string& vertices, int dimension, const std::string& attributes);

// A spatial collection of `grids` (point_grid()s) at `time`: several point sets at one time.
std::string spatial_collection(std::string_view name, std::string_view time, const std::string& grids);

// The tag that puts a grid of a temporal collection at `time`.
std::string time_tag(double time);

// The whole document around `grids`: one temporal collection named `name`.
std::string temporal_document(std::string_view name, const std::string& grids);

// Writes `text` to `file` whole or not at all (io/atomic_file.h), so a reader never sees part of it. Throws
// IoError.
void write_document(const std::filesystem::path& file, const std::string& text);

}  // namespace ks::xdmf
