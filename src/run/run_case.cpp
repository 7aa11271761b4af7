#include "run/run_case.h"

#include <fmt/format.h>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <memory>
#include <optional>

#include "io/io_error.h"
#include "engine/state/state_hash.h"
#include "io/checkpoint_hdf5.h"
#include "io/frames_hdf5.h"
#include "io/series_csv.h"
#include "io/summary.h"
#include "probes/probe_set.h"
#include "engine/scene/scene_description.h"
#include "run/run_metrics.h"
#include "engine/simulation/simulation.h"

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

template <int Dim>
void series_row(const Simulation<Dim>& sim, const ProbeSet<Dim>* probes, std::vector<double>& row) {
  const StateMeasures& m = sim.measures();
  row = {static_cast<double>(sim.clock().step),
         sim.clock().time,
         sim.clock().last_dt,
         sim.effective_cfl(),
         m.kinetic_energy,
         m.gravitational_energy,
         m.stored_energy,
         sim.dissipated_energy(),
         m.total_energy(),
         m.min_J,
         m.max_J,
         m.max_speed};
  if (probes) probes->append_values(row);
}

// events.jsonl, one event a line, written as the events come (flushed: a run killed mid-way keeps them).
class EventFile {
 public:
  // Starts the file, or, resuming after `last_step`, keeps the events up to that step (kept()).
  EventFile(const std::filesystem::path& file, std::optional<std::int64_t> last_step) : path_(file) {
    std::string text;
    if (last_step) {
      std::ifstream in(file);
      for (std::string line; std::getline(in, line);) {
        Event event = Event::from_json(nlohmann::json::parse(line));
        if (event.step > *last_step) continue;
        kept_.push_back(std::move(event));
        text += line + '\n';
      }
    }
    written_ = kept_.size();
    out_.open(file, std::ios::trunc);
    out_ << text;
    if (!out_) throw IoError("cannot write " + file.string());
  }
  std::vector<Event> kept() const { return kept_; }
  // Writes the log's events not written yet; prints a line for each kick to stderr.
  void write_new(const EventLog& log, bool progress_shown) {
    for (; written_ < log.size(); ++written_) {
      const Event& e = log.events()[written_];
      out_ << e.to_json().dump() << '\n';
      if (e.level == "kick" || e.level == "fatal")
        std::fprintf(stderr, "%sstep %lld, t = %.5f s: %s\n", progress_shown ? "\r\033[K" : "",
                     static_cast<long long>(e.step), e.time, e.message.c_str());
    }
    out_.flush();
    if (!out_) throw IoError("cannot write " + path_.string());
  }

 private:
  std::filesystem::path path_;
  std::ofstream out_;
  std::vector<Event> kept_;
  std::size_t written_ = 0;
};

// The rolling checkpoints of a run: one every checkpoint_interval steps in DIR/checkpoints/, the newest
// checkpoints_kept of them kept, and those a kick pinned (the two newest when it was found) kept besides.
template <int Dim>
class CheckpointRing {
 public:
  // Takes over the checkpoints already in the folder (a resumed run).
  CheckpointRing(const std::filesystem::path& dir, const OutputSpec& output, double initial_energy)
      : dir_(dir / "checkpoints"),
        interval_(output.checkpoint_interval),
        kept_(output.checkpoints_kept),
        initial_energy_(initial_energy) {
    if (interval_ > 0) std::filesystem::create_directories(dir_);
    ring_ = list_checkpoints(dir_);
  }

  void after_step(const Simulation<Dim>& sim, const nlohmann::json& scene, const ProbeSet<Dim>* probes) {
    // A state reached by steps cut to land on the end time is off the path of a longer run: resuming
    // from it with a later --end-time would not give the straight run.
    if (interval_ == 0 || sim.clock().step % interval_ != 0 || sim.last_step_cut_for_end_time()) return;
    const Checkpoint<Dim> checkpoint{
        sim.particles(), sim.clock(),       sim.dissipated_energy(),
        initial_energy_, sim.resorts(),     hash_hex(sim.state_hash()),
        scene,           KICKSCOPE_VERSION, probes ? probes->save() : ObserverMemory{}};
    const std::filesystem::path file = dir_ / checkpoint_name(sim.clock().step);
    write_checkpoint(file, checkpoint);
    if (std::find(ring_.begin(), ring_.end(), file) == ring_.end()) ring_.push_back(file);
    ++written_;
    while (static_cast<int>(ring_.size()) > kept_) {
      if (std::find(pinned_.begin(), pinned_.end(), ring_.front()) == pinned_.end())
        std::filesystem::remove(ring_.front());
      ring_.erase(ring_.begin());
    }
  }
  // A kick was found: the checkpoints before it must survive the ring for its replay.
  void pin_newest() {
    for (auto it = ring_.rbegin(); it != ring_.rend() && it - ring_.rbegin() < 2; ++it)
      if (std::find(pinned_.begin(), pinned_.end(), *it) == pinned_.end()) pinned_.push_back(*it);
  }
  nlohmann::json summary() const {
    nlohmann::json pinned = nlohmann::json::array();
    for (const auto& file : pinned_) pinned.push_back(file.filename().string());
    return {{"folder", interval_ > 0 ? "checkpoints" : ""}, {"written", written_}, {"pinned", pinned}};
  }

 private:
  std::filesystem::path dir_;
  int interval_, kept_;
  double initial_energy_;
  std::vector<std::filesystem::path> ring_, pinned_;
  int written_ = 0;
};

nlohmann::json first_kick_json(const EventLog& log) {
  for (const Event& e : log.events()) {
    if (e.level != "kick") continue;
    return {{"step", e.step},
            {"time", e.time},
            {"severity", e.severity},
            {"region", e.where},
            {"triggers", e.details["triggers"]},
            {"history", e.details["history"]},
            {"hallmark", e.details["hallmark"]},
            {"message", e.message}};
  }
  return nullptr;
}

template <int Dim>
void write_frame(FrameWriter& frames, const Simulation<Dim>& sim) {
  const Particles<Dim>& particles = sim.particles();
  const std::vector<double> pressure = sim.particle_pressures();
  frames.write(sim.clock().step, sim.clock().time, particles.size(), particles.position.front().data(),
               particles.id.data(),
               {{"velocity", Dim, particles.velocity.front().data()},
                {"J", 1, particles.J.data()},
                {"pressure", 1, pressure.data()},
                {"mass", 1, particles.mass.data()}});
}

class ProgressLine {
 public:
  explicit ProgressLine(bool enabled) : enabled_(enabled) {}
  void update(double time, double end_time, std::int64_t steps, double wall) {
    if (!enabled_ || wall - last_ < 0.5) return;
    last_ = wall;
    const double rate = steps / std::max(wall, 1e-9);
    const double eta = time > 0.0 ? wall * (end_time - time) / time : 0.0;
    std::fprintf(stderr, "\r  t = %.4f / %.4g s   step %lld   %.0f steps/s   ETA %.0f s   ", time, end_time,
                 static_cast<long long>(steps), rate, eta);
  }
  void finish() {
    if (enabled_) std::fprintf(stderr, "\r%80s\r", "");
  }

 private:
  bool enabled_;
  double last_ = -1.0;
};

template <int Dim>
nlohmann::json run_dimension(const Scene& scene, const RunOptions& options, const ExtraObserver<Dim>& extra) {
  omp_set_num_threads(std::max(1, options.threads));
  std::filesystem::create_directories(options.out_dir);
  Simulation<Dim> sim(scene);
  double initial_energy = sim.measures().total_energy();
  std::optional<std::int64_t> resumed_at;
  std::optional<Checkpoint<Dim>> checkpoint;
  std::vector<std::string> conformed;
  if (!options.resume_from.empty()) {
    checkpoint = read_checkpoint<Dim>(options.resume_from);
    resumed_at = checkpoint->clock.step;
    initial_energy = checkpoint->initial_energy;
    if (options.conform_arrays) conformed = sim.conform(checkpoint->particles);
    sim.restore(checkpoint->particles, checkpoint->clock, checkpoint->dissipated_energy, checkpoint->resorts);
  }
  std::unique_ptr<ProbeSet<Dim>> probes;
  ObserverChain<Dim> observers;
  ObservedFields needs = extra.needs;
  if (scene.probes.enabled) {
    probes = std::make_unique<ProbeSet<Dim>>(scene, sim);
    observers.add(probes.get());
    needs |= probes->needs();
  }
  observers.add(extra.observer);
  if (!observers.empty()) sim.set_observer(&observers, needs);
  std::vector<std::string> columns = kSeriesColumns;
  if (probes)
    for (std::string& column : probes->columns()) columns.push_back(std::move(column));
  const std::optional<std::int64_t> continued = options.continue_outputs ? resumed_at : std::nullopt;
  SeriesWriter series = continued ? SeriesWriter(options.out_dir / "series.csv", columns, *continued)
                                  : SeriesWriter(options.out_dir / "series.csv", columns);
  EventFile events(options.out_dir / "events.jsonl", continued);
  if (probes && checkpoint) probes->load(checkpoint->observers, sim, events.kept());
  CheckpointRing<Dim> checkpoints(options.out_dir, scene.output, initial_energy);
  std::size_t kicks_seen = 0;
  std::vector<double> row;
  // A resumed run's frames go to a file of their own (the first run's stay as they were).
  const std::string frame_stem = resumed_at ? fmt::format("frames-resumed-{:09d}", *resumed_at) : "frames";
  FrameWriter frames(options.out_dir, Dim, frame_stem);
  RunMetrics<Dim> metrics(scene, sim, initial_energy);
  if (!continued) {
    series_row(sim, probes.get(), row);
    series.row(row, hash_hex(sim.state_hash()));
  }
  const double frame_interval = scene.output.frame_interval;
  if (frame_interval > 0.0 && !resumed_at) write_frame(frames, sim);
  double next_frame_time = frame_interval;
  while (frame_interval > 0.0 && next_frame_time <= sim.clock().time * (1.0 + 1e-12))
    next_frame_time += frame_interval;

  ProgressLine progress(options.progress);
  std::string status = "completed", reason;
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  const RunPolicy policy = scene.probes.policy;
  while (!sim.reached_end_time() && (options.end_step < 0 || sim.clock().step < options.end_step)) {
    sim.step();
    metrics.after_step(sim);
    const StateMeasures& measures = sim.measures();
    // Under "continue" only an unusable state ends the run; J <= 0 alone is a finding like a kick.
    const bool blew_up =
        measures.state_unusable || (!measures.blow_up_reason.empty() && policy != RunPolicy::continue_run);
    const bool stop_for_kick = policy == RunPolicy::stop_at_kick && probes && probes->kicked();
    if (probes) events.write_new(probes->log(), options.progress);
    checkpoints.after_step(sim, scene.resolved, probes.get());
    const bool kick_found = probes && probes->kicks() > kicks_seen;
    if (kick_found) {
      kicks_seen = probes->kicks();
      checkpoints.pin_newest();
    }
    if (blew_up || stop_for_kick || sim.clock().step % scene.output.series_interval == 0 ||
        sim.reached_end_time() || sim.clock().step == options.end_step) {
      series_row(sim, probes.get(), row);
      series.row(row, hash_hex(sim.state_hash()));
    }
    // A frame at every kick's step too, for the kick pictures of `kickscope render` (it only reads the
    // state).
    if (kick_found || (frame_interval > 0.0 &&
                       (sim.clock().time >= next_frame_time * (1.0 - 1e-12) || blew_up || stop_for_kick))) {
      write_frame(frames, sim);
      while (frame_interval > 0.0 && next_frame_time <= sim.clock().time * (1.0 + 1e-12))
        next_frame_time += frame_interval;
    }
    if (blew_up) {
      status = "blew-up";
      reason = fmt::format("{} (particle {}) at step {}, t = {:.6g} s", sim.measures().blow_up_reason,
                           sim.measures().blow_up_particle_id, sim.clock().step, sim.clock().time);
      break;
    }
    if (stop_for_kick) {
      status = "kicked";
      reason = "stopped at the first kick (probes.policy stop_at_kick)";
      break;
    }
    progress.update(sim.clock().time, scene.end_time, sim.clock().step, elapsed());
  }
  const double wall = elapsed();
  progress.finish();
  series.flush();

  const StateMeasures& m = sim.measures();
  const double particle_steps = static_cast<double>(sim.particles().size()) * sim.clock().step;
  nlohmann::json summary = {
      {"case", options.case_name},
      {"scene", scene.resolved},
      {"status", status},
      {"steps", sim.clock().step},
      {"time", sim.clock().time},
      {"wall_seconds", wall},
      {"particle_steps_per_second", wall > 0.0 ? particle_steps / wall : 0.0},
      {"particles", sim.particles().size()},
      {"threads", std::max(1, options.threads)},
      {"state_hash", hash_hex(sim.state_hash())},
      {"first_kick", probes ? first_kick_json(probes->log()) : nlohmann::json(nullptr)},
      {"events",
       {{"total", probes ? probes->log().size() : 0},
        {"by_probe", probes ? nlohmann::json(probes->event_counts()) : nlohmann::json::object()}}},
      {"metrics",
       {{"kinetic_energy", m.kinetic_energy},
        {"gravitational_energy", m.gravitational_energy},
        {"stored_energy", m.stored_energy},
        {"dissipated_energy", sim.dissipated_energy()},
        {"initial_total_energy", initial_energy},
        {"energy_budget_residual", m.total_energy() + sim.dissipated_energy() - initial_energy},
        {"last_dt", sim.clock().last_dt}}},
      {"outputs",
       {{"series", "series.csv"},
        {"events", "events.jsonl"},
        {"checkpoints", checkpoints.summary()},
        {"frames", frames.frames_written() > 0 ? frame_stem + ".xdmf" : ""},
        {"frames_written", frames.frames_written()}}},
      {"version", KICKSCOPE_VERSION}};
  summary["metrics"].update(metrics.json(scene));
  if (probes && probes->energy())
    summary["metrics"]["energy_residual_transfers"] = probes->energy()->residual_transfers();
  if (!reason.empty()) summary["reason"] = reason;
  if (resumed_at)
    summary["resumed_from"] = {{"checkpoint", options.resume_from.string()},
                               {"step", *resumed_at},
                               {"conformed_arrays", conformed}};
  write_json_file(options.out_dir / "summary.json", summary);
  return summary;
}

}  // namespace

std::filesystem::path newest_usable_checkpoint(const std::filesystem::path& run_dir,
                                               std::vector<std::string>& skipped, std::int64_t at_most) {
  const std::vector<std::filesystem::path> files = list_checkpoints(run_dir / "checkpoints");
  for (auto file = files.rbegin(); file != files.rend(); ++file) {
    if (checkpoint_step(*file) > at_most) continue;
    try {
      if (checkpoint_dimension(*file) == 3)
        read_checkpoint<3>(*file);
      else
        read_checkpoint<2>(*file);
      return *file;
    } catch (const IoError& error) {
      skipped.push_back(error.what());
    }
  }
  const std::string bound =
      at_most < std::numeric_limits<std::int64_t>::max() ? fmt::format(" at or before step {}", at_most) : "";
  throw IoError(fmt::format("cannot resume (or replay): no usable checkpoint{} in {} (it has {})", bound,
                            (run_dir / "checkpoints").string(), files.size()));
}

nlohmann::json checkpoint_scene(const std::filesystem::path& checkpoint) {
  return checkpoint_dimension(checkpoint) == 3 ? read_checkpoint<3>(checkpoint).scene
                                               : read_checkpoint<2>(checkpoint).scene;
}

template <int Dim>
RunOutcome run_scene(const Scene& scene, const RunOptions& options, const ExtraObserver<Dim>& extra) {
  return {run_dimension<Dim>(scene, options, extra)};
}
template RunOutcome run_scene<2>(const Scene&, const RunOptions&, const ExtraObserver<2>&);
template RunOutcome run_scene<3>(const Scene&, const RunOptions&, const ExtraObserver<3>&);

RunOutcome run_case(const Scene& scene, const RunOptions& options) {
  return scene.dimension == 3 ? run_scene<3>(scene, options, {}) : run_scene<2>(scene, options, {});
}

std::string format_summary(const nlohmann::json& s, const std::filesystem::path& out_dir) {
  const nlohmann::json& scene = s["scene"];
  const nlohmann::json& m = s["metrics"];
  std::string text;
  text += fmt::format("kickscope run  {}  ({}D, {} particles)\n", s["scene"]["name"].get<std::string>(),
                      scene["domain"]["size"].size(), s["particles"].get<long long>());
  text += "  variant     " + describe_solver(scene) + "\n";
  text += "  material    " + describe_material(scene) + "\n";
  text += fmt::format("  status      {} at t = {:.4g} s after {} steps{}\n", s["status"].get<std::string>(),
                      s["time"].get<double>(), s["steps"].get<long long>(),
                      s.contains("reason") ? ": " + s["reason"].get<std::string>() : "");
  text += fmt::format("  speed       {:.2f} s wall, {} particle-steps/s on {} thread(s)\n",
                      s["wall_seconds"].get<double>(), with_si_prefix(s["particle_steps_per_second"].get<double>(), ""),
                      s["threads"].get<int>());
  text += fmt::format(
      "  energy      kinetic {:.4g} J, gravitational {:.4g} J, stored {:.4g} J, dissipated {:.4g} J\n",
      m["kinetic_energy"].get<double>(), m["gravitational_energy"].get<double>(),
      m["stored_energy"].get<double>(), m["dissipated_energy"].get<double>());
  text += fmt::format(
      "              budget residual E + D - E0 = {:.4g} J (E0 = {:.6g} J){}\n",
      m["energy_budget_residual"].get<double>(), m["initial_total_energy"].get<double>(),
      m.contains("energy_residual_transfers")
          ? fmt::format(", of it the transfers {:.4g} J", m["energy_residual_transfers"].get<double>())
          : "");
  text += fmt::format("  extremes    J in [{:.4f}, {:.4f}], max speed {:.3f} m/s, max effective CFL {:.3f}\n",
                      m["min_J"].get<double>(), m["max_J"].get<double>(), m["max_speed"].get<double>(),
                      m["max_effective_cfl"].get<double>());
  auto number_or_dash = [](const nlohmann::json& value) {
    return value.is_null() ? std::string("-") : fmt::format("{:.3g}", value.get<double>());
  };
  text += fmt::format("  metrics     survived {:.4g} s, energy budget error {}, peak memory {}\n",
                      m["time_survived"].get<double>(), number_or_dash(m["energy_budget_error"]),
                      with_si_prefix(m["peak_memory_bytes"].get<double>(), "B"));
  text += fmt::format(
      "  late 10 %   hydrostatic error {} (dynamic column weight {}), checkerboard {}, packing over-fill {}\n",
      number_or_dash(m["hydrostatic_error_late"]), number_or_dash(m["hydrostatic_error_dynamic_late"]),
      number_or_dash(m["checkerboard_index_late"]), number_or_dash(m["packing_overfill_late"]));
  if (m.contains("oscillation_period_error"))
    text +=
        fmt::format("  reference   oscillation period {} s against 4 H / c = {:.4g} s: error {}\n",
                    number_or_dash(m["oscillation_period"]), m["oscillation_period_reference"].get<double>(),
                    number_or_dash(m["oscillation_period_error"]));
  if (m.contains("surge_front_error"))
    text += fmt::format(
        "  reference   surge front against Martin & Moyce: RMS error {} a over {} of their points\n",
        number_or_dash(m["surge_front_error"]), m["surge_front_points"].get<int>());
  const nlohmann::json& kick = s["first_kick"];
  if (s["scene"]["probes"]["enabled"].get<bool>()) {
    std::string counts;
    for (const auto& [probe, count] : s["events"]["by_probe"].items())
      if (count.get<int>() > 0)
        counts += fmt::format("{}{} {}", counts.empty() ? "" : ", ", probe, count.get<int>());
    text += fmt::format("  events      {} in events.jsonl{}\n", s["events"]["total"].get<long long>(),
                        counts.empty() ? "" : " (" + counts + ")");
    text += kick.is_null()
                ? std::string("  first kick  none\n")
                : fmt::format("  first kick  step {}, t = {:.5g} s: {}\n", kick["step"].get<long long>(),
                              kick["time"].get<double>(), kick["message"].get<std::string>());
  }
  text += fmt::format("  state hash  {}\n", s["state_hash"].get<std::string>());
  text += fmt::format(
      "  output      {}/  summary.json, series.csv, events.jsonl{}{}\n", out_dir.string(),
      s["outputs"]["frames_written"].get<int>() > 0
          ? fmt::format(", {} ({} frames)", s["outputs"]["frames"].get<std::string>(),
                        s["outputs"]["frames_written"].get<int>())
          : "",
      s["outputs"]["checkpoints"]["written"].get<int>() > 0
          ? fmt::format(", checkpoints/ ({} written)", s["outputs"]["checkpoints"]["written"].get<int>())
          : "");
  return text;
}

}  // namespace ks
