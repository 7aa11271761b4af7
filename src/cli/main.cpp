// kickscope: find, replay and fix the kinematic anomaly of MPM. Exit codes: 0 run finished (whatever
// the physics did; a sweep: every run did), 2 bad input, 1 anything else (docs/cli.md).
#include <fmt/format.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "check/check.h"
#include "engine/core/errors.h"
#include "io/io_error.h"
#include "log/log.h"
#include "replay/replay.h"
#include "reports/compare.h"
#include "reports/render.h"
#include "reports/report_error.h"
#include "run/run_case.h"
#include "run/run_summary.h"
#include "run/stage_plan.h"
#include "sweep/sweep.h"

namespace {

constexpr int kMaxStepOption = 1'000'000'000;  // --lead and --trace-steps: steps, as many as a run may have
constexpr int kMaxMarginCells = 1000;

// Runs a command, mapping what it throws to the exit codes: 2 for bad input, 1 for anything else.
template <class Command>
int exit_code_of(Command&& command) {
  try {
    return command();
  } catch (const ks::SceneError& error) {
    ks::logger().error("bad input: {}", error.what());
    return 2;
  } catch (const ks::ReplayError& error) {
    ks::logger().error("bad input: {}", error.what());
    return 2;
  } catch (const ks::ReportInputError& error) {
    ks::logger().error("bad input: {}", error.what());
    return 2;
  } catch (const std::exception& error) {
    ks::logger().error("{}", error.what());
    // Every output object is closed by now. HDF5 1.10 crashes in its teardown at exit when it holds a
    // file it failed to close (frames on a full disk), so the error exit skips the libraries' teardown.
    ks::logger().flush();
    std::fflush(nullptr);
    std::_Exit(1);
  }
}

// --log-level and --quiet, on every command.
void add_log_options(CLI::App& command, std::string& level, bool& quiet) {
  command
      .add_option("--log-level", level,
                  "diagnostics shown and logged: trace, debug, info (default), warn, error, off")
      ->check(CLI::IsMember(ks::log_level_names()));
  command.add_flag("--quiet", quiet,
                   "errors only on the terminal: no progress line, no summary (run.log and replay.log keep "
                   "every line at --log-level)");
}

// The settings the options chose. Under --quiet stdout goes to /dev/null: the summaries a command prints
// there are for a person watching, and its files say the same.
void apply_log_options(const std::string& level, bool quiet) {
  ks::configure_logging({ks::parse_log_level(level), quiet});
  if (quiet && !std::freopen("/dev/null", "w", stdout)) ks::logger().error("--quiet: cannot close stdout");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"kickscope: find, replay and fix the kinematic anomaly of the Material Point Method"};
  app.require_subcommand(1);

  std::string case_file, out_dir;
  std::vector<std::string> overrides;
  int threads = 1;
  std::string end_time;
  CLI::App* run = app.add_subcommand("run", "run a case and write summary.json, series.csv and frames");
  std::string resume;
  auto* case_option = run->add_option("case", case_file, "scene file (cases/*.json)");
  auto* out_option = run->add_option("--out", out_dir, "output folder");
  auto* resume_option = run->add_option(
      "--resume", resume, "continue the run in this folder (or from this checkpoint file) bit for bit");
  resume_option->excludes(case_option)->excludes(out_option);
  run->add_option("--set", overrides, "override a scene field, e.g. --set solver.kernel=gimp (repeatable)");
  run->add_option("--threads", threads, "OpenMP threads (results are bit-identical for any count)")
      ->check(CLI::Range(1, 256));
  auto* end_time_option =
      run->add_option("--end-time", end_time, "override end_time, s (validated like the scene's end_time)");
  std::string policy;
  auto* policy_option = run->add_option(
      "--policy", policy, "what ends a run early: continue, stop_at_kick or stop_at_blow_up (default)");

  std::string replay_dir;
  int replay_event = -1, lead = 200;
  long long replay_from = -1, replay_to = -1;
  std::vector<std::string> replay_overrides;
  int replay_threads = 1;
  long long trace_steps = 50;
  int margin_cells = 3;
  std::vector<double> region;
  CLI::App* replay = app.add_subcommand(
      "replay",
      "re-run a window of a run from its checkpoints, checking every state hash (what-if with --set)");
  replay->add_option("dir", replay_dir, "the run's output folder")->required();
  auto* event_option =
      replay->add_option("--event", replay_event, "the event's line in events.jsonl, from 0");
  auto* from_option = replay->add_option("--from", replay_from, "first step of the window");
  auto* to_option = replay->add_option("--to", replay_to, "last step of the window");
  event_option->excludes(from_option)->excludes(to_option);
  from_option->needs(to_option);
  replay->add_option("--lead", lead, "with --event: start at least this many steps before its onset")
      ->check(CLI::Range(0, kMaxStepOption));
  replay->add_option("--set", replay_overrides, "a what-if: change the variant from the checkpoint on");
  replay->add_option("--threads", replay_threads, "OpenMP threads")->check(CLI::Range(1, 256));
  replay
      ->add_option("--trace-steps", trace_steps,
                   "trace.h5: this many steps before the event (or the window's end) to the end; 0: none")
      ->check(CLI::Range(0LL, static_cast<long long>(kMaxStepOption)));
  replay->add_option("--margin", margin_cells, "trace.h5: cells around the event's region")
      ->check(CLI::Range(0, kMaxMarginCells));
  replay->add_option("--region", region, "trace.h5: the region's min then max corner, m (x0,y0,x1,y1)")
      ->delimiter(',');

  std::string matrix_file, sweep_out;
  int jobs = 1, sweep_threads = 1;
  bool mpi = false;
  CLI::App* sweep = app.add_subcommand(
      "sweep", "run every variant of a sweep matrix as its own kickscope run; resumable; DIR/sweep.json");
  sweep->add_option("matrix", matrix_file, "sweep matrix (cases/sweeps/*.json)")->required();
  sweep->add_option("--out", sweep_out, "output folder")->required();
  auto* jobs_option =
      sweep->add_option("--jobs", jobs, "runs at a time on this machine")->check(CLI::Range(1, 4096));
  sweep->add_option("--threads", sweep_threads, "OpenMP threads of each run")->check(CLI::Range(1, 256));
  sweep->add_flag("--mpi", mpi, "under mpirun: rank 0 hands the runs to the other ranks one at a time")
      ->excludes(jobs_option);

  std::vector<std::string> compare_dirs;
  std::string compare_out;
  ks::ReportOptions report_options;
  bool compare_no_plots = false;
  CLI::App* compare = app.add_subcommand("compare",
                                         "compare runs (run folders, or sweep folders with runs/*/): "
                                         "report.json, report.md, report.html, plots");
  compare->add_option("dirs", compare_dirs, "run folders or sweep folders")->required();
  compare->add_option("--baseline", report_options.baseline,
                      "the run the others are compared with (default: the one differing least from all)");
  compare->add_option("--out", compare_out, "output folder (default: the folder given, when only one is)");
  compare->add_flag("--no-plots", compare_no_plots, "skip speed_error.png (matplotlib)");

  std::string stages_case;
  std::vector<std::string> stages_overrides;
  CLI::App* stages = app.add_subcommand(
      "stages", "print the stage list a scene's solver gives, and how the executor runs it with its probes");
  stages->add_option("case", stages_case, "scene file (cases/*.json)")->required();
  stages->add_option("--set", stages_overrides, "override a scene field, as for run (repeatable)");

  std::string render_dir;
  bool render_no_plots = false;
  CLI::App* render = app.add_subcommand(
      "render", "pictures of a 2D run in DIR/render/: frames by pressure, run.gif, kicks, plots");
  render->add_option("dir", render_dir, "the run's output folder")->required();
  render->add_flag("--no-plots", render_no_plots, "skip energy.png and pressure_depth.png (matplotlib)");

  std::vector<std::string> check_paths = {"cases/regression"};
  ks::CheckOptions check_options;
  check_options.out_dir = "runs/check";
  CLI::App* check = app.add_subcommand(
      "check", "run the regression expectations (cases/regression/) and judge them; exit 1 on a regression");
  check->add_option("paths", check_paths,
                    "expectation files (run whatever their tier) or folders (default: cases/regression)");
  check->add_option("--tier", check_options.tier, "short (CI) or full")
      ->check(CLI::IsMember({"short", "full"}));
  check->add_option("--jobs", check_options.jobs, "runs at a time")->check(CLI::Range(1, 4096));
  check->add_option("--threads", check_options.threads, "OpenMP threads of each run")
      ->check(CLI::Range(1, 256));
  check->add_option("--out", check_options.out_dir, "where the runs go (default: runs/check)");

  std::string log_level = "info";
  bool quiet = false;
  for (CLI::App* command : app.get_subcommands({})) add_log_options(*command, log_level, quiet);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& error) {
    const int code = app.exit(error);
    return code == 0 ? 0 : 2;
  }
  apply_log_options(log_level, quiet);
  const bool terminal = isatty(fileno(stderr)) && !quiet;  // where a progress line may be drawn
  if (ks::logger().should_log(spdlog::level::debug)) {
    std::string command_line;
    for (int k = 0; k < argc; ++k) command_line += (k ? " " : "") + std::string(argv[k]);
    ks::logger().debug("kickscope {}: {}", KICKSCOPE_VERSION, command_line);
  }

  if (compare->parsed()) {
    if (compare_out.empty() && compare_dirs.size() != 1) {
      ks::logger().error("kickscope compare: give --out DIR when comparing more than one folder");
      return 2;
    }
    return exit_code_of([&] {
      report_options.plots = !compare_no_plots;
      const std::filesystem::path out = compare_out.empty() ? compare_dirs.front() : compare_out;
      const std::vector<std::filesystem::path> dirs(compare_dirs.begin(), compare_dirs.end());
      const nlohmann::json report = ks::write_report(dirs, out, report_options);
      std::printf("kickscope compare  %zu runs, baseline %s, %zu survived the full duration\n",
                  report["runs"].size(), report["baseline"]["run"].get<std::string>().c_str(),
                  report["survived"].size());
      std::printf("  output      %s/  report.json, report.md, report.html%s\n", out.string().c_str(),
                  report_options.plots ? ", speed_error.png" : "");
      return 0;
    });
  }
  if (stages->parsed()) {
    return exit_code_of([&] {
      std::fputs(ks::describe_stages(ks::load_scene(stages_case, stages_overrides)).c_str(), stdout);
      return 0;
    });
  }
  if (render->parsed()) {
    return exit_code_of([&] {
      const auto start = std::chrono::steady_clock::now();
      const ks::RenderOutcome outcome = ks::render_run(render_dir, {!render_no_plots});
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      std::printf("kickscope render  %s  (%.1f s)\n", render_dir.c_str(), wall);
      std::printf("  frames      %d PNG in %s/frames/, animation run.gif\n", outcome.frames,
                  outcome.folder.string().c_str());
      std::printf(
          "  kicks       %zu picture(s)%s\n", outcome.kick_pictures.size(),
          outcome.kick_pictures.empty() ? "" : (": " + outcome.kick_pictures.front() + "...").c_str());
      for (const std::string& plot : outcome.plots) std::printf("  plot        %s\n", plot.c_str());
      for (const std::string& note : outcome.notes) std::printf("  note        %s\n", note.c_str());
      return 0;
    });
  }
  if (replay->parsed()) {
    return exit_code_of([&] {
      ks::ReplayRequest request;
      request.run_dir = replay_dir;
      if (replay_event >= 0) request.event = replay_event;
      if (replay_from >= 0) request.from = replay_from, request.to = replay_to;
      request.overrides = replay_overrides;
      request.lead_steps = lead;
      request.threads = replay_threads;
      request.trace_steps = trace_steps;
      request.margin_cells = margin_cells;
      request.region = region;
      const nlohmann::json report = ks::replay(request);
      const nlohmann::json& mismatch = report["hash_check"]["first_mismatch"];
      std::printf("kickscope replay  %s from %s, steps %lld..%lld%s\n", replay_dir.c_str(),
                  report["checkpoint"].get<std::string>().c_str(), report["from_step"].get<long long>(),
                  report["to_step"].get<long long>(),
                  replay_overrides.empty() ? "" : " (what-if, --set from the checkpoint on)");
      std::printf(
          "  hashes      %lld steps compared with the run: %s\n",
          report["hash_check"]["steps_compared"].get<long long>(),
          mismatch.is_null()
              ? "all equal"
              : ("first differs at step " + std::to_string(mismatch["step"].get<long long>())).c_str());
      if (report.contains("kick_reproduced"))
        std::printf("  kick        %s\n",
                    report["kick_reproduced"].get<bool>()
                        ? "reproduced at the same step"
                        : (report["first_kick"].is_null() ? "none in the window" : "at another step"));
      if (report.contains("verdict"))
        std::printf("  what-if     %s\n", report["verdict"].get<std::string>().c_str());
      const nlohmann::json& trace = report["trace"];
      if (trace.contains("file")) {
        const nlohmann::json& first = trace["first_out_of_bounds"];
        std::printf("  trace       %s: %lld particles, %lld nodes, steps %lld..%lld\n",
                    trace["file"].get<std::string>().c_str(), trace["particles"].get<long long>(),
                    trace["nodes"].get<long long>(), trace["steps"][0].get<long long>(),
                    trace["steps"][1].get<long long>());
        std::printf("  first out   %s\n", first.is_null()
                                              ? "nothing left its bounds"
                                              : fmt::format("step {}: {}", first["step"].get<long long>(),
                                                            first["message"].get<std::string>())
                                                    .c_str());
      }
      std::printf("  status      %s; report in %s/%s/replay.json\n",
                  report["status"].get<std::string>().c_str(), replay_dir.c_str(),
                  report["outputs"]["folder"].get<std::string>().c_str());
      return 0;
    });
  }
  if (check->parsed()) {
    return exit_code_of([&] {
      std::vector<std::filesystem::path> paths(check_paths.begin(), check_paths.end());
      for (const std::filesystem::path& path : paths)
        if (!std::filesystem::exists(path))
          throw ks::SceneError("paths", "expectation files or folders (cases/regression/)", path.string());
      std::vector<ks::Expectation> expectations;  // every one validated before anything runs
      for (const std::filesystem::path& file : ks::expectation_files(paths))
        expectations.push_back(ks::load_expectation(file));
      for (ks::Expectation& e : expectations)  // a file named, not found in a folder: run whatever its tier
        e.named = std::find(paths.begin(), paths.end(), e.file) != paths.end();
      return ks::run_check(expectations, check_options);
    });
  }
  if (sweep->parsed()) {
    return exit_code_of([&] {
      // Every run's scene is validated before anything is written (exit 2 on a bad value).
      const ks::SweepMatrix matrix = ks::load_sweep_matrix(matrix_file);
      const ks::SweepOptions options{sweep_out, jobs, sweep_threads, terminal};
      return mpi ? ks::run_sweep_mpi(matrix, options) : ks::run_sweep(matrix, options);
    });
  }
  if (resume.empty() && (case_file.empty() || out_dir.empty())) {
    ks::logger().error("kickscope run: give CASE and --out DIR, or --resume DIR");
    return 2;
  }
  if (!resume.empty() && !overrides.empty()) {
    ks::logger().error("kickscope run --resume: the variant is the checkpoint's (--set would change it)");
    return 2;
  }

  return exit_code_of([&] {
    // Given empty, they reach validation as "" and are refused there.
    if (end_time_option->count() > 0) overrides.push_back("end_time=" + end_time);
    if (policy_option->count() > 0) overrides.push_back("probes.policy=" + policy);
    std::filesystem::path checkpoint;
    if (!resume.empty()) {
      std::vector<std::string> skipped;
      if (!std::filesystem::exists(resume))
        throw ks::IoError("cannot resume: no run folder or checkpoint at " + resume);
      if (std::filesystem::is_directory(resume)) {
        out_dir = resume;
        checkpoint = ks::newest_usable_checkpoint(resume, skipped);
      } else {
        checkpoint = resume;
        out_dir = std::filesystem::path(resume).parent_path().parent_path().string();
        ks::check_usable_checkpoint(out_dir, checkpoint);
      }
      for (const std::string& why : skipped) ks::warn("checkpoint.skipped", "skipped {}", why);
      ks::logger().info("resuming from {}", checkpoint.string());
      case_file = checkpoint.string();
    }
    const ks::Scene scene = checkpoint.empty()
                                ? ks::load_scene(case_file, overrides)
                                : ks::parse_scene(ks::checkpoint_scene(checkpoint), overrides, "resumed");
    const ks::RunOptions options{.out_dir = out_dir,
                                 .case_name = case_file,
                                 .threads = threads,
                                 .progress = terminal,
                                 .resume_from = checkpoint};
    const ks::RunOutcome outcome = ks::run_case(scene, options);
    std::fputs(ks::format_summary(outcome.summary, out_dir).c_str(), stdout);
    if (outcome.summary["status"] != "failed") return 0;
    // A solve that failed is not a finding: an error, which --quiet does not hide.
    ks::logger().error("the run failed: {}", outcome.summary.value("reason", std::string("(no reason)")));
    return 1;
  });
}
