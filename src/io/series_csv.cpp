#include "io/series_csv.h"

#include <fmt/ranges.h>

#include <algorithm>
#include <charconv>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>

#include "io/io_error.h"

namespace ks {

SeriesWriter::SeriesWriter(const std::filesystem::path& file, std::vector<std::string> columns)
    : path_(file), value_columns_(columns.size()) {
  columns.emplace_back("state_hash");
  for (const std::string& name : columns) {
    // Names are written unquoted, so a separator in one would shift every column after it.
    if (name.find_first_of(",\"\r\n") != std::string::npos) {
      throw std::invalid_argument(
          fmt::format("{}: column name '{}' contains a comma, quote or newline", path_.string(), name));
    }
  }
  out_.open(file, std::ios::trunc);
  out_ << fmt::format("{}\n", fmt::join(columns, ","));
  if (!out_) throw IoError(fmt::format("{}: cannot create series file", path_.string()));
}

SeriesWriter::SeriesWriter(const std::filesystem::path& file, std::vector<std::string> columns,
                           double last_step)
    : path_(file), value_columns_(columns.size()) {
  columns.emplace_back("state_hash");
  std::ifstream in(file, std::ios::binary);
  const std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  const std::string header = fmt::format("{}\n", fmt::join(columns, ","));
  if (!text.starts_with(header))
    throw IoError(fmt::format("{}: no series with this run's columns to continue", path_.string()));
  std::string kept = header;
  // Whole lines end in a newline; what follows the last one was cut short by a killed run.
  for (std::size_t at = header.size(), end; (end = text.find('\n', at)) != std::string::npos; at = end + 1) {
    const std::string_view line(text.data() + at, end - at);
    double step = 0.0;
    const auto [next, error] = std::from_chars(line.data(), line.data() + line.size(), step);
    const bool whole = error == std::errc() && next != line.data() + line.size() && *next == ',' &&
                       static_cast<std::size_t>(std::count(line.begin(), line.end(), ',')) == value_columns_;
    if (whole && step > last_step) break;
    if (!whole)
      throw IoError(fmt::format("{}: a damaged row before step {}: {}", path_.string(), last_step, line));
    kept.append(line).push_back('\n');
  }
  out_.open(file, std::ios::trunc);
  out_ << kept;
  if (!out_) throw IoError(fmt::format("{}: cannot rewrite series file", path_.string()));
}

SeriesWriter::~SeriesWriter() {
  out_.flush();
}

void SeriesWriter::row(const std::vector<double>& values, const std::string& hash_hex) {
  if (values.size() != value_columns_) {
    throw std::invalid_argument(
        fmt::format("{}: row has {} values, expected {}", path_.string(), values.size(), value_columns_));
  }
  line_.clear();
  auto out = fmt::appender(line_);
  for (const double value : values) out = fmt::format_to(out, "{},", value);
  fmt::format_to(out, "{}\n", hash_hex);
  out_.write(line_.data(), static_cast<std::streamsize>(line_.size()));
  if (!out_) throw IoError(fmt::format("{}: cannot write series row", path_.string()));
}

void SeriesWriter::flush() {
  out_.flush();
  if (!out_) throw IoError(fmt::format("{}: cannot flush series file", path_.string()));
}

}  // namespace ks
