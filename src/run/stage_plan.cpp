#include "run/stage_plan.h"

#include <fmt/format.h>

#include <memory>

#include "engine/scene/scene_description.h"
#include "engine/simulation/simulation.h"
#include "probes/probe_set.h"

namespace ks {
namespace {

template <int Dim>
std::string describe(const Scene& scene) {
  Simulation<Dim> sim(scene);
  std::string text =
      fmt::format("kickscope stages  {}  ({}D; {})\n", scene.name, Dim, describe_solver(scene.resolved));
  text += "  the scheme's stage list ([points] are where observers may look):\n";
  int number = 0;
  for (const std::string& name : sim.stage_names())
    text += name.front() == '[' ? fmt::format("          {}\n", name)
                                : fmt::format("    {:>2}  {}\n", ++number, name);
  std::unique_ptr<ProbeSet<Dim>> probes;
  if (scene.probes.enabled) {
    probes = std::make_unique<ProbeSet<Dim>>(scene, sim);
    sim.set_observer(probes.get(), probes->needs());
  }
  text += fmt::format("  how the executor runs it {}:\n",
                      probes ? "with the scene's probes watching" : "(probes off: no point is watched)");
  for (const std::string& line : sim.execution_plan()) text += "    " + line + "\n";
  return text;
}

}  // namespace

std::string describe_stages(const Scene& scene) {
  return scene.dimension == 3 ? describe<3>(scene) : describe<2>(scene);
}

}  // namespace ks
