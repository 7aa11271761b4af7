// Checkpoints against damage and kills (docs/files.md "checkpoints"): the digest covers every byte, so a
// changed byte anywhere is refused and a resume falls back to the intact checkpoint before it; a
// checkpoint of another scene, or of the older format, is refused saying so; the series and events up to
// a checkpoint are on the disk before it is, so a run killed after it resumes with all of them.
#include <H5Cpp.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "engine/scene/scene.h"
#include "engine/state/state_hash.h"
#include "io/checkpoint_hdf5.h"
#include "io/hdf5_attributes.h"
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

TEST_CASE("a checkpoint the digest and the state hash pass, of content no run writes, is refused, not run",
          "[checkpoint][integrity]") {
  TemporaryFolder folder("kickscope-integrity-content");
  const fs::path run = column_run(folder.path / "run");
  const fs::path newest = ks::list_checkpoints(run / "checkpoints").back();
  const ks::Checkpoint<2> original = ks::read_checkpoint<2>(newest);
  // Each change is written back by the writer with the state hash recomputed (unless it cannot be), as a
  // forged file or another kickscope's would be: only the reader's own checks stand in its way.
  struct Change {
    const char* what;
    std::function<void(ks::Checkpoint<2>&)> apply;
    bool rehash;
    const char* refusal;
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<Change> changes = {
      {"no positions", [](auto& c) { c.particles.position.clear(); }, false, "lacks one of the arrays"},
      {"an id twice", [](auto& c) { c.particles.id[1] = c.particles.id[0]; }, true, "/particles/id holds"},
      {"a step past any run", [](auto& c) { c.clock.step = std::numeric_limits<std::int64_t>::max(); }, true,
       "a clock no run has"},
      {"a position NaN", [&](auto& c) { c.particles.position[7][0] = nan; }, true,
       "a state no step can follow"},
      {"a scan array cut short", [](auto& c) { c.observers.arrays["scan.recent_speed2"].resize(5); }, true,
       "scan.recent_speed2: 5 values"},
      {"a cell outside the grid", [](auto& c) { c.observers.arrays["scan.previous_cell"][0] = 1e6; }, true,
       "scan.previous_cell: cell 1000000"},
      {"the kick detector's memory empty",
       [](auto& c) { c.observers.values["kick_detector"] = nlohmann::json::array(); }, true,
       "the probes' memory is not what they keep"},
  };
  for (const Change& change : changes) {
    INFO(change.what);
    ks::Checkpoint<2> checkpoint = original;
    change.apply(checkpoint);
    if (change.rehash)
      checkpoint.state_hash = ks::hash_hex(ks::hash_state(checkpoint.particles, checkpoint.clock));
    ks::write_checkpoint(newest, checkpoint);
    std::string refusal = "(resumed)";
    try {
      const ks::Scene scene = ks::parse_scene(ks::checkpoint_scene(newest), {"end_time=0.0095"}, "resumed");
      ks::run_case(
          scene,
          {.out_dir = run, .case_name = "column", .threads = 1, .resume_from = newest, .log_file = ""});
    } catch (const ks::CheckpointError& error) {
      refusal = error.what();
    }
    CHECK_THAT(refusal, Catch::StartsWith(newest.string() + ": ") && Catch::Contains(change.refusal));
  }
  ks::write_checkpoint(newest, original);
  CHECK_NOTHROW(ks::read_checkpoint<2>(newest));
}

TEST_CASE("a resume from checkpoints of the older format refuses them as such, naming the file",
          "[checkpoint][integrity]") {
  TemporaryFolder folder("kickscope-integrity-format1");
  const fs::path run = column_run(folder.path / "run");
  // Format 1 as the older kickscope wrote it: a bare HDF5 file, its format a root attribute.
  for (const fs::path& file : ks::list_checkpoints(run / "checkpoints")) {
    H5::H5File h5(file.string(), H5F_ACC_TRUNC);
    ks::write_string(h5, "format", "kickscope-checkpoint-1");
  }
  const fs::path newest = ks::list_checkpoints(run / "checkpoints").back();
  const std::string why = newest.string() +
                          ": a checkpoint of format kickscope-checkpoint-1, written by an older "
                          "kickscope, which this one does not read";
  CHECK_THROWS_WITH(ks::read_checkpoint<2>(newest), Catch::StartsWith(why));
  CHECK_THROWS_WITH(ks::check_usable_checkpoint(run, newest), Catch::StartsWith(why));
  std::vector<std::string> skipped;
  CHECK_THROWS_WITH(ks::newest_usable_checkpoint(run, skipped),
                    Catch::StartsWith("cannot resume (or replay): no usable checkpoint") &&
                        Catch::Contains("the newest refused: " + why));
  // The command's one error line says it too (the reasons of the others are not shown on the way).
  const fs::path log = folder.path / "console.log";
  const int status = std::system((ks_test::shell_quoted(KICKSCOPE_BINARY) + " run --resume " +
                                  ks_test::shell_quoted(run.string()) + " > " +
                                  ks_test::shell_quoted(log.string()) + " 2>&1")
                                     .c_str());
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 1);
  CHECK_THAT(read_text(log), Catch::Contains("[error] cannot resume") && Catch::Contains(why));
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
