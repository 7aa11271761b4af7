#include "engine/core/json_input.h"

#include <fmt/format.h>

#include <fstream>
#include <iterator>
#include <set>
#include <vector>

#include "engine/core/errors.h"

namespace ks {
namespace {

using nlohmann::json;

// Where the parser is: one entry per open object or array, with the key or index being read in it.
class JsonPosition {
 public:
  explicit JsonPosition(std::string origin) : origin_(std::move(origin)) {}

  bool operator()(int depth, json::parse_event_t event, json& parsed) {
    switch (event) {
      case json::parse_event_t::object_start:
      case json::parse_event_t::array_start:
        if (depth >= kMaxJsonDepth)
          throw SceneError(path(), fmt::format("JSON nested at most {} levels deep", kMaxJsonDepth),
                           "deeper nesting");
        open_.emplace_back().array = event == json::parse_event_t::array_start;
        break;
      case json::parse_event_t::key: {
        Open& object = open_.back();
        object.key = parsed.get<std::string>();
        object.has_key = true;
        if (!object.keys.insert(object.key).second)
          throw SceneError(path(), "each key once in an object", "the key a second time");
        break;
      }
      case json::parse_event_t::object_end:
      case json::parse_event_t::array_end:
        open_.pop_back();
        next_element();
        break;
      case json::parse_event_t::value:
        next_element();
        break;
    }
    return true;
  }

  // origin: json.path.of[the].value being read
  std::string path() const {
    std::string text;
    for (const Open& open : open_) {
      if (open.array)
        text += fmt::format("[{}]", open.index);
      else if (open.has_key)
        text += (text.empty() ? "" : ".") + open.key;
    }
    if (origin_.empty()) return text;
    return text.empty() ? origin_ : origin_ + ": " + text;
  }

 private:
  struct Open {
    bool array = false;
    std::size_t index = 0;       // an array's element being read
    bool has_key = false;        // an object's: whether a key was read yet
    std::string key;             // the key being read
    std::set<std::string> keys;  // the keys so far
  };
  void next_element() {
    if (!open_.empty() && open_.back().array) ++open_.back().index;
  }

  std::string origin_;
  std::vector<Open> open_;
};

}  // namespace

json parse_json(std::string_view text, const std::string& origin, const std::string& expected) {
  auto position = std::make_shared<JsonPosition>(origin);
  try {
    return json::parse(text.begin(), text.end(),
                       [position](int depth, json::parse_event_t event, json& parsed) {
                         return (*position)(depth, event, parsed);
                       });
  } catch (const json::exception& error) {
    throw SceneError(position->path(), expected, error.what());
  }
}

json read_json_file(const std::filesystem::path& file) {
  constexpr const char* kReadable = "a readable JSON file";
  std::error_code error;
  if (std::filesystem::is_directory(file, error)) throw SceneError(file.string(), kReadable, "a directory");
  std::ifstream stream(file);
  if (!stream) throw SceneError(file.string(), kReadable, "a file that cannot be opened");
  const std::string text{std::istreambuf_iterator<char>(stream), std::istreambuf_iterator<char>()};
  if (stream.bad()) throw SceneError(file.string(), kReadable, "a file that cannot be read");
  return parse_json(text, file.string(), kReadable);
}

bool valid_utf8(std::string_view text) {
  try {
    (void)json(std::string(text)).dump();
    return true;
  } catch (const json::type_error&) {
    return false;
  }
}

}  // namespace ks
