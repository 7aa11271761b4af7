#include "run/run_case.h"

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <limits>
#include <memory>
#include <optional>

#include "engine/core/errors.h"
#include "engine/core/json_input.h"
#include "engine/core/stopwatch.h"
#include "engine/scene/scene_description.h"
#include "engine/simulation/simulation.h"
#include "engine/state/state_hash.h"
#include "io/atomic_file.h"
#include "io/checkpoint_hdf5.h"
#include "io/frames_hdf5.h"
#include "io/io_error.h"
#include "io/series_csv.h"
#include "io/summary.h"
#include "log/log.h"
#include "probes/probe_set.h"
#include "run/background_writer.h"
#include "run/checkpoint_ring.h"
#include "run/event_file.h"
#include "run/event_lines.h"
#include "run/progress_line.h"
#include "run/run_metrics.h"
#include "run/run_summary.h"

namespace ks {

namespace {

const std::vector<std::string> kSeriesColumns = {"step",
                                                 "time",
                                                 "dt",
                                                 "cfl_effective",
                                                 "kinetic_energy",
                                                 "gravitational_energy",
                                                 "stored_energy",
                                                 "dissipated_energy",
                                                 "total_energy",
                                                 "min_J",
                                                 "max_J",
                                                 "max_speed"};

// The implicit integrator's: the flow's CFL number dt max |v| / h, the gravity waves' dt sqrt(|g| D) / h and
// how the step's pressure solve went.
const std::vector<std::string> kImplicitColumns = {"cfl_flow", "cfl_gravity_wave", "pressure_iterations",
                                                   "pressure_residual", "pressure_divergence"};

// A frame's fields, copied at its step for the background writer.
template <int Dim>
struct FrameCopy {
  std::int64_t step;
  double time;
  std::vector<Vec<Dim>> position, velocity;
  std::vector<std::uint32_t> id;
  std::vector<double> J, pressure, mass;

  explicit FrameCopy(const Simulation<Dim>& sim)
      : step(sim.clock().step),
        time(sim.clock().time),
        position(sim.particles().position),
        velocity(sim.particles().velocity),
        id(sim.particles().id),
        J(sim.particles().J),
        pressure(sim.particle_pressures()),
        mass(sim.particles().mass) {}

  void write(FrameWriter& frames) const {
    frames.write(step, time, id.size(), position.front().data(), id.data(),
                 {{"velocity", Dim, velocity.front().data()},
                  {"J", 1, J.data()},
                  {"pressure", 1, pressure.data()},
                  {"mass", 1, mass.data()}});
  }
};

// The simulation of a run, at its start or resumed from a checkpoint (`options.resume_from`).
template <int Dim>
struct Start {
  Simulation<Dim> sim;
  double initial_energy;
  std::optional<Checkpoint<Dim>> checkpoint;
  std::vector<std::string> conformed;  // what a what-if changed of the checkpoint's arrays

  Start(const Scene& scene, const RunOptions& options)
      : sim(scene), initial_energy(sim.measures().total_energy()) {
    if (options.resume_from.empty()) return;
    checkpoint = read_checkpoint<Dim>(options.resume_from);
    initial_energy = checkpoint->initial_energy;
    if (options.conform_arrays) conformed = sim.conform(checkpoint->particles);
    if (const std::string why = sim.misfit(checkpoint->particles); !why.empty())
      throw CheckpointError(
          fmt::format("{}: not a checkpoint of this run ({})", options.resume_from.string(), why));
    sim.restore(checkpoint->particles, checkpoint->clock, checkpoint->dissipated_energy, checkpoint->resorts);
    // No step can follow a particle that is not finite or is outside the domain (the transfers would take
    // grid nodes outside the grid): such a state is refused, as a run stops at it.
    if (const StateMeasures& measures = sim.measures(); measures.state_unusable)
      throw CheckpointError(fmt::format("{}: a state no step can follow (particle {}: {})",
                                        options.resume_from.string(), measures.blow_up_particle_id,
                                        measures.blow_up_reason));
    // Resuming past the end time would only rewrite the run's summary with a shorter one.
    if (sim.reached_end_time())
      throw SceneError("end_time",
                       fmt::format("a time after the checkpoint's, t = {:.9g} s", checkpoint->clock.time),
                       fmt::format("{:g}", scene.end_time));
  }
  std::optional<std::int64_t> resumed_at() const {
    return checkpoint ? std::optional<std::int64_t>(checkpoint->clock.step) : std::nullopt;
  }
};

// One run: the simulation with its observers (the probes and an extra one), its outputs (series, events,
// checkpoints, frames) and its metrics, stepped to the end time, a blow-up, the policy's stop or the
// options' end step.
template <int Dim>
class CaseRun {
 public:
  CaseRun(const Scene& scene, const RunOptions& options, const ExtraObserver<Dim>& extra)
      : scene_(scene),
        options_(options),
        start_(scene, options),
        sim_(start_.sim),
        continued_(options.continue_outputs ? start_.resumed_at() : std::nullopt),
        frame_stem_(start_.resumed_at() ? fmt::format("frames-resumed-{:09d}", *start_.resumed_at())
                                        : "frames") {
    attach_observers(extra);
    open_outputs();
    log_start();
  }

  nlohmann::json run() {
    ProgressLine progress(options_.progress);
    const Stopwatch run_watch;
    while (!sim_.reached_end_time() && (options_.end_step < 0 || sim_.clock().step < options_.end_step)) {
      const Stopwatch step_watch;
      sim_.step();
      part_seconds_.step += step_watch.seconds();
      if (logger().should_log(spdlog::level::trace))
        logger().trace("step {}, t = {:.6g} s, dt = {:.4g} s, effective CFL {:.4g}, max speed {:.4g} m/s",
                       sim_.clock().step, sim_.clock().time, sim_.clock().last_dt, sim_.effective_cfl(),
                       sim_.measures().max_speed);
      if (!record_step()) break;
      progress.update(sim_.clock().time, scene_.end_time, sim_.clock().step, run_watch.seconds());
    }
    writer_.drain();
    const double wall = run_watch.seconds();
    progress.finish();
    series_->flush();
    nlohmann::json summary = summary_json(wall);
    write_json_file(options_.out_dir / "summary.json", summary);
    log_end(summary);
    return summary;
  }

 private:
  void attach_observers(const ExtraObserver<Dim>& extra) {
    ObservedFields needs = extra.needs;
    if (!extra.probes.empty() && !scene_.probes.enabled)
      throw SceneError("probes.enabled", "true for a run with probes of its own", "false");
    if (scene_.probes.enabled) {
      probes_ = std::make_unique<ProbeSet<Dim>>(scene_, sim_);
      for (Probe<Dim>* probe : extra.probes) probes_->attach(probe);
      observers_.add(probes_.get());
      needs |= probes_->needs();
    }
    observers_.add(extra.observer);
    if (!observers_.empty()) sim_.set_observer(&observers_, needs);
    sim_.digest_state_every(scene_.output.series_interval);  // the steps whose series row has a hash
  }

  // The probes' memory from the checkpoint. Memory this kickscope's probes do not keep for this scene (an
  // entry missing or of another type, an array of another length) is refused naming the checkpoint.
  void load_probes() {
    const auto misfit = [&](const std::exception& error) {
      return CheckpointError(fmt::format("{}: the probes' memory is not what they keep ({})",
                                         options_.resume_from.string(), error.what()));
    };
    try {
      probes_->load(start_.checkpoint->observers, sim_, events_->kept());
    } catch (const nlohmann::json::exception& error) {
      throw misfit(error);
    } catch (const std::invalid_argument& error) {
      throw misfit(error);
    }
  }

  // A resumed run continues its series and events from the checkpoint's step (unless the options ask for
  // new ones, as a replay does); its frames go to a file of their own (the first run's stay as they were).
  void open_outputs() {
    std::filesystem::create_directories(options_.out_dir);
    if (!start_.resumed_at()) write_json_file(options_.out_dir / "scene.json", scene_.resolved);
    std::vector<std::string> columns = kSeriesColumns;
    if (sim_.model().implicit())
      columns.insert(columns.end(), kImplicitColumns.begin(), kImplicitColumns.end());
    if (probes_)
      for (std::string& column : probes_->columns()) columns.push_back(std::move(column));
    const std::filesystem::path series_file = options_.out_dir / "series.csv";
    if (continued_)
      series_.emplace(series_file, columns, *continued_);
    else
      series_.emplace(series_file, columns);
    events_.emplace(options_.out_dir / "events.jsonl", continued_);
    if (probes_ && start_.checkpoint) load_probes();
    event_lines_.emplace(events_->kept().size());
    checkpoints_.emplace(options_.out_dir, scene_.output, start_.initial_energy);
    frames_.emplace(options_.out_dir, Dim, frame_stem_);
    metrics_.emplace(scene_, sim_, start_.initial_energy);
    if (!continued_) write_series_row();
    if (scene_.output.frame_interval > 0.0 && !start_.resumed_at()) write_frame();
    advance_frame_time();
  }

  void write_series_row() {
    const Stopwatch watch;
    const StateMeasures& m = sim_.measures();
    row_ = {static_cast<double>(sim_.clock().step),
            sim_.clock().time,
            sim_.clock().last_dt,
            sim_.effective_cfl(),
            m.kinetic_energy,
            m.gravitational_energy,
            m.stored_energy,
            sim_.dissipated_energy(),
            m.total_energy(),
            m.min_J,
            m.max_J,
            m.max_speed};
    if (const PressureFields<Dim>* pressure = sim_.model().pressure_fields.get()) {
      const PressureSolveStatus& solve = pressure->status;
      row_.insert(row_.end(), {sim_.model().flow_cfl, sim_.model().gravity_wave_cfl,
                               static_cast<double>(solve.iterations), solve.residual, solve.divergence});
    }
    if (probes_) probes_->append_values(row_);
    const Stopwatch hash_watch;
    const std::string hash = hash_hex(sim_.state_hash());
    part_seconds_.state_hash += hash_watch.seconds();
    series_->row(row_, hash);
    part_seconds_.series += watch.seconds();
  }

  // The frame of the step just taken, copied now and written by the background writer.
  void write_frame() {
    logger().debug("frame {} at step {}, t = {:.6g} s", frames_posted_++, sim_.clock().step,
                   sim_.clock().time);
    auto frame = std::make_shared<const FrameCopy<Dim>>(sim_);
    writer_.post([this, frame] { frame->write(*frames_); });
  }

  // The checkpoint of the step just taken, copied now and written by the background writer. The series and
  // events up to its step are on the disk before it is: a resume from it finds them whole.
  void write_checkpoint() {
    series_->flush();  // the events are flushed as they are written
    auto checkpoint =
        std::make_shared<const Checkpoint<Dim>>(checkpoints_->snapshot(sim_, scene_.resolved, probes_.get()));
    writer_.post([this, checkpoint, series = series_->path(), events = events_->path()] {
      sync_file(series);
      sync_file(events);
      checkpoints_->write(*checkpoint);
    });
  }

  // The next frame's time: the first multiple of the interval after the clock.
  void advance_frame_time() {
    const double interval = scene_.output.frame_interval;
    if (interval <= 0.0) return;
    while (next_frame_time_ <= sim_.clock().time * (1.0 + 1e-12)) next_frame_time_ += interval;
  }

  // The outputs and the stop rules after a step; false when the run ends here.
  bool record_step() {
    writer_.check();
    Stopwatch watch;
    metrics_->after_step(sim_);
    part_seconds_.metrics += watch.seconds();
    const StateMeasures& measures = sim_.measures();
    const RunPolicy policy = scene_.probes.policy;
    // Under "continue" only an unusable state ends the run; J <= 0 alone is a finding like a kick.
    const bool blew_up =
        measures.state_unusable || (!measures.blow_up_reason.empty() && policy != RunPolicy::continue_run);
    const bool stop_for_kick = policy == RunPolicy::stop_at_kick && probes_ && probes_->kicked();
    if (probes_) {
      watch = {};
      events_->write_new(probes_->log());
      event_lines_->report_new(probes_->log());
      part_seconds_.events += watch.seconds();
    }
    const bool failed = !sim_.failure().empty();
    const bool ending = blew_up || stop_for_kick || failed;
    if (ending || sim_.clock().step % scene_.output.series_interval == 0 || sim_.reached_end_time() ||
        sim_.clock().step == options_.end_step)
      write_series_row();
    if (checkpoints_->due(sim_)) {
      watch = {};
      write_checkpoint();
      part_seconds_.checkpoints += watch.seconds();
    }
    const bool kick_found = probes_ && probes_->kicks() > kicks_seen_;
    if (kick_found) {
      kicks_seen_ = probes_->kicks();
      writer_.post([this] { checkpoints_->pin_newest(); });  // after the checkpoints posted before it
    }
    // A frame at every kick's step too, for the kick pictures of `kickscope render`.
    const bool frame_due = scene_.output.frame_interval > 0.0 &&
                           (sim_.clock().time >= next_frame_time_ * (1.0 - 1e-12) || ending);
    if (kick_found || frame_due) {
      watch = {};
      write_frame();
      advance_frame_time();
      part_seconds_.frames += watch.seconds();
    }
    if (failed) {
      status_ = "failed";
      reason_ =
          fmt::format("at step {}, t = {:.6g} s: {}", sim_.clock().step, sim_.clock().time, sim_.failure());
    } else if (blew_up) {
      status_ = "blew-up";
      reason_ = fmt::format("{} (particle {}) at step {}, t = {:.6g} s", measures.blow_up_reason,
                            measures.blow_up_particle_id, sim_.clock().step, sim_.clock().time);
    } else if (stop_for_kick) {
      status_ = "kicked";
      reason_ = "stopped at the first kick (probes.policy stop_at_kick)";
    }
    return !ending;
  }

  nlohmann::json summary_json(double wall) const {
    const StateMeasures& m = sim_.measures();
    const double particle_steps = static_cast<double>(sim_.particles().size()) * sim_.clock().step;
    const double initial_energy = start_.initial_energy;
    nlohmann::json summary = {
        {"case", options_.case_name},
        {"scene", scene_.resolved},
        {"status", status_},
        {"steps", sim_.clock().step},
        {"time", sim_.clock().time},
        {"wall_seconds", wall},
        {"wall_seconds_by_part", wall_seconds_by_part(wall)},
        {"particle_steps_per_second", wall > 0.0 ? particle_steps / wall : 0.0},
        {"particles", sim_.particles().size()},
        {"threads", std::max(1, options_.threads)},
        {"state_hash", hash_hex(sim_.state_hash())},
        {"first_kick", probes_ ? first_kick_json(probes_->log()) : nlohmann::json(nullptr)},
        {"events",
         {{"total", probes_ ? probes_->log().size() : 0},
          {"by_probe", probes_ ? nlohmann::json(probes_->event_counts()) : nlohmann::json::object()}}},
        {"metrics",
         {{"kinetic_energy", m.kinetic_energy},
          {"gravitational_energy", m.gravitational_energy},
          {"stored_energy", m.stored_energy},
          {"dissipated_energy", sim_.dissipated_energy()},
          {"initial_total_energy", initial_energy},
          {"energy_budget_residual", m.total_energy() + sim_.dissipated_energy() - initial_energy},
          {"last_dt", sim_.clock().last_dt}}},
        {"outputs",
         {{"series", "series.csv"},
          {"events", "events.jsonl"},
          {"log", options_.log_file},
          {"checkpoints", checkpoints_->summary()},
          {"frames", frames_->frames_written() > 0 ? frame_stem_ + ".xdmf" : ""},
          {"frames_written", frames_->frames_written()}}},
        {"version", KICKSCOPE_VERSION}};
    summary["metrics"].update(metrics_->json(scene_));
    if (probes_ && probes_->energy())
      summary["metrics"]["energy_residual_transfers"] = probes_->energy()->residual_transfers();
    if (!reason_.empty()) summary["reason"] = reason_;
    summary["warnings"] = {{"total", warnings_.total()}, {"by_kind", warnings_.by_kind()}};
    if (start_.resumed_at())
      summary["resumed_from"] = {{"checkpoint", options_.resume_from.string()},
                                 {"step", *start_.resumed_at()},
                                 {"conformed_arrays", start_.conformed}};
    return summary;
  }

  // Where the wall time went: the engine's steps (the probes' share taken out), the probes (each, and the
  // particle scan they share), the series rows (the state hash apart), the events, checkpoints, frames and
  // the run's metrics; "other" is the rest of the loop (the progress line, the stop rules).
  nlohmann::json wall_seconds_by_part(double wall) const {
    nlohmann::json probes = nlohmann::json::object();
    double probe_total = 0.0;
    if (probes_)
      for (const auto& [name, seconds] : probes_->seconds_by_probe())
        probes[name] = seconds, probe_total += seconds;
    const PartSeconds& t = part_seconds_;
    const double series = t.series - t.state_hash;
    return {{"engine", t.step - probe_total},
            {"probes", probe_total},
            {"probes_by_name", probes},
            {"state_hash", t.state_hash},
            {"series", series},
            {"events", t.events},
            {"checkpoints", t.checkpoints},
            {"frames", t.frames},
            {"metrics", t.metrics},
            {"other", wall - t.step - t.series - t.events - t.checkpoints - t.frames - t.metrics}};
  }

  // What the run is and where its outputs go, at info level; the variant, the probes, the executor's
  // plan and the outputs' intervals at debug.
  void log_start() const {
    logger().info("run {} ({}D, {} particles) from t = {:.6g} s to {:.6g} s on {} thread(s) into {}{}",
                  scene_.name, Dim, sim_.particles().size(), sim_.clock().time, scene_.end_time,
                  std::max(1, options_.threads), options_.out_dir.string(),
                  start_.resumed_at() ? fmt::format(", resumed from {}", options_.resume_from.string()) : "");
    if (!logger().should_log(spdlog::level::debug)) return;
    logger().debug("variant {}; material {}", describe_solver(scene_.resolved),
                   describe_material(scene_.resolved));
    if (probes_) {
      std::string columns;
      for (const std::string& column : probes_->columns()) columns += (columns.empty() ? "" : ", ") + column;
      logger().debug("probes: series columns {}", columns);
    }
    for (const std::string& line : sim_.execution_plan()) logger().debug("executor: {}", line);
    const OutputSpec& output = scene_.output;
    logger().debug(
        "outputs: series.csv every {} steps, events.jsonl, {}.h5 + .xdmf every {} s, checkpoints every {} "
        "steps (the newest {} kept){}",
        output.series_interval, frame_stem_, output.frame_interval, output.checkpoint_interval,
        output.checkpoints_kept, options_.log_file.empty() ? "" : ", " + options_.log_file);
  }

  // How the run ended, and its warnings by kind (summary.json's `warnings`).
  void log_end(const nlohmann::json& summary) const {
    logger().info("run ended: {} at t = {:.6g} s after {} steps, {:.2f} s wall{}", status_, sim_.clock().time,
                  sim_.clock().step, summary["wall_seconds"].get<double>(),
                  reason_.empty() ? "" : ": " + reason_);
    std::string kinds;
    for (const auto& [kind, count] : warnings_.by_kind())
      kinds += fmt::format("{}{} {}", kinds.empty() ? "" : ", ", kind, count);
    if (!kinds.empty()) logger().info("warnings by kind: {}", kinds);
  }

  WarningCount warnings_;  // first: it counts the warnings of everything below
  const Scene& scene_;
  const RunOptions& options_;
  Start<Dim> start_;
  Simulation<Dim>& sim_;
  std::unique_ptr<ProbeSet<Dim>> probes_;
  ObserverChain<Dim> observers_;
  const std::optional<std::int64_t> continued_;
  const std::string frame_stem_;
  std::optional<SeriesWriter> series_;
  std::optional<EventFile> events_;
  std::optional<EventLines> event_lines_;
  std::optional<CheckpointRing<Dim>> checkpoints_;
  std::optional<FrameWriter> frames_;
  std::optional<RunMetrics<Dim>> metrics_;
  std::vector<double> row_;
  struct PartSeconds {
    double step = 0.0, state_hash = 0.0, series = 0.0, events = 0.0, checkpoints = 0.0, frames = 0.0,
           metrics = 0.0;
  } part_seconds_;  // of this process's steps (a resumed run's since its resume)
  double next_frame_time_ = 0.0;
  std::size_t kicks_seen_ = 0, frames_posted_ = 0;
  // After the outputs: destroyed before them, it finishes its tasks on them while they still exist.
  BackgroundWriter writer_;
  std::string status_ = "completed", reason_;
};

// A scene as a resume compares it: without the keys a resume may change.
nlohmann::json resumable_part(nlohmann::json scene) {
  if (scene.is_object()) {
    scene.erase("end_time");
    if (scene.contains("probes") && scene["probes"].is_object()) scene["probes"].erase("policy");
  }
  return scene;
}

}  // namespace

void check_usable_checkpoint(const std::filesystem::path& run_dir, const std::filesystem::path& checkpoint) {
  const nlohmann::json scene = checkpoint_scene(checkpoint);
  nlohmann::json run_scene;
  try {
    run_scene = read_json_file(run_dir / "scene.json");
  } catch (const SceneError& error) {
    throw CheckpointError(
        fmt::format("{}: cannot tell the run's scene: {}", checkpoint.string(), error.what()));
  }
  if (resumable_part(scene) != resumable_part(run_scene)) {
    const nlohmann::json patch = nlohmann::json::diff(resumable_part(run_scene), resumable_part(scene));
    throw CheckpointError(fmt::format("{}: a checkpoint of another scene than the run's ({}; first at {})",
                                      checkpoint.string(), (run_dir / "scene.json").string(),
                                      patch.empty() ? "" : patch.front().value("path", "")));
  }
}

std::filesystem::path newest_usable_checkpoint(const std::filesystem::path& run_dir,
                                               std::vector<std::string>& skipped, std::int64_t at_most) {
  const std::vector<std::filesystem::path> files = list_checkpoints(run_dir / "checkpoints");
  for (auto file = files.rbegin(); file != files.rend(); ++file) {
    if (checkpoint_step(*file) > at_most) continue;
    try {
      check_usable_checkpoint(run_dir, *file);
      return *file;
    } catch (const std::exception& error) {  // any failure to read one is a reason to try the one before
      skipped.push_back(error.what());
    }
  }
  const std::string bound =
      at_most < std::numeric_limits<std::int64_t>::max() ? fmt::format(" at or before step {}", at_most) : "";
  // Why the newest was refused: the reason a caller that stops here can show (the rest are in `skipped`).
  const std::string newest = skipped.empty() ? "" : "; the newest refused: " + skipped.front();
  throw CheckpointError(fmt::format("cannot resume (or replay): no usable checkpoint{} in {} (it has {}{})",
                                    bound, (run_dir / "checkpoints").string(), files.size(), newest));
}

nlohmann::json checkpoint_scene(const std::filesystem::path& checkpoint) {
  return checkpoint_dimension(checkpoint) == 3 ? read_checkpoint<3>(checkpoint).scene
                                               : read_checkpoint<2>(checkpoint).scene;
}

template <int Dim>
RunOutcome run_scene(const Scene& scene, const RunOptions& options, const ExtraObserver<Dim>& extra) {
  omp_set_num_threads(std::max(1, options.threads));
  std::filesystem::create_directories(options.out_dir);
  std::optional<LogFile> log;
  if (!options.log_file.empty()) {
    const std::filesystem::path file = options.out_dir / options.log_file;
    try {
      log.emplace(file, !options.resume_from.empty() && options.continue_outputs);
    } catch (const spdlog::spdlog_ex& error) {
      throw IoError(fmt::format("{}: cannot write the run's log: {}", file.string(), error.what()));
    }
  }
  for (const std::string& warning : scene.warnings) warn("scene.input", "{}", warning);
  return {CaseRun<Dim>(scene, options, extra).run()};
}
template RunOutcome run_scene<2>(const Scene&, const RunOptions&, const ExtraObserver<2>&);
template RunOutcome run_scene<3>(const Scene&, const RunOptions&, const ExtraObserver<3>&);

RunOutcome run_case(const Scene& scene, const RunOptions& options) {
  return scene.dimension == 3 ? run_scene<3>(scene, options, {}) : run_scene<2>(scene, options, {});
}

}  // namespace ks
