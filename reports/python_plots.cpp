#include "reports/python_plots.h"

#include <fmt/format.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>

extern char** environ;

namespace ks {

namespace {

std::string python_interpreter() {
  if (const char* chosen = std::getenv("KICKSCOPE_PYTHON"); chosen && *chosen) return chosen;
  if (access("/usr/bin/python3", X_OK) == 0) return "/usr/bin/python3";
  return "python3";
}

// What the scripts exit with when matplotlib cannot be imported (reports/plots/plot_common.py).
constexpr int kNoMatplotlib = 3;

}  // namespace

void run_plot_script(const std::string& script, const std::vector<std::string>& arguments) {
  const std::string python = python_interpreter();
  const std::string path = std::string(KICKSCOPE_PLOTS_DIR) + "/" + script;
  std::vector<std::string> words = {python, path};
  words.insert(words.end(), arguments.begin(), arguments.end());
  std::vector<char*> argv;
  for (std::string& word : words) argv.push_back(word.data());
  argv.push_back(nullptr);
  pid_t child = 0;
  if (posix_spawnp(&child, python.c_str(), nullptr, nullptr, argv.data(), environ) != 0)
    throw PlotError(
        fmt::format("cannot start {} for {}: install python3 and python3-matplotlib "
                    "(scripts/install-deps.sh), or set KICKSCOPE_PYTHON",
                    python, script));
  int status = 0;
  while (waitpid(child, &status, 0) < 0) {
    if (errno != EINTR) throw PlotError(fmt::format("lost the plot script {}", script));
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return;
  if (WIFEXITED(status) && WEXITSTATUS(status) == kNoMatplotlib)
    throw PlotError(
        fmt::format("{} needs matplotlib for {}: install python3-matplotlib "
                    "(scripts/install-deps.sh), or set KICKSCOPE_PYTHON",
                    python, script));
  throw PlotError(fmt::format("plot script {} failed ({} {}); its message is above", path,
                              WIFEXITED(status) ? "exit code" : "signal",
                              WIFEXITED(status) ? WEXITSTATUS(status) : WTERMSIG(status)));
}

}  // namespace ks
