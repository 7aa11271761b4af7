#pragma once
// The command line the benchmarks share: [--steps N] [--repeats R] [--set a.b=v ...] [--full] [--only TEXT]
// [--one-thread], and their median.
#include <algorithm>
#include <cstring>
#include <string>
#include <vector>

namespace ks_bench {

struct Options {
  int steps, repeats = 5;
  std::vector<std::string> overrides;
  bool full = false;  // --full: whole runs of the reference case rather than a window of steps
  std::string only;   // --only TEXT: just the variants whose name contains TEXT (profiling one scheme)
  bool one_thread = false;  // --one-thread: skip the two-thread runs (profiling the serial code)
};

inline Options parse_options(int argc, char** argv, int default_steps, int default_repeats = 5) {
  Options options{default_steps, default_repeats, {}, false, {}, false};
  for (int a = 1; a < argc; ++a) {
    if (!std::strcmp(argv[a], "--steps") && a + 1 < argc)
      options.steps = std::stoi(argv[++a]);
    else if (!std::strcmp(argv[a], "--repeats") && a + 1 < argc)
      options.repeats = std::stoi(argv[++a]);
    else if (!std::strcmp(argv[a], "--set") && a + 1 < argc)
      options.overrides.push_back(argv[++a]);
    else if (!std::strcmp(argv[a], "--full"))
      options.full = true;
    else if (!std::strcmp(argv[a], "--only") && a + 1 < argc)
      options.only = argv[++a];
    else if (!std::strcmp(argv[a], "--one-thread"))
      options.one_thread = true;
  }
  return options;
}

inline double median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  return values[values.size() / 2];
}

}  // namespace ks_bench
