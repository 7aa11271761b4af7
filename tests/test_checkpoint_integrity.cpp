// Checkpoints against damage and kills (docs/files.md "checkpoints"): the digest covers every byte, so a
// changed byte anywhere is refused and a resume falls back to the intact checkpoint before it; a
// checkpoint of another scene is refused; the series and events up to a checkpoint are on the disk
// before it is, so a run killed after it resumes with all of them.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <thread>
#include <vector>

#include "engine/scene/scene.h"
#include "io/checkpoint_hdf5.h"
#include "io/io_error.h"
#include "run/run_case.h"
#include "support.h"

namespace {

namespace fs = std::filesystem;
using ks_test::case_path;
using ks_test::read_text;
using ks_test::TemporaryFolder;

// A run of the column with its probes, checkpoints every 20 steps.
fs::path column_run(const fs::path& dir, const std::vector<std::string>& more = {}) {
  std::vector<std::string> overrides = {"output.checkpoint_interval=20", "output.frame_interval=0",
                                        "end_time=0.01"};
  overrides.insert(overrides.end(), more.begin(), more.end());
  ks::run_case(ks::load_scene(case_path("column_oscillation"), overrides),
               {.out_dir = dir, .case_name = "column", .threads = 1});
  return dir;
}

std::string bytes_of(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_bytes(const fs::path& file, const std::string& bytes) {
  std::ofstream(file, std::ios::binary | std::ios::trunc) << bytes;
}

// `bytes` with the first digit after `marker` changed (a value of the stored JSON, still JSON).
std::string with_digit_changed(std::string bytes, const std::string& marker) {
  std::size_t at = bytes.find(marker);
  REQUIRE(at != std::string::npos);
  at = bytes.find_first_of("123456789", at + marker.size());
  bytes[at] = bytes[at] == '9' ? '8' : static_cast<char>(bytes[at] + 1);
  return bytes;
}

}  // namespace

TEST_CASE("a checkpoint with one changed byte in its scene or its probes' memory is refused",
          "[checkpoint][integrity]") {
  TemporaryFolder folder("kickscope-integrity-byte");
  const fs::path run = column_run(folder.path / "run");
  const fs::path newest = ks::list_checkpoints(run / "checkpoints").back();
  const std::string bytes = bytes_of(newest);
  for (const char* marker : {"\"K\":", "\"cell_size\":", "\"kick_detector\":"}) {
    INFO(marker);
    write_bytes(newest, with_digit_changed(bytes, marker));
    CHECK_THROWS_AS(ks::read_checkpoint<2>(newest), ks::CheckpointError);
  }
  write_bytes(newest, bytes);
  CHECK_NOTHROW(ks::read_checkpoint<2>(newest));
}

TEST_CASE("a resume passes over a checkpoint damaged anywhere to the intact one before it",
          "[checkpoint][integrity]") {
  TemporaryFolder folder("kickscope-integrity-fallback");
  const fs::path run = column_run(folder.path / "run");
  const std::vector<fs::path> files = ks::list_checkpoints(run / "checkpoints");
  REQUIRE(files.size() >= 2);
  const std::string bytes = bytes_of(files.back());
  // A byte set to 0xff, and a range zeroed, at places spread over the whole file (headers, sizes, data).
  for (std::size_t at = 0; at < bytes.size(); at += bytes.size() / 150 + 1) {
    for (const bool zero_range : {false, true}) {
      std::string damaged = bytes;
      if (zero_range)
        std::fill_n(damaged.begin() + at, std::min<std::size_t>(64, bytes.size() - at), '\0');
      else
        damaged[at] = static_cast<char>(damaged[at] == '\xff' ? 0 : 0xff);
      if (damaged == bytes) continue;
      write_bytes(files.back(), damaged);
      std::vector<std::string> skipped;
      INFO("byte " << at << (zero_range ? " (64 zeroed)" : " (0xff)"));
      CHECK(ks::newest_usable_checkpoint(run, skipped) == files[files.size() - 2]);
      CHECK(skipped.size() == 1);
    }
  }
}

TEST_CASE("a resume refuses a checkpoint of another scene than the run's", "[checkpoint][integrity]") {
  TemporaryFolder folder("kickscope-integrity-scene");
  const fs::path run = column_run(folder.path / "run");
  const fs::path other = column_run(folder.path / "other", {"materials.water.K=2e5"});
  const std::vector<fs::path> own = ks::list_checkpoints(run / "checkpoints");
  const fs::path foreign = run / "checkpoints" / ks::checkpoint_name(ks::checkpoint_step(own.back()) + 20);
  fs::copy_file(ks::list_checkpoints(other / "checkpoints").back(), foreign);
  std::vector<std::string> skipped;
  CHECK(ks::newest_usable_checkpoint(run, skipped) == own.back());
  REQUIRE(skipped.size() == 1);
  CHECK_THAT(skipped.front(), Catch::Contains("another scene than the run's") && Catch::Contains("/K"));
  CHECK_THROWS_WITH(ks::check_usable_checkpoint(run, foreign), Catch::Contains("another scene"));
}

TEST_CASE("a run killed after a checkpoint has every series row and event up to it on the disk",
          "[checkpoint][integrity]") {
  TemporaryFolder folder("kickscope-integrity-kill");
  const fs::path straight = folder.path / "straight", killed = folder.path / "killed";
  const std::vector<std::string> args = {KICKSCOPE_BINARY, "run", case_path("dam_break"), "--end-time", "0.25",
                                         "--set", "output.checkpoint_interval=100", "--set",
                                         "output.frame_interval=0", "--out"};
  auto start = [&](const fs::path& out) {
    const pid_t pid = fork();
    REQUIRE(pid >= 0);
    if (pid == 0) {
      std::vector<std::string> all = args;
      all.push_back(out.string());
      std::vector<char*> argv;
      for (std::string& arg : all) argv.push_back(arg.data());
      argv.push_back(nullptr);
      freopen("/dev/null", "w", stdout);
      execv(argv[0], argv.data());
      _exit(127);
    }
    return pid;
  };
  int status = 0;
  waitpid(start(straight), &status, 0);
  REQUIRE(WIFEXITED(status));
  REQUIRE(WEXITSTATUS(status) == 0);

  const pid_t pid = start(killed);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (!fs::exists(killed / "checkpoints" / ks::checkpoint_name(200)) &&
         std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  kill(pid, SIGKILL);
  waitpid(pid, &status, 0);
  const std::vector<fs::path> checkpoints = ks::list_checkpoints(killed / "checkpoints");
  REQUIRE_FALSE(checkpoints.empty());
  const std::int64_t last = ks::checkpoint_step(checkpoints.back());
  // Every row up to the newest checkpoint, as the straight run wrote it.
  const std::string expected = read_text(straight / "series.csv"), got = read_text(killed / "series.csv");
  std::string row_start = "\n";  // not operator+ on a literal, which GCC 12 warns of (-Wrestrict)
  row_start += std::to_string(last);
  row_start += ',';
  const std::size_t end_of_row = expected.find('\n', expected.find(row_start) + 1);
  REQUIRE(end_of_row != std::string::npos);
  CHECK(got.substr(0, end_of_row + 1) == expected.substr(0, end_of_row + 1));
  std::vector<std::string> skipped;
  const fs::path resumed = ks::newest_usable_checkpoint(killed, skipped);
  ks::run_case(ks::parse_scene(ks::checkpoint_scene(resumed), {}, "resumed"),
               {.out_dir = killed, .case_name = "dam", .threads = 1, .resume_from = resumed});
  CHECK(read_text(killed / "series.csv") == expected);
  CHECK(read_text(killed / "events.jsonl") == read_text(straight / "events.jsonl"));
}
