#pragma once
// Small helpers shared by the verification tests.
#include <omp.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace ks_test {

// A folder name of its own for this test process: test processes may run side by side (ctest -j, two
// checkouts on one machine), and a fixed name would let one delete what another is writing.
inline std::string unique_name(const std::string& name) {
  return name + "-" + std::to_string(static_cast<long>(getpid()));
}

// A folder of its own under the system's temporary folder (unique_name), removed with its contents.
struct TemporaryFolder {
  std::filesystem::path path;
  explicit TemporaryFolder(const std::string& name)
      : path(std::filesystem::temp_directory_path() / unique_name(name)) {
    std::filesystem::remove_all(path);
    std::filesystem::create_directories(path);
  }
  ~TemporaryFolder() { std::filesystem::remove_all(path); }
  TemporaryFolder(const TemporaryFolder&) = delete;
  TemporaryFolder& operator=(const TemporaryFolder&) = delete;
};

inline std::string read_text(const std::filesystem::path& file) {
  std::ifstream stream(file);
  return {std::istreambuf_iterator<char>(stream), std::istreambuf_iterator<char>()};
}

// `text` as one word for /bin/sh: in single quotes, a quote inside written as '\''.
inline std::string shell_quoted(const std::string& text) {
  std::string quoted = "'";
  for (const char c : text) {
    if (c == '\'')
      quoted += "'\\''";
    else
      quoted += c;
  }
  quoted += '\'';
  return quoted;
}

inline std::string case_path(const std::string& name) {
  return std::string(KICKSCOPE_SOURCE_DIR) + "/cases/" + name + ".json";
}

// Runs a small physics test on one thread: ctest runs test cases side by side on CI's two cores, where
// OpenMP teams compete for cores, and the trajectory does not depend on the thread count
// (test_determinism.cpp), so one thread loses no coverage.
class SingleThread {
 public:
  SingleThread() : previous_(omp_get_max_threads()) { omp_set_num_threads(1); }
  ~SingleThread() { omp_set_num_threads(previous_); }
  SingleThread(const SingleThread&) = delete;
  SingleThread& operator=(const SingleThread&) = delete;

 private:
  int previous_;
};

}  // namespace ks_test
