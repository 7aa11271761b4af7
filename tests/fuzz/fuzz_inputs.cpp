// A seeded mutation fuzzer over kickscope's inputs: `kickscope_fuzz TARGET SECONDS [SEED]`, TARGET one of
// scene, set, matrix, expectation, checkpoint. It starts from the shipped files (cases/, their --set
// paths, a checkpoint it writes), mutates them (bytes, JSON values, structure) and feeds each input to
// the reader (a checkpoint also to a resume). An input must be accepted or refused with the layer's error
// (SceneError, CheckpointError); any other exception, a crash, an input taking longer than kInputSeconds
// (a hang) or an allocation past the address-space limit (std::bad_alloc) fails the run. Accepted scenes
// of modest size are stepped. The same seed gives the same inputs. It prints the inputs tried and their
// outcomes.
#include <fmt/format.h>
#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "check/check.h"
#include "engine/core/errors.h"
#include "engine/core/json_input.h"
#include "engine/scene/scene.h"
#include "engine/scene/scene_limits.h"
#include "engine/simulation/simulation.h"
#include "engine/state/state_hash.h"
#include "io/checkpoint_hdf5.h"
#include "io/io_error.h"
#include "log/log.h"
#include "run/run_case.h"
#include "sweep/sweep_matrix.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr unsigned kInputSeconds = 20;         // one input's limit: past it, SIGALRM ends the process
constexpr rlim_t kAddressSpace = 6ull << 30;   // bytes: past them allocations fail (std::bad_alloc)
constexpr double kMaxSteppedParticles = 3e4;   // accepted scenes up to this size are stepped
constexpr int kSteps = 3;

std::string read_text(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_text(const fs::path& file, const std::string& text) {
  std::ofstream(file, std::ios::binary | std::ios::trunc) << text;
}

class Mutator {
 public:
  explicit Mutator(std::uint64_t seed) : random_(seed) {}

  std::size_t below(std::size_t n) { return n == 0 ? 0 : std::uniform_int_distribution<std::size_t>(0, n - 1)(random_); }
  bool chance(double p) { return std::bernoulli_distribution(p)(random_); }

  // Values that sit on the edges of the schema's rules, and some that no rule expects.
  json interesting_value() {
    static const std::vector<json> values = {
        0, -1, 1, 2, 0.5, 1.5, 1e-308, 5e-324, 1e308, -1e308, 1e9, 1e30, 2147483647, 2147483648LL,
        -2147483648LL, 4294967296LL, 46341, 1159, 1e-300, "", "cfl", "..", "/", "../../x", "a/b", "\u00e9",
        true, false, nullptr, json::array(), json::object(), json::array({0, 0}), json::array({1, 0.5}),
        json::array({0, 0, 0}), json::array({-1e308, 1e308}), json::object({{"x", 1}})};
    json value = values[below(values.size())];
    if (chance(0.05)) {
      for (int depth = 0; depth < 70; ++depth) value = json::array({value});
    }
    return value;
  }

  // A random subtree's place: pointers to every value of `document`.
  void pointers(const json& node, const std::string& at, std::vector<std::string>& out) {
    out.push_back(at);
    if (node.is_object())
      for (const auto& [key, value] : node.items()) pointers(value, at + "/" + key, out);
    if (node.is_array())
      for (std::size_t i = 0; i < node.size(); ++i) pointers(node[i], at + "/" + std::to_string(i), out);
  }

  // The document with one value replaced, removed, duplicated or added.
  json mutate_json(json document) {
    std::vector<std::string> all;
    pointers(document, "", all);
    const json::json_pointer at(all[below(all.size())]);
    switch (below(5)) {
      case 0:
      case 1:
        document[at] = interesting_value();
        break;
      case 2:
        if (!at.empty()) {
          json& parent = document[at.parent_pointer()];
          if (parent.is_array())
            parent.erase(std::stoul(at.back()));
          else
            parent.erase(at.back());
        }
        break;
      case 3:
        if (document[at].is_number()) document[at] = document[at].get<double>() * (chance(0.5) ? 1e6 : -1e-6);
        break;
      default: {
        const json::json_pointer from(all[below(all.size())]);
        if (document[at].is_object()) document[at]["unknown_" + std::to_string(below(3))] = document[from];
        if (document[at].is_array()) document[at].push_back(document[from]);
      }
    }
    return document;
  }

  // The text with bytes flipped, inserted, removed or repeated.
  std::string mutate_bytes(std::string text) {
    static const std::string tokens = "{}[],:\"\\0123456789.eE-+ \n\xff\xc3";
    const int edits = 1 + static_cast<int>(below(4));
    for (int k = 0; k < edits && !text.empty(); ++k) {
      const std::size_t at = below(text.size());
      switch (below(6)) {
        case 0:
          text[at] = static_cast<char>(text[at] ^ (1 << below(8)));
          break;
        case 1:
          text.insert(at, 1, tokens[below(tokens.size())]);
          break;
        case 2:
          text.erase(at, 1 + below(8));
          break;
        case 3:
          text.insert(at, text.substr(below(text.size()), below(64)));
          break;
        case 4:
          text.resize(at);
          break;
        default:
          text[at] = tokens[below(tokens.size())];
      }
    }
    return text;
  }

  // A JSON input: mostly value mutations of a seed (they pass the parser), else byte mutations.
  std::string mutate_document(const std::vector<json>& seeds) {
    json document = seeds[below(seeds.size())];
    const int rounds = 1 + static_cast<int>(below(3));
    for (int k = 0; k < rounds; ++k) document = mutate_json(std::move(document));
    std::string text = document.dump();
    if (chance(0.3)) text = mutate_bytes(std::move(text));
    if (chance(0.05)) text.insert(text.find('{') + 1, "\"name\": \"twice\", \"name\": \"again\", ");
    return text;
  }

  std::mt19937_64& engine() { return random_; }

 private:
  std::mt19937_64 random_;
};

// What became of the inputs.
struct Tally {
  std::map<std::string, long> outcomes;
  long inputs = 0;
  void count(const std::string& outcome) { ++outcomes[outcome]; }
};

// Steps an accepted scene a few times when it is small enough, so that what validation lets through is
// shown to run.
void step_scene(const ks::Scene& scene, Tally& tally) {
  double particles = 0.0;
  for (const ks::BodySpec& body : scene.bodies) {
    double count = 1.0;
    for (const double c : ks::lattice_counts(scene, body)) count *= c;
    particles += count;
  }
  if (particles > kMaxSteppedParticles) {
    tally.count("accepted, too large to step");
    return;
  }
  auto run = [&](auto& sim) {
    // As a run does: no step after one that left the state unusable (non-finite, outside the domain).
    for (int s = 0; s < kSteps && !sim.reached_end_time() && !sim.measures().state_unusable; ++s) sim.step();
  };
  try {
    if (scene.dimension == 3) {
      ks::Simulation<3> sim(scene);
      run(sim);
    } else {
      ks::Simulation<2> sim(scene);
      run(sim);
    }
    tally.count("accepted and stepped");
  } catch (const ks::SceneError&) {
    tally.count("refused at the first step (SceneError)");
  }
}

std::vector<json> case_seeds(const fs::path& source) {
  std::vector<json> seeds;
  for (const char* name : {"dam_break", "still_water", "column_oscillation", "martin_moyce"})
    seeds.push_back(ks::read_json_file(source / "cases" / (std::string(name) + ".json")));
  json three_d = seeds.back();
  three_d["domain"] = {{"size", {0.1, 0.1, 0.2}}, {"cell_size", 0.02}};
  three_d["bodies"] = {{{"material", "water"}, {"min", {0, 0, 0}}, {"max", {0.06, 0.06, 0.1}}}};
  three_d.erase("reference");
  three_d.erase("gravity");
  seeds.push_back(three_d);
  return seeds;
}

std::vector<json> folder_seeds(const fs::path& folder) {
  std::vector<json> seeds;
  for (const auto& entry : fs::directory_iterator(folder)) seeds.push_back(ks::read_json_file(entry.path()));
  std::sort(seeds.begin(), seeds.end());  // the directory's order is the file system's
  return seeds;
}

// A --set assignment: a path of the resolved scene (or a mangled one) and a value as text.
std::string assignment(Mutator& mutator, const std::vector<std::string>& paths) {
  std::string path = paths[mutator.below(paths.size())];
  if (mutator.chance(0.1)) path = mutator.mutate_bytes(path);
  if (mutator.chance(0.02)) path = std::string(300 + mutator.below(30000), 'a');
  std::string value = mutator.interesting_value().dump();
  if (mutator.chance(0.3)) value = mutator.mutate_bytes(value);
  if (mutator.chance(0.1)) value = "gimp";
  return path + "=" + value;
}

// Scene field paths as --set writes them: dots, and [i] for array elements.
void set_paths(const json& node, const std::string& at, std::vector<std::string>& out) {
  if (!at.empty()) out.push_back(at);
  if (node.is_object())
    for (const auto& [key, value] : node.items()) set_paths(value, at.empty() ? key : at + "." + key, out);
  if (node.is_array())
    for (std::size_t i = 0; i < node.size(); ++i) set_paths(node[i], at + "[" + std::to_string(i) + "]", out);
}

using Target = std::function<void(Mutator&, Tally&)>;

// The scene and --set targets write each input to WORK/input before they feed it: a crash leaves it there.
Target scene_target(const fs::path& source, const fs::path& work) {
  auto seeds = std::make_shared<std::vector<json>>(case_seeds(source));
  return [seeds, work](Mutator& mutator, Tally& tally) {
    const std::string text = mutator.mutate_document(*seeds);
    write_text(work / "input", text);
    try {
      step_scene(ks::parse_scene(ks::parse_json(text, "fuzz"), {}, "fuzz"), tally);
    } catch (const ks::SceneError&) {
      tally.count("refused (SceneError)");
    }
  };
}

Target set_target(const fs::path& source, const fs::path& work) {
  auto base = std::make_shared<json>(ks::read_json_file(source / "cases" / "dam_break.json"));
  auto paths = std::make_shared<std::vector<std::string>>();
  set_paths(ks::parse_scene(*base, {}, "dam_break").resolved, "", *paths);
  return [base, paths, work](Mutator& mutator, Tally& tally) {
    std::vector<std::string> overrides;
    const std::size_t count = 1 + mutator.below(3);
    for (std::size_t k = 0; k < count; ++k) overrides.push_back(assignment(mutator, *paths));
    std::string text;  // one assignment a line (they need not be UTF-8, so not as JSON)
    for (const std::string& assignment : overrides) text += assignment + "\n";
    write_text(work / "input", text);
    try {
      step_scene(ks::parse_scene(*base, overrides, "fuzz"), tally);
    } catch (const ks::SceneError&) {
      tally.count("refused (SceneError)");
    }
  };
}

// The matrix and expectation targets read files whose `case` is relative to them: a copy of cases/
// in the work folder keeps the seeds' "../dam_break.json" valid.
Target file_target(const fs::path& source, const fs::path& work, const std::string& folder,
                   std::function<void(const fs::path&)> read) {
  fs::create_directories(work / folder);
  for (const auto& entry : fs::directory_iterator(source / "cases"))
    if (entry.is_regular_file()) fs::copy_file(entry.path(), work / entry.path().filename(), fs::copy_options::overwrite_existing);
  auto seeds = std::make_shared<std::vector<json>>(folder_seeds(source / "cases" / folder));
  const fs::path file = work / folder / "fuzz.json";
  return [seeds, file, read](Mutator& mutator, Tally& tally) {
    write_text(file, mutator.mutate_document(*seeds));
    try {
      read(file);
      tally.count("accepted");
    } catch (const ks::SceneError&) {
      tally.count("refused (SceneError)");
    }
  };
}

// The checkpoint target feeds the reader three classes of input, drawn in turn:
//   stale digest   the file's bytes damaged, its header as it was: the digest must refuse it;
//   sealed bytes   the HDF5 image's bytes damaged, then the header rewritten for them (checkpoint_header,
//                  as the writer does): HDF5 and the reader parse a damaged image that passes the digest;
//   sealed content the checkpoint read, a field of it changed (the scene's JSON, the probes' memory, a
//                  particle array's size or values, the clock, the state hash), and written back by
//                  write_checkpoint, mostly with the state hash recomputed for the changed particles, so
//                  that what follows the digest (the scene comparison, the probes' loading, the run) sees
//                  content no run wrote.
// A sealed input is resumed as `kickscope run --resume DIR` does, for a step or two past its checkpoint:
// refused (CheckpointError, SceneError), fallen back to the intact checkpoint before it, or run.
class CheckpointTarget {
 public:
  CheckpointTarget(const fs::path& source, const fs::path& work)
      : run_(work / "run"), resume_(work / "resume") {
    ks::run_case(
        ks::load_scene(source / "cases" / "column_oscillation.json",
                       {"output.checkpoint_interval=20", "output.frame_interval=0", "end_time=0.01"}),
        {.out_dir = run_, .case_name = "column", .threads = 1, .log_file = ""});
    const std::vector<fs::path> files = ks::list_checkpoints(run_ / "checkpoints");
    newest_ = files.back();
    older_ = files[files.size() - 2];
    bytes_ = read_text(newest_);
    checkpoint_ = ks::read_checkpoint<2>(newest_);
  }

  void operator()(Mutator& mutator, Tally& tally) {
    switch (mutator.below(3)) {
      case 0:
        stale_digest(mutator, tally);
        break;
      case 1: {
        const std::size_t header = ks::checkpoint_header_bytes;
        const std::string image = damaged(mutator, bytes_.substr(header));
        resume(ks::checkpoint_header(image) + image, "sealed bytes", tally);
        break;
      }
      default:
        sealed_content(mutator, tally);
    }
  }

 private:
  // `bytes` with a range zeroed or set to 0xff, or bits flipped, and sometimes cut short.
  static std::string damaged(Mutator& mutator, std::string bytes) {
    if (mutator.chance(0.2)) {
      const std::size_t at = mutator.below(bytes.size());
      std::fill_n(bytes.begin() + at, std::min<std::size_t>(1 + mutator.below(4096), bytes.size() - at),
                  mutator.chance(0.5) ? '\0' : '\xff');
    } else {
      for (std::size_t k = 1 + mutator.below(8); k > 0; --k)
        bytes[mutator.below(bytes.size())] ^= static_cast<char>(1 << mutator.below(8));
    }
    if (mutator.chance(0.1)) bytes.resize(mutator.below(bytes.size()));
    return bytes;
  }

  void stale_digest(Mutator& mutator, Tally& tally) {
    const std::string bytes = damaged(mutator, bytes_);
    const fs::path file = run_ / "checkpoints" / ks::checkpoint_name(ks::checkpoint_step(newest_) + 1000);
    write_text(file, bytes);
    try {
      ks::check_usable_checkpoint(run_, file);
      tally.count(bytes == bytes_ ? "stale digest: accepted (unchanged)" : "stale digest: ACCEPTED DAMAGED");
    } catch (const ks::CheckpointError&) {
      tally.count("stale digest: refused (CheckpointError)");
    }
    fs::remove(file);
  }

  // One field of the checkpoint changed; the state hash mostly recomputed for what was changed.
  void sealed_content(Mutator& mutator, Tally& tally) {
    ks::Checkpoint<2> checkpoint = checkpoint_;
    for (std::size_t k = 1 + mutator.below(2); k > 0; --k) {
      switch (mutator.below(10)) {
        case 0:  // the scene, anywhere (a resume compares all of it but end_time and probes.policy)
          checkpoint.scene = mutator.mutate_json(std::move(checkpoint.scene));
          break;
        case 1:  // the keys a resume may change
          if (!checkpoint.scene.is_object()) break;
          if (mutator.chance(0.5))
            checkpoint.scene["end_time"] = mutator.interesting_value();
          else if (checkpoint.scene["probes"].is_object())
            checkpoint.scene["probes"]["policy"] = mutator.interesting_value();
          break;
        case 2:
        case 3:  // the probes' other memory
          checkpoint.observers.values = mutator.mutate_json(std::move(checkpoint.observers.values));
          break;
        case 4: {  // the probes' per-particle memory: an array resized, dropped, added or its values
          auto& arrays = checkpoint.observers.arrays;
          auto it = std::next(arrays.begin(), static_cast<std::ptrdiff_t>(mutator.below(arrays.size())));
          if (mutator.chance(0.15)) {
            arrays.erase(it);
          } else if (mutator.chance(0.1)) {
            arrays["scan.unknown"] = std::vector<double>(mutator.below(1000), 1.0);
          } else if (mutator.chance(0.5)) {
            it->second.resize(resized(mutator, it->second.size()), 1.0);
          } else if (!it->second.empty()) {
            it->second[mutator.below(it->second.size())] = edge_number(mutator);
          }
          break;
        }
        case 5: {  // a particle array resized, emptied or its values changed
          std::vector<std::function<void()>> edits;
          const std::size_t n = checkpoint.particles.size();
          const std::size_t size = resized(mutator, n);
          checkpoint.particles.for_each_typed_array([&](const char*, auto& array) {
            if (array.empty()) return;
            edits.push_back([&array, size] {
              const auto first = array.front();
              array.resize(size, first);
            });
            edits.push_back([&array] { array.clear(); });
          });
          edits[mutator.below(edits.size())]();
          break;
        }
        case 6: {  // every particle array to one new size
          const std::size_t size = resized(mutator, checkpoint.particles.size());
          checkpoint.particles.for_each_typed_array([&](const char*, auto& array) {
            if (array.empty()) return;
            const auto first = array.front();
            array.resize(size, first);
          });
          break;
        }
        case 7: {  // particle values no run makes: positions, masses, ids
          ks::Particles<2>& particles = checkpoint.particles;
          const std::size_t n = particles.size();
          switch (mutator.below(3)) {
            case 0:
              if (n > 0) particles.position[mutator.below(n)][mutator.below(2)] = edge_number(mutator);
              break;
            case 1:
              if (!particles.mass.empty())
                particles.mass[mutator.below(particles.mass.size())] = edge_number(mutator);
              break;
            default:
              if (!particles.id.empty())
                particles.id[mutator.below(particles.id.size())] =
                    mutator.chance(0.5) ? 0xffffffffu : static_cast<std::uint32_t>(n);
          }
          break;
        }
        case 8: {  // the clock and the energies
          const double number = edge_number(mutator);
          switch (mutator.below(6)) {
            case 0:
              checkpoint.clock.step = mutator.chance(0.5) ? -1 : std::numeric_limits<std::int64_t>::max();
              break;
            case 1:
              checkpoint.clock.time = number;
              break;
            case 2:
              checkpoint.clock.last_dt = number;
              break;
            case 3:
              checkpoint.dissipated_energy = number;
              break;
            case 4:
              checkpoint.initial_energy = number;
              break;
            default:
              checkpoint.resorts = std::numeric_limits<std::uint64_t>::max();
          }
          break;
        }
        default:  // the state hash or the version as text no writer gives
          if (mutator.chance(0.5))
            checkpoint.state_hash = mutator.mutate_bytes(checkpoint.state_hash);
          else
            checkpoint.version = mutator.mutate_bytes(checkpoint.version);
      }
    }
    if (mutator.chance(0.8) && !checkpoint.particles.position.empty())
      checkpoint.state_hash = ks::hash_hex(ks::hash_state(checkpoint.particles, checkpoint.clock));
    const fs::path file = resume_ / "sealed.h5";
    fs::create_directories(resume_);
    try {
      ks::write_checkpoint(file, checkpoint);
    } catch (const std::exception&) {  // content the writer cannot take (a scene that is not an object)
      tally.count("sealed content: not writable");
      return;
    }
    resume(read_text(file), "sealed content", tally);
  }

  static std::size_t resized(Mutator& mutator, std::size_t n) {
    const std::size_t sizes[] = {0, 1, n - 1, n + 1, 2 * n, n / 2};
    return sizes[mutator.below(std::size(sizes))];
  }

  static double edge_number(Mutator& mutator) {
    static const double numbers[] = {0.0,
                                     -1.0,
                                     1e308,
                                     -1e308,
                                     5e-324,
                                     1e9,
                                     -1e-3,
                                     std::numeric_limits<double>::quiet_NaN(),
                                     std::numeric_limits<double>::infinity()};
    return numbers[mutator.below(std::size(numbers))];
  }

  // A copy of the run whose newest checkpoint is `bytes` (the intact one before it kept), resumed as
  // `kickscope run --resume` does for at most two steps past the checkpoint it chooses.
  void resume(const std::string& bytes, const std::string& mode, Tally& tally) {
    fs::remove_all(resume_);
    fs::create_directories(resume_ / "checkpoints");
    for (const char* name : {"scene.json", "series.csv", "events.jsonl"})
      fs::copy_file(run_ / name, resume_ / name);
    fs::copy_file(older_, resume_ / "checkpoints" / older_.filename());
    write_text(resume_ / "checkpoints" / newest_.filename(), bytes);
    try {
      std::vector<std::string> skipped;
      const fs::path checkpoint = ks::newest_usable_checkpoint(resume_, skipped);
      const json scene = ks::checkpoint_scene(checkpoint);
      ks::parse_scene(scene, {}, "resumed");  // the scene as a resume reads it, its end time included
      const ks::Checkpoint<2> read = ks::read_checkpoint<2>(checkpoint);
      const std::string end =
          fmt::format("end_time={:.17g}", read.clock.time + 1.5 * checkpoint_.clock.last_dt);
      ks::run_case(ks::parse_scene(scene, {end}, "resumed"), {.out_dir = resume_,
                                                              .case_name = "resumed",
                                                              .threads = 1,
                                                              .resume_from = checkpoint,
                                                              .log_file = ""});
      if (checkpoint == resume_ / "checkpoints" / older_.filename())
        tally.count(mode + ": refused, resumed from the intact one before it");
      else
        tally.count(mode + (bytes == bytes_ ? ": resumed (unchanged)" : ": resumed"));
    } catch (const ks::CheckpointError&) {
      tally.count(mode + ": refused (CheckpointError)");
    } catch (const ks::SceneError&) {
      tally.count(mode + ": refused (SceneError)");
    }
  }

  fs::path run_, resume_, newest_, older_;
  std::string bytes_;
  ks::Checkpoint<2> checkpoint_;
};

Target checkpoint_target(const fs::path& source, const fs::path& work) {
  auto target = std::make_shared<CheckpointTarget>(source, work);
  return [target](Mutator& mutator, Tally& tally) { (*target)(mutator, tally); };
}

Target make_target(const std::string& name, const fs::path& source, const fs::path& work) {
  if (name == "scene") return scene_target(source, work);
  if (name == "set") return set_target(source, work);
  if (name == "matrix")
    return file_target(source, work, "sweeps", [](const fs::path& f) { ks::load_sweep_matrix(f); });
  if (name == "expectation")
    return file_target(source, work, "regression", [](const fs::path& f) { ks::load_expectation(f); });
  if (name == "checkpoint") return checkpoint_target(source, work);
  throw std::invalid_argument("no fuzz target " + name + " (scene, set, matrix, expectation, checkpoint)");
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: kickscope_fuzz scene|set|matrix|expectation|checkpoint SECONDS [SEED]\n");
    return 2;
  }
  const std::string name = argv[1];
  const double seconds = std::stod(argv[2]);
  const std::uint64_t seed = argc > 3 ? std::stoull(argv[3]) : 24;
  const rlimit limit{kAddressSpace, kAddressSpace};
  setrlimit(RLIMIT_AS, &limit);
  const fs::path work = fs::temp_directory_path() / ("kickscope-fuzz-" + name + "-" + std::to_string(getpid()));
  fs::create_directories(work);
  std::fprintf(stderr, "kickscope_fuzz %s: inputs in %s (left there when one crashes)\n", name.c_str(),
               work.c_str());
  std::freopen("/dev/null", "w", stdout);                // the runs' own lines; the figures go to stderr
  ks::configure_logging({.level = spdlog::level::off});  // a resume's warnings, once per input
  Mutator mutator(seed);
  Tally tally;
  int failures = 0;
  const auto start = std::chrono::steady_clock::now();
  try {
    const Target target = make_target(name, KICKSCOPE_SOURCE_DIR, work);
    while (std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() < seconds) {
      ++tally.inputs;
      alarm(kInputSeconds);
      try {
        target(mutator, tally);
      } catch (const std::bad_alloc&) {
        ++failures, tally.count("FAILED: unbounded allocation (std::bad_alloc)");
      } catch (const std::exception& error) {
        ++failures, tally.count(std::string("FAILED: ") + error.what());
      }
      alarm(0);
    }
  } catch (const std::exception& error) {
    std::fprintf(stderr, "kickscope_fuzz %s: cannot start: %s\n", name.c_str(), error.what());
    return 1;
  }
  fs::remove_all(work);
  for (const auto& [outcome, count] : tally.outcomes)
    if (outcome.starts_with("ACCEPTED DAMAGED")) failures += static_cast<int>(count);
  std::fprintf(stderr, "kickscope_fuzz %s (seed %llu): %ld inputs in %.0f s\n", name.c_str(),
               static_cast<unsigned long long>(seed), tally.inputs,
               std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  for (const auto& [outcome, count] : tally.outcomes) std::fprintf(stderr, "  %8ld  %s\n", count, outcome.c_str());
  std::fprintf(stderr, "fuzz %s: %ld passed, %d failed\n", name.c_str(), tally.inputs - failures, failures);
  return failures == 0 ? 0 : 1;
}
