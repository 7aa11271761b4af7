#include "sweep/sweep_matrix.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>

#include "engine/core/errors.h"
#include "engine/core/json_input.h"
#include "engine/scene/scene.h"
#include "engine/state/state_hash.h"
#include "io/output_path.h"

namespace ks {

void require_known_keys(const nlohmann::json& object, const std::string& at,
                        const std::vector<std::string>& keys) {
  for (const auto& entry : object.items())
    require(std::find(keys.begin(), keys.end(), entry.key()) != keys.end(),
            at.empty() ? entry.key() : at + "." + entry.key(),
            fmt::format("a known key (one of: {})", fmt::join(keys, ", ")), entry.key());
}

namespace {

using nlohmann::json;

const std::vector<std::string> kMatrixKeys = {"name", "description", "case", "set", "axes", "exclude"};

// "path=value" as `kickscope run --set` reads it: the value's JSON text parses back to the same value.
std::string assignment(const std::string& path, const json& value) {
  return path + "=" + value.dump();
}

// A value as a few file-name-safe characters: letters, digits and . + - kept, anything else '_'.
std::string name_part(const json& value) {
  std::string text = value.is_string() ? value.get<std::string>() : value.dump();
  for (char& c : text)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '.' && c != '+' && c != '-') c = '_';
  return text;
}

struct Axis {
  std::string path;
  std::vector<json> values;
};

std::vector<Axis> read_axes(const json& axes) {
  require(axes.is_array() && !axes.empty(), "axes", "a non-empty array of {\"path\": ..., \"values\": [...]}",
          axes);
  std::vector<Axis> out;
  for (std::size_t a = 0; a < axes.size(); ++a) {
    const std::string at = fmt::format("axes[{}]", a);
    const json& axis = axes[a];
    require(axis.is_object(), at, "an object {\"path\": ..., \"values\": [...]}", axis);
    require_known_keys(axis, at, {"path", "values"});
    require(axis.contains("path") && axis["path"].is_string() && !axis["path"].get<std::string>().empty(),
            at + ".path", "a scene field path such as solver.kernel",
            axis.contains("path") ? axis["path"] : json("missing"));
    require(axis.contains("values") && axis["values"].is_array() && !axis["values"].empty(), at + ".values",
            "a non-empty array of values", axis.contains("values") ? axis["values"] : json("missing"));
    const std::string path = axis["path"];
    for (const Axis& earlier : out)
      require(earlier.path != path, at + ".path", "a path no other axis has", path);
    const std::vector<json> values = axis["values"];
    for (std::size_t v = 0; v < values.size(); ++v)
      require(std::count(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(v), values[v]) == 0,
              fmt::format("{}.values[{}]", at, v), "a value not listed before on this axis", values[v]);
    out.push_back({path, values});
  }
  return out;
}

// exclude: objects of axis path -> value; a combination that has every one of an object's values is out.
std::vector<json> read_excludes(const json& document, const std::vector<Axis>& axes) {
  if (!document.contains("exclude")) return {};
  const json& excludes = document["exclude"];
  require(excludes.is_array(), "exclude", "an array of {\"axis path\": value, ...}", excludes);
  for (std::size_t e = 0; e < excludes.size(); ++e) {
    const std::string at = fmt::format("exclude[{}]", e);
    require(excludes[e].is_object() && !excludes[e].empty(), at, "a non-empty object {\"axis path\": value}",
            excludes[e]);
    std::vector<std::string> paths;
    for (const Axis& axis : axes) paths.push_back(axis.path);
    for (const auto& entry : excludes[e].items()) {
      const auto axis =
          std::find_if(axes.begin(), axes.end(), [&](const Axis& x) { return x.path == entry.key(); });
      require(axis != axes.end(), at + "." + entry.key(),
              fmt::format("an axis path (one of: {})", fmt::join(paths, ", ")), entry.key());
      require(std::find(axis->values.begin(), axis->values.end(), entry.value()) != axis->values.end(),
              at + "." + entry.key(), fmt::format("one of the axis's values {}", json(axis->values).dump()),
              entry.value());
    }
  }
  return excludes;
}

}  // namespace

std::vector<std::string> set_assignments(const json& set, const std::string& at) {
  require(set.is_object(), at, "an object {\"scene field path\": value}", set);
  std::vector<std::string> assignments;
  for (const auto& entry : set.items()) assignments.push_back(assignment(entry.key(), entry.value()));
  return assignments;
}

std::string scene_key(const json& resolved_scene) {
  const std::string text = resolved_scene.dump();
  StateHasher hasher;
  hasher.update(text.data(), text.size());
  return hash_hex(hasher.digest());
}

SweepMatrix load_sweep_matrix(const std::filesystem::path& file) {
  SweepMatrix matrix;
  matrix.file = file;
  matrix.document = read_json_file(file);
  const json& document = matrix.document;
  require(document.is_object(), "", "a sweep matrix object", document);
  require_known_keys(document, "", kMatrixKeys);
  for (const char* text : {"name", "description"})
    if (document.contains(text)) require(document[text].is_string(), text, "a string", document[text]);
  require(document.contains("case") && document["case"].is_string(), "case",
          "the base scene's file, relative to the matrix",
          document.contains("case") ? document["case"] : json("missing"));
  matrix.case_file = (file.parent_path() / document["case"].get<std::string>()).lexically_normal();
  require(std::filesystem::is_regular_file(matrix.case_file), "case",
          "an existing scene file, relative to the matrix's folder", matrix.case_file.string());

  const std::vector<std::string> shared =
      document.contains("set") ? set_assignments(document["set"], "set") : std::vector<std::string>{};
  const std::vector<Axis> axes = read_axes(document.contains("axes") ? document["axes"] : json("missing"));
  const std::vector<json> excludes = read_excludes(document, axes);

  double product = 1.0;  // counted in doubles: a product of sizes must not overflow before it is checked
  std::vector<std::size_t> sizes;
  for (const Axis& axis : axes) {
    product *= static_cast<double>(axis.values.size());
    sizes.push_back(axis.values.size());
  }
  if (product > kMaxSweepCombinations)
    throw SceneError(
        "axes",
        fmt::format("at most {:g} combinations of the axes' values (the limit)", kMaxSweepCombinations),
        fmt::format("{:g} ({})", product, fmt::join(sizes, " x ")));
  const auto combinations = static_cast<std::size_t>(product);
  const int width = static_cast<int>(std::to_string(combinations - 1).size());
  for (std::size_t index = 0; index < combinations; ++index) {
    // Mixed-radix digits of the product index, the last axis fastest.
    std::vector<std::size_t> digit(axes.size());
    for (std::size_t a = axes.size(), rest = index; a-- > 0; rest /= axes[a].values.size())
      digit[a] = rest % axes[a].values.size();
    SweepRun run;
    run.name = fmt::format("{:0{}}", index, width);
    run.variant = json::object();
    run.overrides = shared;
    for (std::size_t a = 0; a < axes.size(); ++a) {
      const json& value = axes[a].values[digit[a]];
      const std::string& path = axes[a].path;
      run.variant[path] = value;
      run.overrides.push_back(assignment(path, value));
      run.name += fmt::format("_{}-{}", name_part(path.substr(path.find_last_of('.') + 1)), name_part(value));
    }
    require_output_name(run.name, "axes (the name of run " + run.name.substr(0, run.name.find('_')) + ")");
    auto matches = [&](const json& exclude) {
      for (const auto& [path, value] : exclude.items())
        if (run.variant[path] != value) return false;
      return true;
    };
    if (std::any_of(excludes.begin(), excludes.end(), matches)) {
      ++matrix.excluded;
      continue;
    }
    try {
      run.key = scene_key(load_scene(matrix.case_file, run.overrides).resolved);
    } catch (const SceneError& error) {
      throw SceneError(
          fmt::format("run {} (--set {}): {}", run.name, fmt::join(run.overrides, " --set "), error.path()),
          error.expected(), error.found());
    }
    matrix.runs.push_back(std::move(run));
  }
  require(!matrix.runs.empty(), "exclude", "exclusions that leave at least one run", document["exclude"]);
  return matrix;
}

}  // namespace ks
