#include "io/output_path.h"

#include <fmt/format.h>

#include <algorithm>

#include "engine/core/errors.h"

namespace ks {

void require_output_name(const std::string& name, const std::string& json_path) {
  const bool plain = std::none_of(name.begin(), name.end(), [](char c) {
    const auto byte = static_cast<unsigned char>(c);
    return c == '/' || c == '\\' || byte < 0x20 || byte == 0x7f;
  });
  require(plain && !name.empty() && name.size() <= kMaxOutputNameBytes && name != "." && name != "..",
          json_path,
          fmt::format("a folder name inside the output folder (1 to {} bytes, not . or .., without / or \\)",
                      kMaxOutputNameBytes),
          name);
}

}  // namespace ks
