#include "engine/scene/scene.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <concepts>
#include <limits>
#include <optional>
#include <span>

#include "engine/core/errors.h"
#include "engine/core/json_input.h"
#include "engine/scene/scene_limits.h"

// The schema is written once, as the readers below: each line names a key, the field it fills and the rule
// its value obeys. A reader writes every default it uses back into the document, so the document it has read
// is the resolved scene.

namespace ks {
namespace {

using nlohmann::json;

// Each enum's value names in declaration order: a value's name sits at its index.
constexpr std::array kEosNames{"power", "tait"};
constexpr std::array kKernelNames{"linear", "gimp", "bspline2", "bspline3"};
constexpr std::array kTransferNames{"pic", "flip", "blend", "apic", "xpic"};
constexpr std::array kForceNames{"gradient", "mls"};
constexpr std::array kSchemeNames{"usf", "usl", "musl"};
constexpr std::array kIntegratorNames{"explicit", "implicit_pressure"};
constexpr std::array kDeformationNames{"F", "F_exp2", "J"};
constexpr std::array kStabilizationNames{"none", "cell_J", "pressure_smoothing"};
constexpr std::array kWaveSpeedNames{"initial_K", "tangent"};
constexpr std::array kInitialStateNames{"stress_free", "hydrostatic"};
constexpr std::array kRunPolicyNames{"continue", "stop_at_kick", "stop_at_blow_up"};
constexpr std::array kReferenceNames{"none", "column_oscillation", "martin_moyce"};

using Names = std::span<const char* const>;
Names names(EosKind) {
  return kEosNames;
}
Names names(KernelKind) {
  return kKernelNames;
}
Names names(TransferKind) {
  return kTransferNames;
}
Names names(ForceKind) {
  return kForceNames;
}
Names names(SchemeKind) {
  return kSchemeNames;
}
Names names(IntegratorKind) {
  return kIntegratorNames;
}
Names names(DeformationKind) {
  return kDeformationNames;
}
Names names(StabilizationKind) {
  return kStabilizationNames;
}
Names names(WaveSpeedKind) {
  return kWaveSpeedNames;
}
Names names(InitialState) {
  return kInitialStateNames;
}
Names names(RunPolicy) {
  return kRunPolicyNames;
}
Names names(ReferenceKind) {
  return kReferenceNames;
}

template <class E>
const char* name_of(E value) {
  return names(value)[static_cast<std::size_t>(value)];
}

std::string child_path(const std::string& parent, const std::string& key) {
  return parent.empty() ? key : parent + "." + key;
}

std::string element_path(const std::string& parent, std::size_t index) {
  return fmt::format("{}[{}]", parent, index);
}

// ---- Rules: what one value must be (`expected`, shown to the user), its conversion to the field's type,
// and `encode`, which writes a default back as JSON.

template <class Rule, class T>
concept RuleFor = requires(const Rule& rule, json& value, const std::string& path) {
  { rule(value, path) } -> std::same_as<T>;
  { rule.expected() } -> std::convertible_to<std::string>;
};

// A finite number within bounds, each bound open or closed.
struct Number {
  double low = -std::numeric_limits<double>::infinity();
  bool low_open = false;
  double high = std::numeric_limits<double>::infinity();
  bool high_open = false;

  bool contains(double x) const {
    return std::isfinite(x) && (low_open ? x > low : x >= low) && (high_open ? x < high : x <= high);
  }
  std::string expected() const {
    if (std::isinf(low) && std::isinf(high)) return "a number";
    if (std::isinf(high)) return fmt::format("a number {} {}", low_open ? ">" : ">=", low);
    return fmt::format("a number in {}{}, {}{}", low_open ? '(' : '[', low, high, high_open ? ')' : ']');
  }
  double operator()(const json& value, const std::string& path) const {
    require(value.is_number() && contains(value.get<double>()), path, expected(), value);
    return value.get<double>();
  }
  json encode(double value) const { return value; }
};

constexpr Number kFinite{};
constexpr Number kPositive{.low = 0, .low_open = true};
constexpr Number kNonNegative{.low = 0};

// A JSON integer (2.5 and 2.0 are refused) that fits an int.
struct Integer {
  int min;

  std::string expected() const { return fmt::format("an integer >= {}", min); }
  int operator()(const json& value, const std::string& path) const {
    require(value.is_number_integer() && value.get<double>() >= min &&
                value.get<double>() <= std::numeric_limits<int>::max(),
            path, expected(), value);
    return value.get<int>();
  }
  json encode(int value) const { return value; }
};

struct Flag {
  std::string expected() const { return "true or false"; }
  bool operator()(const json& value, const std::string& path) const {
    require(value.is_boolean(), path, expected(), value);
    return value.get<bool>();
  }
  json encode(bool value) const { return value; }
};

struct Text {
  std::string expected() const { return "a string"; }
  std::string operator()(const json& value, const std::string& path) const {
    require(value.is_string(), path, expected(), value);
    return value.get<std::string>();
  }
  json encode(const std::string& value) const { return value; }
};

template <class E>
struct OneOf {
  std::string expected() const { return fmt::format("one of {}", fmt::join(names(E{}), ", ")); }
  E operator()(const json& value, const std::string& path) const {
    const Names all = names(E{});
    const auto match =
        value.is_string() ? std::find(all.begin(), all.end(), value.get<std::string>()) : all.end();
    require(match != all.end(), path, expected(), value);
    return static_cast<E>(match - all.begin());
  }
  json encode(E value) const { return name_of(value); }
};

// An array of numbers whose length is one of `lengths`.
struct Vector {
  std::vector<std::size_t> lengths;
  Number each = kFinite;

  std::string expected() const { return fmt::format("an array of {} numbers", fmt::join(lengths, " or ")); }
  std::vector<double> operator()(const json& value, const std::string& path) const {
    require(value.is_array() && std::ranges::find(lengths, value.size()) != lengths.end(), path, expected(),
            value);
    std::vector<double> numbers;
    for (std::size_t i = 0; i < value.size(); ++i) numbers.push_back(each(value[i], element_path(path, i)));
    return numbers;
  }
  json encode(const std::vector<double>& value) const { return value; }
};

// materials.NAME.K: a bulk modulus in Pa, or "incompressible" (infinite, for the implicit integrator).
struct BulkModulus {
  std::string expected() const { return kPositive.expected() + " or \"incompressible\""; }
  double operator()(const json& value, const std::string& path) const {
    if (value == "incompressible") return std::numeric_limits<double>::infinity();
    require(value.is_number() && kPositive.contains(value.get<double>()), path, expected(), value);
    return value.get<double>();
  }
  json encode(double value) const { return std::isinf(value) ? json("incompressible") : json(value); }
};

// solver.dt: "cfl" picks each step from the wave speed, a number fixes the step.
struct TimeStep {
  std::string expected() const { return "\"cfl\" or " + kPositive.expected(); }
  std::optional<double> operator()(const json& value, const std::string& path) const {
    if (value == "cfl") return std::nullopt;
    require(value.is_number() && kPositive.contains(value.get<double>()), path, expected(), value);
    return value.get<double>();
  }
  json encode(const std::optional<double>& value) const { return value ? json(*value) : json("cfl"); }
};

// ---- Reading objects

enum class Presence { required, optional };

// Reads the keys of one JSON object, each with its rule, and remembers them to refuse any other key.
class ObjectReader {
 public:
  ObjectReader(json& object, std::string path) : object_(object), path_(std::move(path)) {
    require(object_.is_object(), path_, "an object", object_);
  }

  template <class T, RuleFor<T> Rule>
  void required(const char* key, T& field, const Rule& rule) {
    const std::string path = claim(key);
    if (!object_.contains(key)) throw SceneError(path, rule.expected(), "missing");
    field = rule(object_[key], path);
  }

  // An absent key leaves the field at its default, which goes into the document.
  template <class T, RuleFor<T> Rule>
  void optional(const char* key, T& field, const Rule& rule) {
    const std::string path = claim(key);
    if (object_.contains(key)) {
      field = rule(object_[key], path);
    } else {
      object_[key] = rule.encode(field);
    }
  }

  // A nested object of fixed keys; an absent optional one is read as {}, which takes every default.
  ObjectReader section(const char* key, Presence presence) {
    const std::string path = claim(key);
    if (!object_.contains(key)) {
      if (presence == Presence::required) throw SceneError(path, "an object", "missing");
      object_[key] = json::object();
    }
    return {object_[key], path};
  }

  std::string path_of(const std::string& key) const { return child_path(path_, key); }

  // Called after the last key is read: a misspelt key silently ignored would run another scene.
  void refuse_unknown_keys() const {
    for (const auto& entry : object_.items()) {
      require(std::ranges::find(keys_, entry.key()) != keys_.end(), path_of(entry.key()),
              fmt::format("a known key (one of: {})", fmt::join(keys_, ", ")), entry.key());
    }
  }

 private:
  std::string claim(const char* key) {
    keys_.emplace_back(key);
    return path_of(key);
  }

  json& object_;
  std::string path_;
  std::vector<std::string> keys_;
};

// ---- The schema

void read_domain(ObjectReader in, Scene& scene) {
  in.required("size", scene.domain_size, Vector{.lengths = {2, 3}, .each = kPositive});
  in.required("cell_size", scene.cell_size, kPositive);
  in.refuse_unknown_keys();
  // The grid covers the domain exactly, so every side must hold a whole number of cells.
  for (const double side : scene.domain_size) {
    const double cells = side / scene.cell_size;
    require(std::abs(cells - std::round(cells)) <= 1e-9 * cells, in.path_of("cell_size"),
            "a number that divides every domain.size to a whole number of cells (within 1e-9 relative)",
            scene.cell_size);
  }
}

MaterialSpec read_material(ObjectReader in, const std::string& name) {
  MaterialSpec material{.name = name};
  in.required("density", material.density, kPositive);
  in.optional("eos", material.eos, OneOf<EosKind>{});
  in.required("K", material.K, BulkModulus{});
  in.optional("gamma", material.gamma, kPositive);
  in.optional("C", material.C, kPositive);
  in.optional("viscosity", material.viscosity, kNonNegative);
  in.refuse_unknown_keys();
  return material;
}

// materials: an object whose keys are the names bodies refer to, in nlohmann's (sorted) key order.
struct MaterialTable {
  std::string expected() const { return "an object of materials (at least one)"; }
  std::vector<MaterialSpec> operator()(json& table, const std::string& path) const {
    require(table.is_object() && !table.empty(), path, expected(), table);
    std::vector<MaterialSpec> materials;
    for (auto& entry : table.items()) {
      materials.push_back(read_material({entry.value(), child_path(path, entry.key())}, entry.key()));
    }
    return materials;
  }
};

// `scene` brings the domain and the materials, which are read before the bodies.
BodySpec read_body(ObjectReader in, const Scene& scene) {
  BodySpec body;
  const Vector corner{.lengths = {scene.domain_size.size()}};
  in.required("material", body.material, Text{});
  in.required("min", body.min, corner);
  in.required("max", body.max, corner);
  in.optional("particles_per_cell", body.particles_per_cell, Integer{1});
  in.optional("initial_state", body.initial_state, OneOf<InitialState>{});
  in.refuse_unknown_keys();

  std::vector<std::string> material_names;
  for (const MaterialSpec& material : scene.materials) material_names.push_back(material.name);
  const auto match = std::ranges::find(material_names, body.material);
  require(match != material_names.end(), in.path_of("material"),
          fmt::format("the name of a material (one of: {})", fmt::join(material_names, ", ")), body.material);
  body.material_index = static_cast<int>(match - material_names.begin());

  // A box reaching outside the domain would seed particles with no grid under them.
  for (std::size_t axis = 0; axis < body.min.size(); ++axis) {
    const Number inside{.low = 0, .high = scene.domain_size[axis]};
    const Number above_min{.low = body.min[axis], .low_open = true, .high = scene.domain_size[axis]};
    require(inside.contains(body.min[axis]), element_path(in.path_of("min"), axis), inside.expected(),
            body.min[axis]);
    require(above_min.contains(body.max[axis]), element_path(in.path_of("max"), axis), above_min.expected(),
            body.max[axis]);
  }
  return body;
}

// bodies: boxes filled with particles.
struct BodyList {
  const Scene& scene;

  std::string expected() const { return "an array of bodies (at least one)"; }
  std::vector<BodySpec> operator()(json& list, const std::string& path) const {
    require(list.is_array() && !list.empty(), path, expected(), list);
    std::vector<BodySpec> bodies;
    for (std::size_t i = 0; i < list.size(); ++i) {
      bodies.push_back(read_body({list[i], element_path(path, i)}, scene));
    }
    return bodies;
  }
};

// Martin & Moyce's data hold for a column of width a and height 2a standing on the floor against the
// wall x = 0 (analysis/surge_front.h measures the front from there).
void check_martin_moyce_geometry(const Scene& scene, const std::string& path) {
  const BodySpec& column = scene.bodies.front();
  const double width = column.max[0] - column.min[0], height = column.max.back() - column.min.back();
  const bool against_wall = column.min[0] == 0.0 && column.min.back() == 0.0;
  require(
      against_wall && std::abs(height - 2.0 * width) <= 1e-9 * height, path,
      "\"martin_moyce\" only for bodies[0] of width a and height 2a with min at 0 (against the wall x = 0 "
      "and on the floor)",
      fmt::format("\"martin_moyce\" with bodies[0] from {} to {}", json(column.min).dump(),
                  json(column.max).dump()));
}

// What the implicit pressure integrator runs with (engine/schemes/implicit_pressure.h): the USL scheme,
// pressures from its own solve (no volumetric stabilisation beside it); an incompressible fluid needs it.
void check_integrator(const Scene& scene, const std::string& solver_path) {
  const SolverSpec& solver = scene.solver;
  const bool implicit = solver.integrator == IntegratorKind::implicit_pressure;
  for (const MaterialSpec& material : scene.materials)
    require(implicit || !material.incompressible(), child_path(child_path("materials", material.name), "K"),
            "a number (an incompressible fluid needs solver.integrator \"implicit_pressure\")",
            "\"incompressible\"");
  if (!implicit) return;
  require(
      solver.bulk_viscosity == 0.0, child_path(solver_path, "bulk_viscosity"),
      "0 with solver.integrator \"implicit_pressure\" (it damps sound the implicit step does not resolve)",
      solver.bulk_viscosity);
  require(solver.scheme == SchemeKind::usl, child_path(solver_path, "scheme"),
          "\"usl\" with solver.integrator \"implicit_pressure\"", json(to_string(solver.scheme)));
  require(solver.stabilization == StabilizationKind::none, child_path(solver_path, "stabilization"),
          "\"none\" with solver.integrator \"implicit_pressure\" (its pressure comes from its own solve)",
          json(to_string(solver.stabilization)));
  if (scene.reference == ReferenceKind::column_oscillation)
    for (const MaterialSpec& material : scene.materials)
      require(!material.incompressible(), "reference",
              "\"column_oscillation\" only for a compressible fluid (an incompressible column has no period)",
              json("column_oscillation"));
}

SolverSpec read_solver(ObjectReader in) {
  SolverSpec solver;
  in.optional("kernel", solver.kernel, OneOf<KernelKind>{});
  in.optional("transfer", solver.transfer, OneOf<TransferKind>{});
  in.optional("flip_fraction", solver.flip_fraction, Number{.low = 0, .high = 1});
  in.optional("xpic_order", solver.xpic_order, Integer{1});
  in.optional("force", solver.force, OneOf<ForceKind>{});
  // MLS-MPM's stress enters through APIC's affine moment, with the inverse inertia D_p^-1 that the B-splines
  // share by every particle (engine/transfers/p2g.h).
  require(solver.force == ForceKind::gradient ||
              (solver.transfer == TransferKind::apic &&
               (solver.kernel == KernelKind::bspline2 || solver.kernel == KernelKind::bspline3)),
          in.path_of("force"),
          fmt::format(
              "\"gradient\" with solver.transfer \"{}\" and solver.kernel \"{}\" (\"mls\", MLS-MPM, needs "
              "transfer \"apic\" and kernel \"bspline2\" or \"bspline3\")",
              to_string(solver.transfer), to_string(solver.kernel)),
          json(to_string(solver.force)));
  in.optional("scheme", solver.scheme, OneOf<SchemeKind>{});
  in.optional("integrator", solver.integrator, OneOf<IntegratorKind>{});
  in.optional("pressure_tolerance", solver.pressure_tolerance,
              Number{.low = 0, .low_open = true, .high = 1, .high_open = true});
  in.optional("pressure_max_iterations", solver.pressure_max_iterations, Integer{1});
  in.optional("dt_max", solver.dt_max, kPositive);
  in.optional("deformation", solver.deformation, OneOf<DeformationKind>{});
  in.optional("stabilization", solver.stabilization, OneOf<StabilizationKind>{});
  in.optional("small_mass_fraction", solver.small_mass_fraction,
              Number{.low = 0, .high = 1, .high_open = true});
  in.optional("packing_correction", solver.packing_correction, Number{.low = 0, .high = 1});
  in.optional("packing_fill_gaps", solver.packing_fill_gaps, Flag{});
  in.optional("cell_J_diffusion", solver.cell_J_diffusion, Number{.low = 0, .high = 0.25});
  require(solver.cell_J_diffusion == 0.0 || solver.stabilization == StabilizationKind::cell_J,
          in.path_of("cell_J_diffusion"),
          "0 unless solver.stabilization is \"cell_J\" (it smooths the cell values)",
          solver.cell_J_diffusion);
  in.optional("bulk_viscosity", solver.bulk_viscosity, Number{.low = 0, .high = 2});
  in.optional("cfl", solver.cfl, kPositive);
  in.optional("wave_speed", solver.wave_speed, OneOf<WaveSpeedKind>{});
  in.optional("dt", solver.fixed_dt, TimeStep{});
  in.optional("sort_interval", solver.sort_interval, Integer{1});
  in.refuse_unknown_keys();
  return solver;
}

OutputSpec read_output(ObjectReader in) {
  OutputSpec output;
  in.optional("frame_interval", output.frame_interval, kNonNegative);
  in.optional("series_interval", output.series_interval, Integer{1});
  in.optional("checkpoint_interval", output.checkpoint_interval, Integer{0});
  in.optional("checkpoints_kept", output.checkpoints_kept, Integer{1});
  in.refuse_unknown_keys();
  return output;
}

ProbesSpec read_probes(ObjectReader in) {
  ProbesSpec probes;
  const Number fraction{.low = 0, .low_open = true, .high = 1};
  in.optional("enabled", probes.enabled, Flag{});
  in.optional("policy", probes.policy, OneOf<RunPolicy>{});
  {
    ObjectReader small = in.section("small_mass", Presence::optional);
    small.optional("enabled", probes.small_mass.enabled, Flag{});
    small.optional("mass_fraction", probes.small_mass.mass_fraction, fraction);
    small.optional("acceleration_g", probes.small_mass.acceleration_g, kPositive);
    small.refuse_unknown_keys();
  }
  {
    ObjectReader energy = in.section("energy", Presence::optional);
    energy.optional("enabled", probes.energy.enabled, Flag{});
    energy.optional("window_steps", probes.energy.window_steps, Integer{1});
    energy.optional("rise_fraction", probes.energy.rise_fraction, kPositive);
    energy.refuse_unknown_keys();
  }
  {
    ObjectReader condition = in.section("f_condition", Presence::optional);
    condition.optional("enabled", probes.f_condition.enabled, Flag{});
    condition.optional("threshold", probes.f_condition.threshold, Number{.low = 1, .low_open = true});
    condition.refuse_unknown_keys();
  }
  {
    ObjectReader crossing = in.section("grid_crossing", Presence::optional);
    crossing.optional("enabled", probes.grid_crossing.enabled, Flag{});
    crossing.optional("line_tolerance", probes.grid_crossing.line_tolerance,
                      Number{.low = 0, .low_open = true, .high = 0.5});
    crossing.optional("region_cells", probes.grid_crossing.region_cells, Integer{1});
    crossing.optional("burst_fraction", probes.grid_crossing.burst_fraction, fraction);
    crossing.refuse_unknown_keys();
  }
  {
    ObjectReader bounds = in.section("J", Presence::optional);
    bounds.optional("enabled", probes.J.enabled, Flag{});
    bounds.optional("min", probes.J.min, Number{.low = 0, .low_open = true, .high = 1, .high_open = true});
    bounds.optional("max", probes.J.max, Number{.low = 1, .low_open = true});
    bounds.refuse_unknown_keys();
  }
  {
    ObjectReader motion = in.section("motion", Presence::optional);
    motion.optional("enabled", probes.motion.enabled, Flag{});
    motion.optional("speed_factor", probes.motion.speed_factor, kPositive);
    motion.optional("acceleration_g", probes.motion.acceleration_g, kPositive);
    motion.refuse_unknown_keys();
  }
  {
    ObjectReader cfl = in.section("cfl", Presence::optional);
    cfl.optional("enabled", probes.cfl.enabled, Flag{});
    cfl.optional("threshold", probes.cfl.threshold, kPositive);
    cfl.refuse_unknown_keys();
  }
  {
    ObjectReader noise = in.section("pressure_noise", Presence::optional);
    noise.optional("enabled", probes.pressure_noise.enabled, Flag{});
    noise.optional("interval", probes.pressure_noise.interval, Integer{1});
    noise.optional("checkerboard_threshold", probes.pressure_noise.checkerboard_threshold, kPositive);
    noise.refuse_unknown_keys();
  }
  {
    ObjectReader kick = in.section("kick", Presence::optional);
    kick.optional("enabled", probes.kick.enabled, Flag{});
    kick.optional("acceleration_g", probes.kick.acceleration_g, kPositive);
    kick.optional("strong_acceleration_g", probes.kick.strong_acceleration_g, kPositive);
    kick.optional("speed_factor", probes.kick.speed_factor, kPositive);
    kick.optional("quiet_window_steps", probes.kick.quiet_window_steps, Integer{1});
    kick.optional("quiet_speed_fraction", probes.kick.quiet_speed_fraction, kPositive);
    kick.optional("min_particles", probes.kick.min_particles, Integer{1});
    kick.optional("deformed_grad_v", probes.kick.deformed_grad_v, kPositive);
    kick.optional("refractory_steps", probes.kick.refractory_steps, Integer{0});
    kick.optional("explain_impacts", probes.kick.explain_impacts, Flag{});
    kick.refuse_unknown_keys();
  }
  in.refuse_unknown_keys();
  return probes;
}

Scene read_scene(json& document, const std::string& default_name) {
  ObjectReader in(document, "");
  Scene scene;
  scene.name = default_name;
  std::string description;  // free text for people: kept in the resolved scene, unused by the run
  in.optional("name", scene.name, Text{});
  in.optional("description", description, Text{});
  // The domain comes first: its dimension sets the length of every other vector.
  read_domain(in.section("domain", Presence::required), scene);
  scene.dimension = static_cast<int>(scene.domain_size.size());
  scene.gravity.assign(scene.domain_size.size(), 0.0);
  scene.gravity.back() = -9.81;
  in.optional("gravity", scene.gravity, Vector{.lengths = {scene.domain_size.size()}});
  in.required("materials", scene.materials, MaterialTable{});
  in.required("bodies", scene.bodies, BodyList{scene});
  scene.solver = read_solver(in.section("solver", Presence::optional));
  in.required("end_time", scene.end_time, kPositive);
  in.optional("reference", scene.reference, OneOf<ReferenceKind>{});
  if (scene.reference == ReferenceKind::martin_moyce)
    check_martin_moyce_geometry(scene, in.path_of("reference"));
  check_integrator(scene, in.path_of("solver"));
  scene.output = read_output(in.section("output", Presence::optional));
  scene.probes = read_probes(in.section("probes", Presence::optional));
  in.refuse_unknown_keys();
  check_scene_limits(scene);
  // The explicit step's CFL number is on the signal speed, the implicit integrator's on the flow speed.
  if (scene.solver.cfl > 1.0)
    scene.warnings.push_back(fmt::format(
        "solver.cfl {:g} is above 1, {}: the run may go unstable", scene.solver.cfl,
        scene.solver.integrator == IntegratorKind::implicit_pressure
            ? "so particles may cross more than a cell in a step (the implicit integrator's flow limit)"
            : "the explicit step's stability limit"));
  return scene;
}

// ---- Overrides

constexpr std::size_t kMaxSetPathLength = 256;  // a scene's longest path is some 40 characters

// One step of a --set path: a key, or an array index.
struct PathStep {
  std::string key;
  std::optional<std::size_t> index;
};

// "bodies[0].max" as steps: keys by dots, each followed by any number of [i] (at most 9 digits).
std::vector<PathStep> path_steps(const std::string& path) {
  const auto refuse = [&] {
    throw SceneError("--set", "path=value with a path like solver.cfl or bodies[0].max", json(path).dump());
  };
  if (path.size() > kMaxSetPathLength)
    throw SceneError("--set", fmt::format("a path of at most {} characters", kMaxSetPathLength),
                     fmt::format("{} characters", path.size()));
  std::vector<PathStep> steps;
  std::size_t at = 0;
  while (true) {
    const std::size_t end = path.find_first_of(".[]", at);
    const std::string key = path.substr(at, end == std::string::npos ? std::string::npos : end - at);
    if (key.empty()) refuse();
    steps.push_back({key, std::nullopt});
    at = end;
    while (at < path.size() && path[at] == '[') {
      const std::size_t close = path.find(']', at);
      const std::string digits = path.substr(at + 1, close == std::string::npos ? 0 : close - at - 1);
      if (digits.empty() || digits.size() > 9 || !std::ranges::all_of(digits, ::isdigit)) refuse();
      steps.push_back({"", std::stoul(digits)});
      at = close + 1;
    }
    if (at >= path.size()) return steps;
    if (path[at] != '.') refuse();
    ++at;
  }
}

// The value at a dotted path such as "bodies[0].max", creating the objects missing on the way so that an
// override may set what the file left to its default.
json& value_at(json& document, const std::string& path) {
  json* node = &document;
  std::string walked;
  for (const PathStep& step : path_steps(path)) {
    if (!step.index) {
      if (node->is_null()) *node = json::object();
      require(node->is_object(), walked, "an object (the --set path goes inside it)", *node);
      walked = child_path(walked, step.key);
      node = &(*node)[step.key];
    } else {
      walked = element_path(walked, *step.index);
      if (!node->is_array() || *step.index >= node->size())
        throw SceneError(walked, "an existing element", "missing");
      node = &(*node)[*step.index];
    }
  }
  return *node;
}

// "path=value": the value is JSON when it parses as JSON, else a plain string (solver.kernel=gimp).
void apply_override(json& document, const std::string& assignment) {
  require(valid_utf8(assignment), "--set", "path=value in UTF-8", "bytes that are not UTF-8");
  const std::size_t equals = assignment.find('=');
  require(equals != std::string::npos, "--set", "path=value", assignment);
  const std::string path = assignment.substr(0, equals), text = assignment.substr(equals + 1);
  json value = json::accept(text) ? parse_json(text, "--set " + path) : json(text);
  value_at(document, path) = std::move(value);
}

}  // namespace

Scene load_scene(const std::filesystem::path& file, const std::vector<std::string>& overrides) {
  return parse_scene(read_json_file(file), overrides, file.stem().string());
}

// Overrides go into the raw document before it is read, so they pass the same checks as the file.
Scene parse_scene(const nlohmann::json& document, const std::vector<std::string>& overrides,
                  const std::string& default_name) {
  json resolved = document;
  for (const std::string& assignment : overrides) apply_override(resolved, assignment);
  Scene scene = read_scene(resolved, default_name);
  scene.resolved = std::move(resolved);
  return scene;
}

const char* to_string(EosKind value) {
  return name_of(value);
}
const char* to_string(KernelKind value) {
  return name_of(value);
}
const char* to_string(TransferKind value) {
  return name_of(value);
}
const char* to_string(ForceKind value) {
  return name_of(value);
}
const char* to_string(SchemeKind value) {
  return name_of(value);
}
const char* to_string(IntegratorKind value) {
  return name_of(value);
}
const char* to_string(DeformationKind value) {
  return name_of(value);
}
const char* to_string(StabilizationKind value) {
  return name_of(value);
}
const char* to_string(WaveSpeedKind value) {
  return name_of(value);
}
const char* to_string(InitialState value) {
  return name_of(value);
}
const char* to_string(RunPolicy value) {
  return name_of(value);
}
const char* to_string(ReferenceKind value) {
  return name_of(value);
}

}  // namespace ks
