#include "sweep/run_process.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>
#include <vector>

#include "io/io_error.h"
#include "log/log.h"

namespace ks {

RunProcess::RunProcess(const SweepMatrix& matrix, const SweepRun& run, const std::filesystem::path& run_dir,
                       int threads) {
  std::error_code error;
  std::filesystem::remove_all(run_dir, error);
  std::filesystem::create_directories(run_dir, error);
  if (error) throw IoError("cannot create " + run_dir.string() + ": " + error.message());
  const std::string log = (run_dir / "console.log").string();
  // The child execs /proc/self/exe, the very binary the sweep runs: a kickscope rebuilt while the sweep
  // goes on (its path then names another file) neither breaks nor mixes the sweep's runs.
  const std::string self = std::filesystem::read_symlink("/proc/self/exe").string();
  std::vector<std::string> args = {self,
                                   "run",
                                   matrix.case_file.string(),
                                   "--out",
                                   run_dir.string(),
                                   "--threads",
                                   std::to_string(threads),
                                   "--log-level",
                                   log_level_name(logging_settings().level)};
  for (const std::string& assignment : run.overrides) args.insert(args.end(), {"--set", assignment});
  std::vector<char*> argv;
  for (std::string& arg : args) argv.push_back(arg.data());
  argv.push_back(nullptr);

  const pid_t parent = getpid();
  start_ = std::chrono::steady_clock::now();
  pid_ = fork();
  if (pid_ < 0) throw IoError(std::string("cannot start a run: fork: ") + std::strerror(errno));
  if (pid_ == 0) {
    // In the child only async-signal-safe calls until exec; any failure ends it with 127, as a shell does.
    if (prctl(PR_SET_PDEATHSIG, SIGKILL) != 0 || getppid() != parent) _exit(127);
    const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd < 0 || dup2(fd, STDOUT_FILENO) < 0 || dup2(fd, STDERR_FILENO) < 0) _exit(127);
    const int null_input = open("/dev/null", O_RDONLY);
    if (null_input >= 0) dup2(null_input, STDIN_FILENO);
    execv("/proc/self/exe", argv.data());
    constexpr char kCannotStart[] =
        "kickscope sweep: cannot start kickscope run (exec /proc/self/exe failed)\n";
    [[maybe_unused]] const ssize_t written = write(STDERR_FILENO, kCannotStart, sizeof kCannotStart - 1);
    _exit(127);
  }
}

RunProcessOutcome RunProcess::outcome_of(int status) const {
  RunProcessOutcome outcome;
  outcome.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  if (WIFEXITED(status)) outcome.exit_code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) outcome.signal = WTERMSIG(status);
  return outcome;
}

std::optional<RunProcessOutcome> RunProcess::poll() {
  int status = 0;
  const pid_t done = waitpid(pid_, &status, WNOHANG);
  if (done == 0) return std::nullopt;
  if (done < 0) throw IoError(std::string("cannot wait for a run: ") + std::strerror(errno));
  return outcome_of(status);
}

RunProcessOutcome RunProcess::wait() {
  int status = 0;
  while (waitpid(pid_, &status, 0) < 0)
    if (errno != EINTR) throw IoError(std::string("cannot wait for a run: ") + std::strerror(errno));
  return outcome_of(status);
}

}  // namespace ks
