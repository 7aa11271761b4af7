#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>

#include "engine/core/errors.h"
#include "engine/scene/scene.h"

using nlohmann::json;

namespace {

// The smallest scene the schema accepts: every optional key left out.
json minimal_scene() {
  return json::parse(R"({
    "domain": {"size": [1.0, 2.0], "cell_size": 0.01},
    "materials": {"water": {"density": 1000, "K": 15000}},
    "bodies": [{"material": "water", "min": [0.6, 0.0], "max": [1.0, 0.4]}],
    "end_time": 5.0
  })");
}

// `document` with the value at a JSON pointer ("/solver/cfl") set, creating objects on the way.
json with(json document, const std::string& pointer, const json& value) {
  document[json::json_pointer(pointer)] = value;
  return document;
}

json without(json document, const std::string& pointer) {
  const json::json_pointer key(pointer);
  document[key.parent_pointer()].erase(key.back());
  return document;
}

ks::Scene parse(const json& document, const std::vector<std::string>& overrides = {}) {
  return ks::parse_scene(document, overrides, "test");
}

// The error parse_scene refuses the input with; one with path "(accepted)" when it takes the input.
ks::SceneError refusal(const json& document, const std::vector<std::string>& overrides = {}) {
  try {
    parse(document, overrides);
  } catch (const ks::SceneError& error) {
    return error;
  }
  return {"(accepted)", "", ""};
}

}  // namespace

TEST_CASE("a minimal scene loads with every default filled in", "[scene]") {
  const ks::Scene scene = parse(minimal_scene());
  CHECK(scene.name == "test");
  CHECK(scene.dimension == 2);
  CHECK(scene.domain_size == std::vector{1.0, 2.0});
  CHECK(scene.gravity == std::vector{0.0, -9.81});
  CHECK(scene.end_time == 5.0);

  REQUIRE(scene.materials.size() == 1);
  const ks::MaterialSpec& water = scene.materials[0];
  CHECK(water.name == "water");
  CHECK(water.eos == ks::EosKind::power);
  CHECK(water.gamma == 7.0);
  CHECK(water.C == 0.0894);
  CHECK(water.viscosity == 0.0);

  REQUIRE(scene.bodies.size() == 1);
  CHECK(scene.bodies[0].material_index == 0);
  CHECK(scene.bodies[0].particles_per_cell == 2);
  CHECK(scene.bodies[0].initial_state == ks::InitialState::stress_free);

  CHECK(scene.solver.kernel == ks::KernelKind::bspline2);
  CHECK(scene.solver.transfer == ks::TransferKind::apic);
  CHECK(scene.solver.scheme == ks::SchemeKind::usl);
  CHECK(scene.solver.deformation == ks::DeformationKind::J);
  CHECK(scene.solver.cfl == 0.2);
  CHECK_FALSE(scene.solver.fixed_dt);
  CHECK(scene.solver.sort_interval == 10);
  CHECK(scene.output.frame_interval == 0.1);
  CHECK(scene.output.series_interval == 1);

  CHECK(scene.resolved["solver"]["kernel"] == "bspline2");
  CHECK(scene.resolved["solver"]["dt"] == "cfl");
  CHECK(scene.resolved["materials"]["water"]["gamma"] == 7.0);
  CHECK(scene.resolved["gravity"] == json{0.0, -9.81});
}

TEST_CASE("the resolved scene reads back to the same scene", "[scene]") {
  const ks::Scene scene = parse(minimal_scene(), {"solver.dt=1e-4", "description=\"round trip\""});
  const ks::Scene again = ks::parse_scene(scene.resolved, {}, "another default name");
  CHECK(again.resolved == scene.resolved);
  CHECK(again.name == "test");
  CHECK(again.solver.fixed_dt == 1e-4);
}

TEST_CASE("bodies refer to materials by name, in sorted key order", "[scene]") {
  const json document = with(minimal_scene(), "/materials/oil", {{"density", 900}, {"K", 2e4}});
  const ks::Scene scene = parse(document);
  REQUIRE(scene.materials.size() == 2);
  CHECK(scene.materials[0].name == "oil");
  CHECK(scene.bodies[0].material_index == 1);
}

TEST_CASE("a 3D scene has dimension 3 and gravity along z", "[scene]") {
  json document = minimal_scene();
  document["domain"]["size"] = {1.0, 1.0, 1.0};
  document["bodies"][0]["min"] = {0.0, 0.0, 0.0};
  document["bodies"][0]["max"] = {0.5, 0.5, 0.5};
  const ks::Scene scene = parse(document);
  CHECK(scene.dimension == 3);
  CHECK(scene.gravity == std::vector{0.0, 0.0, -9.81});
}

TEST_CASE("load_scene names the scene after its file and refuses an unreadable one", "[scene]") {
  const auto file = std::filesystem::temp_directory_path() / "kickscope_test_dam_break.json";
  std::ofstream(file) << minimal_scene().dump();
  CHECK(ks::load_scene(file).name == "kickscope_test_dam_break");

  const auto refused = Catch::StartsWith(file.string() + ": expected a readable JSON file, found ");
  std::ofstream(file) << "{ not json";
  CHECK_THROWS_WITH(ks::load_scene(file), refused);
  std::filesystem::remove(file);
  CHECK_THROWS_WITH(ks::load_scene(file), refused);
}

TEST_CASE("an unknown key is refused at its own path", "[scene][bad input]") {
  CHECK(refusal(with(minimal_scene(), "/gravty", {0.0, -1.0})).path() == "gravty");
  const ks::SceneError nested = refusal(with(minimal_scene(), "/solver/kernl", "gimp"));
  CHECK(nested.path() == "solver.kernl");
  CHECK_THAT(nested.expected(), Catch::StartsWith("a known key (one of: kernel, transfer"));
  CHECK(refusal(with(minimal_scene(), "/materials/water/k", 1)).path() == "materials.water.k");
  CHECK(refusal(with(minimal_scene(), "/bodies/0/ppc", 4)).path() == "bodies[0].ppc");
}

TEST_CASE("a value of the wrong type is refused", "[scene][bad input]") {
  CHECK(refusal(with(minimal_scene(), "/solver/cfl", "0.2")).path() == "solver.cfl");
  const ks::SceneError fractional = refusal(with(minimal_scene(), "/bodies/0/particles_per_cell", 2.5));
  CHECK(fractional.path() == "bodies[0].particles_per_cell");
  CHECK(fractional.found() == "2.5");
  CHECK(refusal(with(minimal_scene(), "/domain/size/1", "2")).path() == "domain.size[1]");
  CHECK(refusal(with(minimal_scene(), "/solver", 3)).path() == "solver");
}

TEST_CASE("a bulk modulus K <= 0 is refused", "[scene][bad input]") {
  CHECK(refusal(with(minimal_scene(), "/materials/water/K", 0)).path() == "materials.water.K");
  const ks::SceneError negative = refusal(with(minimal_scene(), "/materials/water/K", -1.0));
  CHECK(negative.path() == "materials.water.K");
  CHECK(negative.expected() == "a number > 0 or \"incompressible\"");
}

TEST_CASE("a body outside the domain is refused", "[scene][bad input]") {
  CHECK(refusal(with(minimal_scene(), "/bodies/0/max/0", 1.5)).path() == "bodies[0].max[0]");
  CHECK(refusal(with(minimal_scene(), "/bodies/0/min/1", -0.1)).path() == "bodies[0].min[1]");
  CHECK(refusal(with(minimal_scene(), "/bodies/0/max/1", 0.0)).path() == "bodies[0].max[1]");  // max <= min
  CHECK(refusal(with(minimal_scene(), "/bodies/0/min", {0.0, 0.0, 0.0})).path() == "bodies[0].min");
}

TEST_CASE("a CFL number <= 0 is refused", "[scene][bad input]") {
  CHECK(refusal(with(minimal_scene(), "/solver/cfl", 0.0)).path() == "solver.cfl");
  CHECK(refusal(with(minimal_scene(), "/solver/cfl", -0.1)).expected() == "a number > 0");
}

TEST_CASE("a packing correction outside [0, 1] is refused", "[scene][bad input]") {
  CHECK(refusal(with(minimal_scene(), "/solver/packing_correction", -0.5)).path() ==
        "solver.packing_correction");
  CHECK(refusal(with(minimal_scene(), "/solver/packing_correction", 2.0)).expected() == "a number in [0, 1]");
}

TEST_CASE("a cell-to-cell J diffusion is refused outside [0, 0.25] and without cell_J",
          "[scene][bad input]") {
  const json cell_J = with(minimal_scene(), "/solver/stabilization", "cell_J");
  CHECK(refusal(with(cell_J, "/solver/cell_J_diffusion", 0.5)).path() == "solver.cell_J_diffusion");
  CHECK(refusal(with(cell_J, "/solver/cell_J_diffusion", 0.1)).path() == "(accepted)");
  const ks::SceneError alone = refusal(with(minimal_scene(), "/solver/cell_J_diffusion", 0.1));
  CHECK(alone.path() == "solver.cell_J_diffusion");
  CHECK_THAT(alone.expected(), Catch::Contains("cell_J"));
}

TEST_CASE("MLS-MPM's force is taken with APIC and a B-spline only, from the file or from --set",
          "[scene][bad input]") {
  CHECK(parse(minimal_scene()).resolved["solver"]["force"] == "gradient");
  for (const char* kernel : {"bspline2", "bspline3"}) {
    const ks::Scene scene = parse(minimal_scene(), {"solver.force=mls", std::string("solver.kernel=") + kernel});
    CHECK(scene.solver.force == ks::ForceKind::mls);
  }
  for (const auto& [key, value] : {std::pair{"transfer", "flip"}, std::pair{"transfer", "pic"},
                                   std::pair{"kernel", "gimp"}, std::pair{"kernel", "linear"}}) {
    INFO("solver." << key << " " << value);
    const ks::SceneError in_file =
        refusal(with(with(minimal_scene(), "/solver/force", "mls"), std::string("/solver/") + key, value));
    CHECK(in_file.path() == "solver.force");
    CHECK_THAT(in_file.expected(), Catch::Contains(value) && Catch::Contains("\"apic\""));
    CHECK(in_file.found() == "\"mls\"");
    const ks::SceneError by_set = refusal(minimal_scene(), {"solver.force=mls", std::string("solver.") + key + "=" + value});
    CHECK(by_set.path() == "solver.force");
  }
  CHECK(refusal(with(minimal_scene(), "/solver/force", "moving_least_squares")).path() == "solver.force");
}

TEST_CASE("an artificial bulk viscosity outside [0, 2] is refused", "[scene][bad input]") {
  CHECK(refusal(with(minimal_scene(), "/solver/bulk_viscosity", -0.1)).path() == "solver.bulk_viscosity");
  CHECK(refusal(with(minimal_scene(), "/solver/bulk_viscosity", 3.0)).expected() == "a number in [0, 2]");
}

TEST_CASE("an enum value outside its set is refused, listing the set", "[scene][bad input]") {
  const ks::SceneError error = refusal(with(minimal_scene(), "/solver/kernel", "cubic"));
  CHECK(error.path() == "solver.kernel");
  CHECK(error.expected() == "one of linear, gimp, bspline2, bspline3");
  CHECK(error.found() == "\"cubic\"");
  CHECK(refusal(with(minimal_scene(), "/materials/water/eos", "ideal")).path() == "materials.water.eos");
  CHECK(refusal(with(minimal_scene(), "/solver/dt", "auto")).path() == "solver.dt");
}

TEST_CASE("a body naming an unknown material is refused", "[scene][bad input]") {
  const ks::SceneError error = refusal(with(minimal_scene(), "/bodies/0/material", "oil"));
  CHECK(error.path() == "bodies[0].material");
  CHECK(error.expected() == "the name of a material (one of: water)");
}

TEST_CASE("a cell size that does not divide the domain is refused", "[scene][bad input]") {
  const ks::SceneError error = refusal(with(minimal_scene(), "/domain/cell_size", 0.3));
  CHECK(error.path() == "domain.cell_size");
  CHECK_THAT(error.expected(), Catch::Contains("whole number of cells"));
  CHECK(refusal(with(minimal_scene(), "/domain/cell_size", 0.1)).path() == "(accepted)");
}

TEST_CASE("a missing required key is refused", "[scene][bad input]") {
  const ks::SceneError error = refusal(without(minimal_scene(), "/end_time"));
  CHECK(error.path() == "end_time");
  CHECK(error.found() == "missing");
  CHECK(refusal(without(minimal_scene(), "/domain")).path() == "domain");
  CHECK(refusal(without(minimal_scene(), "/materials/water/K")).path() == "materials.water.K");
  CHECK(refusal(without(minimal_scene(), "/bodies/0/min")).path() == "bodies[0].min");
  CHECK(refusal(with(minimal_scene(), "/bodies", json::array())).path() == "bodies");
}

TEST_CASE("overrides (--set) replace values of the file before validation", "[scene][overrides]") {
  const ks::Scene scene = parse(minimal_scene(), {"solver.kernel=gimp", "materials.water.K=1.5e5",
                                                  "solver.dt=1e-4", "bodies[0].max=[0.9, 0.3]"});
  CHECK(scene.solver.kernel == ks::KernelKind::gimp);
  CHECK(scene.materials[0].K == 1.5e5);
  CHECK(scene.solver.fixed_dt == 1e-4);
  CHECK(scene.bodies[0].max == std::vector{0.9, 0.3});
  CHECK(scene.resolved["solver"]["kernel"] == "gimp");
}

TEST_CASE("overrides (--set) may set keys and sections the file left out", "[scene][overrides]") {
  const ks::Scene scene = parse(minimal_scene(), {"solver.transfer=flip", "output.frame_interval=0"});
  CHECK(scene.solver.transfer == ks::TransferKind::flip);
  CHECK(scene.output.frame_interval == 0.0);
  CHECK(scene.output.series_interval == 1);
}

TEST_CASE("a --set to a path outside the schema is refused with that path", "[scene][overrides]") {
  const ks::SceneError error = refusal(minimal_scene(), {"solver.kernl=gimp"});
  CHECK(error.path() == "solver.kernl");
  CHECK_THAT(error.expected(), Catch::StartsWith("a known key (one of: "));
  CHECK(refusal(minimal_scene(), {"bodies[3].max=[1, 1]"}).path() == "bodies[3]");
  CHECK(refusal(minimal_scene(), {"end_time.unit=s"}).path() == "end_time");
}

TEST_CASE("a --set with an invalid value is refused like the same value in the file", "[scene][overrides]") {
  CHECK(refusal(minimal_scene(), {"solver.cfl=-1"}).path() == "solver.cfl");
  CHECK(refusal(minimal_scene(), {"solver.kernel=cubic"}).path() == "solver.kernel");
}

TEST_CASE("a --set that is not path=value is refused", "[scene][overrides]") {
  CHECK(refusal(minimal_scene(), {"solver.cfl"}).path() == "--set");
  CHECK(refusal(minimal_scene(), {"solver..cfl=0.1"}).path() == "--set");
  CHECK(refusal(minimal_scene(), {"bodies[99999999999].max=[1, 1]"}).path() == "--set");
}
