#pragma once
// Names from input data that become output paths (an expectation's name, a sweep run's name): each is one
// folder name inside the output folder it is joined to, so that no input can make a command write or
// clear anything outside --out.
#include <string>

namespace ks {

inline constexpr std::size_t kMaxOutputNameBytes = 200;  // file systems allow 255

// Throws SceneError at `json_path` unless `name` is one path component: 1 to kMaxOutputNameBytes bytes,
// not "." or "..", without '/', '\' or control characters.
void require_output_name(const std::string& name, const std::string& json_path);

}  // namespace ks
