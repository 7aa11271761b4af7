// vorticity_run CASE OUT [END_TIME [THRESHOLD]]: runs a 2D case (cases/dam_break.json) with kickscope's
// probes and the vorticity probe of vorticity_probe.h into OUT, as `kickscope run` would: OUT holds
// summary.json, series.csv (with vorticity.min and vorticity.max), events.jsonl (with the vorticity
// events), run.log, the frames and the checkpoints. END_TIME defaults to 0.5 s, THRESHOLD to 40 1/s.
#include <cstdio>
#include <string>

#include "engine/scene/scene.h"
#include "log/log.h"
#include "run/run_case.h"
#include "run/run_summary.h"
#include "vorticity_probe.h"

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s CASE OUT [END_TIME [THRESHOLD]]\n", argv[0]);
    return 2;
  }
  const std::string case_file = argv[1], out = argv[2];
  try {
    ks::configure_logging({.level = spdlog::level::info});
    const ks::Scene scene =
        ks::load_scene(case_file, {"end_time=" + std::string(argc > 3 ? argv[3] : "0.5")});
    if (scene.dimension != 2) throw std::invalid_argument(case_file + ": the vorticity probe is 2D");
    VorticityProbe vorticity(argc > 4 ? std::stod(argv[4]) : 40.0);
    const ks::RunOutcome outcome =
        ks::run_scene<2>(scene, {.out_dir = out, .case_name = case_file}, {.probes = {&vorticity}});
    std::fputs(ks::format_summary(outcome.summary, out).c_str(), stdout);
    return 0;
  } catch (const std::exception& error) {
    ks::logger().error("{}", error.what());
    return 1;
  }
}
