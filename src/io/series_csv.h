#pragma once
// Per-step series (probe values, energies, ...) as CSV: one row per step, the state hash in the last column.
#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace ks {

class SeriesWriter {
 public:
  // Creates (truncates) the file and writes the header: the given column names, then `state_hash`.
  // A name with a comma, quote or newline is a std::invalid_argument.
  SeriesWriter(const std::filesystem::path& file, std::vector<std::string> columns);
  // Continues `file` (a resumed run): it must exist and have this header; rows after `last_step` (the
  // first column) are dropped, and so is a last line cut short by a killed run; new rows are appended.
  // Throws IoError (also for a damaged row at or before last_step).
  SeriesWriter(const std::filesystem::path& file, std::vector<std::string> columns, double last_step);
  // Flushes, but cannot report a failure: call flush() first where a lost tail matters.
  ~SeriesWriter();

  // One row; values.size() must equal the number of given columns (else std::invalid_argument).
  // Doubles are written in their shortest form that parses back bit-exact; hash_hex (the
  // 16 hex digits of the state hash) is written verbatim.
  void row(const std::vector<double>& values, const std::string& hash_hex);
  void flush();
  // The file (a checkpoint is written only once the rows before it are flushed and synced to the disk:
  // io/atomic_file.h's sync_file).
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  std::size_t value_columns_;
  std::ofstream out_;
  fmt::memory_buffer line_;  // reused by every row, so that row() allocates nothing in steady state
};

}  // namespace ks
