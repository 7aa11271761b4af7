#pragma once
#include <filesystem>
#include <nlohmann/json.hpp>

namespace ks {

// Writes JSON (indented) whole or not at all (io/atomic_file.h): readers never see a half-written
// summary. Throws IoError.
void write_json_file(const std::filesystem::path& file, const nlohmann::json& value);

}  // namespace ks
