#pragma once
// The engine's error: bad input. A scene file, a --set override or any other input the engine validates
// (a sweep matrix, an expectation) that breaks a rule throws SceneError naming the JSON path, what was
// expected and what was found; the command line turns it into exit code 2.
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

namespace ks {

class SceneError : public std::runtime_error {
 public:
  SceneError(std::string path, std::string expected, std::string found)
      : std::runtime_error(path + ": expected " + expected + ", found " + found),
        path_(std::move(path)),
        expected_(std::move(expected)),
        found_(std::move(found)) {}
  const std::string& path() const { return path_; }
  const std::string& expected() const { return expected_; }
  const std::string& found() const { return found_; }

 private:
  std::string path_, expected_, found_;
};

// Throws SceneError(path, expected, found as JSON) unless `accepted`: the one check every input reader uses.
inline void require(bool accepted, const std::string& path, const std::string& expected,
                    const nlohmann::json& found) {
  if (!accepted) throw SceneError(path, expected, found.dump());
}

}  // namespace ks
