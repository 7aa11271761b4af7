// Checkpoints (io/checkpoint_hdf5.h): a run restored from one continues bit for bit; a damaged one is
// refused with a message naming it; the run loop keeps a ring of them.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "engine/scene/scene.h"
#include "engine/simulation/simulation.h"
#include "engine/state/state_hash.h"
#include "io/checkpoint_hdf5.h"
#include "io/checkpoint_xdmf.h"
#include "io/io_error.h"
#include "run/run_case.h"
#include "support.h"

namespace {

using ks_test::case_path;
namespace fs = std::filesystem;

using ks_test::TemporaryFolder;

ks::Checkpoint<2> checkpoint_of(const ks::Simulation<2>& sim) {
  return {sim.particles(),
          sim.clock(),
          sim.dissipated_energy(),
          1.0,
          sim.resorts(),
          ks::hash_hex(sim.state_hash()),
          sim.scene().resolved,
          KICKSCOPE_VERSION,
          {}};
}

}  // namespace

TEST_CASE("a simulation restored from a checkpoint continues with the straight run's hashes",
          "[checkpoint]") {
  ks_test::SingleThread one;
  TemporaryFolder folder("kickscope-checkpoint-restore");
  // Viscous APIC tracking J; inviscid FLIP with USF tracking F (sort interval 7: the checkpoint falls
  // between re-sorts).
  for (const auto& overrides : std::vector<std::vector<std::string>>{
           {},
           {"materials.water.viscosity=0", "solver.transfer=flip", "solver.scheme=usf",
            "solver.deformation=F", "solver.sort_interval=7"}}) {
    const ks::Scene scene = ks::load_scene(case_path("dam_break"), overrides);
    ks::Simulation<2> straight(scene);
    for (int s = 0; s < 150; ++s) straight.step();
    const fs::path file = folder.path / ks::checkpoint_name(straight.clock().step);
    ks::write_checkpoint(file, checkpoint_of(straight));
    CHECK_FALSE(fs::exists(file.string() + ".tmp"));

    ks::Checkpoint<2> read = ks::read_checkpoint<2>(file);
    CHECK(read.clock.step == 150);
    CHECK(read.scene == scene.resolved);
    ks::Simulation<2> resumed(ks::parse_scene(read.scene, {}, "resumed"));
    resumed.restore(std::move(read.particles), read.clock, read.dissipated_energy, read.resorts);
    REQUIRE(resumed.state_hash() == straight.state_hash());
    CHECK(resumed.dissipated_energy() == straight.dissipated_energy());
    for (int s = 0; s < 200; ++s) {
      straight.step();
      resumed.step();
      INFO("step " << straight.clock().step);
      REQUIRE(resumed.state_hash() == straight.state_hash());
    }
    CHECK(resumed.measures().total_energy() == straight.measures().total_energy());
  }
}

TEST_CASE("a damaged checkpoint is refused, naming the file", "[checkpoint]") {
  TemporaryFolder folder("kickscope-checkpoint-damaged");
  ks_test::SingleThread one;
  ks::Simulation<2> sim(ks::load_scene(case_path("column_oscillation")));
  for (int s = 0; s < 20; ++s) sim.step();
  const fs::path good = folder.path / "good.h5";
  ks::write_checkpoint(good, checkpoint_of(sim));
  const auto size = fs::file_size(good);

  const fs::path truncated = folder.path / "truncated.h5";
  fs::copy_file(good, truncated);
  fs::resize_file(truncated, size / 2);
  CHECK_THROWS_WITH(ks::read_checkpoint<2>(truncated), Catch::Contains("truncated.h5"));

  // One byte of the particle data changed: HDF5 reads it, the state hash does not match.
  std::vector<char> bytes(size);
  std::ifstream(good, std::ios::binary).read(bytes.data(), static_cast<std::streamsize>(size));
  const fs::path flipped = folder.path / "flipped.h5";
  bool changed = false;
  for (int attempt = 0; attempt < 64 && !changed; ++attempt) {
    std::vector<char> copy = bytes;
    copy[size / 2 + attempt * 97] ^= 0x10;
    std::ofstream(flipped, std::ios::binary | std::ios::trunc)
        .write(copy.data(), static_cast<std::streamsize>(size));
    try {
      ks::read_checkpoint<2>(flipped);
    } catch (const ks::IoError& error) {
      changed = true;
      CHECK_THAT(error.what(), Catch::Contains("flipped.h5"));
    }
  }
  CHECK(changed);
  CHECK_THROWS_WITH(ks::read_checkpoint<3>(good), Catch::Contains("dimension"));
  CHECK_THROWS_AS(ks::read_checkpoint<2>(folder.path / "missing.h5"), ks::IoError);
}

TEST_CASE("a run keeps a ring of checkpoints, the newest ones", "[checkpoint]") {
  TemporaryFolder folder("kickscope-checkpoint-ring");
  const ks::Scene scene = ks::load_scene(case_path("column_oscillation"),
                                         {"output.checkpoint_interval=40", "output.checkpoints_kept=3",
                                          "output.frame_interval=0", "end_time=0.02"});
  const nlohmann::json summary =
      ks::run_case(scene, {.out_dir = folder.path, .case_name = "column", .threads = 1}).summary;
  const long steps = summary["steps"];
  const auto files = ks::list_checkpoints(folder.path / "checkpoints");
  REQUIRE(files.size() == 3);
  CHECK(summary["outputs"]["checkpoints"]["written"] == steps / 40);
  const long newest = steps / 40 * 40;
  CHECK(files.back().filename() == ks::checkpoint_name(newest));
  CHECK(files.front().filename() == ks::checkpoint_name(newest - 80));
  CHECK(ks::read_checkpoint<2>(files.back()).clock.step == newest);
  // Each kept checkpoint has its XDMF index, and the ring removed the others' with them.
  std::size_t indexes = 0;
  for (const auto& entry : fs::directory_iterator(folder.path / "checkpoints"))
    indexes += entry.path().extension() == ".xdmf";
  CHECK(indexes == files.size());
  for (const fs::path& file : files) CHECK(fs::exists(ks::checkpoint_xdmf_path(file)));
}

namespace {

// step -> state hash, from a run's series.csv.
std::vector<std::pair<long, std::string>> hash_column(const fs::path& series) {
  std::ifstream in(series);
  std::string line;
  std::getline(in, line);
  std::vector<std::pair<long, std::string>> rows;
  while (std::getline(in, line))
    rows.emplace_back(std::stol(line.substr(0, line.find(','))), line.substr(line.rfind(',') + 1));
  return rows;
}

}  // namespace

TEST_CASE("a run stopped and resumed has the straight run's state hash at every step", "[checkpoint]") {
  TemporaryFolder folder("kickscope-checkpoint-resume");
  for (const auto& variant : std::vector<std::vector<std::string>>{
           {}, {"solver.transfer=flip", "solver.kernel=bspline3", "solver.scheme=musl"}}) {
    std::vector<std::string> overrides = variant;
    for (const char* o : {"output.checkpoint_interval=300", "output.frame_interval=0", "end_time=0.1"})
      overrides.emplace_back(o);
    const ks::Scene scene = ks::load_scene(case_path("column_oscillation"), overrides);
    const fs::path straight = folder.path / "straight", stopped = folder.path / "stopped";
    fs::remove_all(straight), fs::remove_all(stopped);
    ks::run_case(scene, {.out_dir = straight, .case_name = "column", .threads = 1});
    std::vector<std::string> shorter = overrides;
    shorter.emplace_back("end_time=0.07");
    ks::run_case(ks::load_scene(case_path("column_oscillation"), shorter),
                 {.out_dir = stopped, .case_name = "column", .threads = 1});

    std::vector<std::string> skipped;
    const fs::path checkpoint = ks::newest_usable_checkpoint(stopped, skipped);
    CHECK(skipped.empty());
    const ks::Scene resumed_scene =
        ks::parse_scene(ks::checkpoint_scene(checkpoint), {"end_time=0.1"}, "resumed");
    const nlohmann::json summary =
        ks::run_case(resumed_scene, {stopped, "column", 2, false, checkpoint}).summary;
    CHECK(summary["resumed_from"]["step"].get<long>() > 0);
    const auto expected = hash_column(straight / "series.csv"), got = hash_column(stopped / "series.csv");
    REQUIRE(got.size() == expected.size());
    for (std::size_t k = 0; k < expected.size(); ++k) {
      INFO("step " << expected[k].first);
      REQUIRE(got[k] == expected[k]);
    }
  }
}

TEST_CASE("a resumed run's probes go on as if never stopped: the same series and events", "[checkpoint]") {
  TemporaryFolder folder("kickscope-checkpoint-probes");
  // dt four times the stable one: a kick at step 1777 (t = 1.10 s), after the checkpoint at 1500.
  const std::vector<std::string> overrides = {"solver.dt=0.00062", "output.checkpoint_interval=500",
                                              "output.frame_interval=0", "end_time=2"};
  const fs::path straight = folder.path / "straight", stopped = folder.path / "stopped";
  ks::run_case(ks::load_scene(case_path("dam_break"), overrides),
               {.out_dir = straight, .case_name = "dam", .threads = 2});
  std::vector<std::string> shorter = overrides;
  shorter.emplace_back("end_time=1.0");
  ks::run_case(ks::load_scene(case_path("dam_break"), shorter),
               {.out_dir = stopped, .case_name = "dam", .threads = 1});
  std::vector<std::string> skipped;
  const fs::path checkpoint = ks::newest_usable_checkpoint(stopped, skipped);
  REQUIRE(checkpoint.filename() == ks::checkpoint_name(1500));
  const nlohmann::json summary =
      ks::run_case(ks::parse_scene(ks::checkpoint_scene(checkpoint), {"end_time=2"}, "resumed"),
                   {stopped, "dam", 1, false, checkpoint})
          .summary;
  auto text = [](const fs::path& file) {
    std::ifstream in(file);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  CHECK(text(stopped / "series.csv") == text(straight / "series.csv"));  // every probe value, every step
  CHECK(text(stopped / "events.jsonl") == text(straight / "events.jsonl"));
  const nlohmann::json expected = nlohmann::json::parse(text(straight / "summary.json"));
  CHECK(summary["first_kick"] == expected["first_kick"]);
  CHECK(summary["events"] == expected["events"]);
  CHECK(summary["state_hash"] == expected["state_hash"]);
}

TEST_CASE("resuming skips a corrupt newest checkpoint and never starts over", "[checkpoint]") {
  TemporaryFolder folder("kickscope-checkpoint-fallback");
  const ks::Scene scene =
      ks::load_scene(case_path("column_oscillation"),
                     {"output.checkpoint_interval=100", "output.frame_interval=0", "end_time=0.03"});
  ks::run_case(scene, {.out_dir = folder.path, .case_name = "column", .threads = 1});
  auto files = ks::list_checkpoints(folder.path / "checkpoints");
  REQUIRE(files.size() >= 2);
  fs::resize_file(files.back(), fs::file_size(files.back()) / 3);  // as if killed while copying it
  std::vector<std::string> skipped;
  CHECK(ks::newest_usable_checkpoint(folder.path, skipped) == files[files.size() - 2]);
  REQUIRE(skipped.size() == 1);
  CHECK_THAT(skipped.front(), Catch::Contains(files.back().filename().string()));
  for (const fs::path& file : files) fs::remove(file);
  CHECK_THROWS_WITH(ks::newest_usable_checkpoint(folder.path, skipped), Catch::Contains("cannot resume"));
}

TEST_CASE("killing the process while it writes checkpoints leaves the ring usable", "[checkpoint]") {
  TemporaryFolder folder("kickscope-checkpoint-kill");
  ks_test::SingleThread one;
  const ks::Scene scene = ks::load_scene(case_path("dam_break"));
  ks::Simulation<2> sim(scene);
  sim.step();
  const ks::Checkpoint<2> checkpoint = checkpoint_of(sim);
  // Children write checkpoints back to back, each killed (SIGKILL) a different delay after its first one
  // is in place (a write takes as long as the disk's sync): somewhere in the middle of a write, a sync, a
  // rename, or between them.
  for (int child = 0; child < 8; ++child) {
    const pid_t pid = fork();
    REQUIRE(pid >= 0);
    if (pid == 0) {
      for (std::int64_t k = 0;; ++k)
        ks::write_checkpoint(folder.path / ks::checkpoint_name(100 * child + k % 3), checkpoint);
    }
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    while (!fs::exists(folder.path / ks::checkpoint_name(100 * child)) &&
           std::chrono::steady_clock::now() < deadline)
      usleep(200);
    usleep(7919 * child);
    kill(pid, SIGKILL);
    int status = 0;
    waitpid(pid, &status, 0);
    REQUIRE(WIFSIGNALED(status));
  }
  const auto files = ks::list_checkpoints(folder.path);
  REQUIRE_FALSE(files.empty());
  for (const fs::path& file : files) {
    INFO(file);
    CHECK(ks::read_checkpoint<2>(file).state_hash == checkpoint.state_hash);  // every named one is whole
  }
  std::vector<std::string> skipped;
  fs::create_directories(folder.path / "run" / "checkpoints");
  std::ofstream(folder.path / "run" / "scene.json") << scene.resolved.dump();  // the run's scene
  fs::copy_file(files.back(), folder.path / "run" / "checkpoints" / files.back().filename());
  CHECK(ks::newest_usable_checkpoint(folder.path / "run", skipped).filename() == files.back().filename());
}
