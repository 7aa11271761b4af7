#include "io/summary.h"

#include <fstream>
#include <system_error>

#include "io/io_error.h"

namespace ks {

void write_json_file(const std::filesystem::path& file, const nlohmann::json& value) {
  const std::filesystem::path temporary = file.string() + ".tmp";
  {
    std::ofstream out(temporary);
    if (!out) throw IoError("cannot write " + temporary.string());
    out << value.dump(2) << '\n';
    if (!out) throw IoError("write failed: " + temporary.string());
  }
  std::error_code error;
  std::filesystem::rename(temporary, file, error);
  if (error)
    throw IoError("cannot rename " + temporary.string() + " to " + file.string() + ": " + error.message());
}

}  // namespace ks
