// A seeded mutation fuzzer over kickscope's inputs: `kickscope_fuzz TARGET SECONDS [SEED]`, TARGET one of
// scene, set, matrix, expectation, checkpoint. It starts from the shipped files (cases/, their --set
// paths, a checkpoint it writes), mutates them (bytes, JSON values, structure) and feeds each input to
// the reader. An input must be accepted or refused with the layer's error (SceneError, CheckpointError);
// any other exception, a crash, an input taking longer than kInputSeconds (a hang) or an allocation past
// the address-space limit (std::bad_alloc) fails the run. Accepted scenes of modest size are stepped. The
// same seed gives the same inputs. It prints the inputs tried and their outcomes.
#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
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
#include "io/checkpoint_hdf5.h"
#include "io/io_error.h"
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

Target checkpoint_target(const fs::path& source, const fs::path& work) {
  const fs::path run = work / "run";
  ks::run_case(ks::load_scene(source / "cases" / "column_oscillation.json",
                              {"output.checkpoint_interval=20", "output.frame_interval=0", "end_time=0.01"}),
               {.out_dir = run, .case_name = "column", .threads = 1});
  const fs::path original = ks::list_checkpoints(run / "checkpoints").back();
  auto bytes = std::make_shared<std::string>(read_text(original));
  const fs::path file = run / "checkpoints" / ks::checkpoint_name(ks::checkpoint_step(original) + 1000);
  return [bytes, file, run](Mutator& mutator, Tally& tally) {
    std::string damaged = *bytes;
    if (mutator.chance(0.2)) {
      const std::size_t at = mutator.below(damaged.size());
      std::fill_n(damaged.begin() + at, std::min<std::size_t>(1 + mutator.below(4096), damaged.size() - at),
                  mutator.chance(0.5) ? '\0' : '\xff');
    } else {
      for (std::size_t k = 1 + mutator.below(8); k > 0; --k)
        damaged[mutator.below(damaged.size())] ^= static_cast<char>(1 << mutator.below(8));
    }
    if (mutator.chance(0.1)) damaged.resize(mutator.below(damaged.size()));
    write_text(file, damaged);
    try {
      ks::check_usable_checkpoint(run, file);
      tally.count(damaged == *bytes ? "accepted (unchanged)" : "ACCEPTED DAMAGED");
    } catch (const ks::CheckpointError&) {
      tally.count("refused (CheckpointError)");
    }
    fs::remove(file);
  };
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
  std::freopen("/dev/null", "w", stdout);  // the runs' own lines; the figures go to stderr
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
