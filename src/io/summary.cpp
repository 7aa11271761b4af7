#include "io/summary.h"

#include "io/atomic_file.h"

namespace ks {

void write_json_file(const std::filesystem::path& file, const nlohmann::json& value) {
  write_file_atomically(file, value.dump(2) + '\n');
}

}  // namespace ks
