#pragma once
// JSON read from outside the program (scene files, --set values, sweep matrices, expectations, and the
// files a run wrote when they are read back): one reader that bounds the nesting and refuses a key given
// twice. nlohmann's copy, dump and comparison recurse, so unbounded nesting would exhaust the stack; a
// second value for a key would silently win over the first.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

namespace ks {

inline constexpr int kMaxJsonDepth = 64;  // objects and arrays inside one another (a scene needs 4)

// Parses `text`. Throws SceneError whose path is `origin` (a file, "--set") followed by the JSON path
// where the text nests deeper than kMaxJsonDepth or gives a key twice, or is not JSON (then the error
// says `expected` was expected).
nlohmann::json parse_json(std::string_view text, const std::string& origin,
                          const std::string& expected = "JSON");

// parse_json of a regular file's text; SceneError naming the file when it cannot be read.
nlohmann::json read_json_file(const std::filesystem::path& file);

// Whether `text` is valid UTF-8, which every string of a JSON document must be.
bool valid_utf8(std::string_view text);

}  // namespace ks
