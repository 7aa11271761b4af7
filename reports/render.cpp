#include "reports/render.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>

#include "engine/analysis/hydrostatic.h"
#include "engine/scene/scene_description.h"
#include "io/frames_hdf5.h"
#include "io/io_error.h"
#include "reports/frame_picture.h"
#include "reports/gif_writer.h"
#include "reports/python_plots.h"
#include "reports/report_error.h"
#include "reports/run_folders.h"

namespace ks {

namespace {

constexpr int kGifDelayCentiseconds = 10;
constexpr double kBoxWidthPixels = 480.0;

// What a render needs of the resolved scene.
struct SceneFacts {
  std::array<double, 2> domain_size;
  double cell_size, particle_spacing, density, gravity, column_height;
};

SceneFacts scene_facts(nlohmann::json& scene, const std::filesystem::path& run_dir) {
  if (scene["domain"]["size"].size() != 2)
    throw ReportInputError(fmt::format("{}: kickscope render draws 2D runs; this one is {}D",
                                       run_dir.string(), scene["domain"]["size"].size()));
  SceneFacts facts;
  facts.domain_size = {scene["domain"]["size"][0].get<double>(), scene["domain"]["size"][1].get<double>()};
  facts.cell_size = scene["domain"]["cell_size"];
  nlohmann::json& body = scene["bodies"][0];
  facts.particle_spacing = facts.cell_size / body["particles_per_cell"].get<double>();
  facts.density = scene["materials"][body["material"].get<std::string>()]["density"];
  facts.gravity = std::hypot(scene["gravity"][0].get<double>(), scene["gravity"][1].get<double>());
  facts.column_height = 0.0;  // H, the top of the highest body: rho0 g H is the hydrostatic scale
  for (nlohmann::json& b : scene["bodies"])
    facts.column_height = std::max(facts.column_height, b["max"][1].get<double>());
  return facts;
}

// The height the pictures show: the highest any particle inside the box reached in any frame, at least
// 1.25 H, plus a margin, in tenths of a metre; the water of a dam break stays in the lower part of its box.
double view_height(const FrameReader& reader, const SceneFacts& facts) {
  double highest = 1.25 * facts.column_height;
  for (const std::int64_t step : reader.steps()) {
    const Frame frame = reader.read(step);
    for (std::size_t p = 0; p < frame.count; ++p) {
      const double x = frame.position[2 * p], y = frame.position[2 * p + 1];
      if (x >= 0.0 && x <= facts.domain_size[0] && y >= 0.0 && y <= facts.domain_size[1])
        highest = std::max(highest, y);
    }
  }
  return std::min(facts.domain_size[1], std::ceil((highest + 0.05) * 10.0) / 10.0);
}

// The GIF's colours: the colour scale finely, greys for the text and the box, reds for a kick's outline.
std::vector<GifWriter::Rgb> picture_palette() {
  std::vector<GifWriter::Rgb> palette;
  auto add = [&](double r, double g, double b) {
    palette.push_back({static_cast<std::uint8_t>(std::lround(255 * r)),
                       static_cast<std::uint8_t>(std::lround(255 * g)),
                       static_cast<std::uint8_t>(std::lround(255 * b))});
  };
  constexpr int kScale = 200, kGreys = 40, kReds = 16;
  for (int i = 0; i < kScale; ++i) {
    const auto rgb = viridis(i / (kScale - 1.0));
    add(rgb[0], rgb[1], rgb[2]);
  }
  for (int i = 0; i < kGreys; ++i) add(i / (kGreys - 1.0), i / (kGreys - 1.0), i / (kGreys - 1.0));
  for (int i = 0; i < kReds; ++i) {  // from the outline's red towards white (its label's anti-aliased edge)
    const double w = i / (kReds - 1.0);
    add(0.85 + 0.15 * w, 0.1 + 0.9 * w, 0.1 + 0.9 * w);
  }
  return palette;
}

struct KickEvent {
  int line;  // its line in events.jsonl, from 0 (replay --event takes it)
  std::int64_t step;
  double time;
  Outline outline;
};

std::vector<KickEvent> kick_events(const std::filesystem::path& file) {
  std::vector<KickEvent> kicks;
  std::ifstream in(file);
  int line_number = 0;
  for (std::string line; std::getline(in, line); ++line_number) {
    const nlohmann::json event = nlohmann::json::parse(line);
    if (event["level"] != "kick" || !event["where"].contains("box")) continue;
    const nlohmann::json& box = event["where"]["box"];
    kicks.push_back({line_number, event["step"].get<std::int64_t>(), event["time"].get<double>(),
                     Outline{{box["min"][0].get<double>(), box["min"][1].get<double>()},
                             {box["max"][0].get<double>(), box["max"][1].get<double>()},
                             fmt::format("kick {}: {} particles, up to {:.3g} g", line_number,
                                         event["where"].value("particle_count", 0),
                                         event["details"].value("max_acceleration_g", 0.0))}});
  }
  return kicks;
}

// A frame's pressures against depth below the top particle of their cell column, with the
// column-weight reference of docs/physics.md (src/engine/analysis/hydrostatic.h), for pressure_depth.py.
void write_pressure_depth(const Frame& frame, const SceneFacts& facts, const std::filesystem::path& file) {
  Particles<2> particles;
  particles.position.resize(frame.count);
  for (std::size_t p = 0; p < frame.count; ++p)
    particles.position[p] = {frame.position[2 * p], frame.position[2 * p + 1]};
  particles.mass = frame.fields.at("mass");
  const std::vector<double> reference =
      column_weight_pressure(particles, facts.cell_size, facts.particle_spacing, facts.gravity);
  std::map<long, double> top;  // per cell column
  auto column = [&](std::size_t p) {
    return static_cast<long>(std::floor(particles.position[p][0] / facts.cell_size));
  };
  for (std::size_t p = 0; p < frame.count; ++p) {
    auto [it, fresh] = top.try_emplace(column(p), particles.position[p][1]);
    if (!fresh) it->second = std::max(it->second, particles.position[p][1]);
  }
  std::ofstream out(file, std::ios::trunc);
  out << "x,y,depth,pressure,column_weight_pressure\n";
  const std::vector<double>& pressure = frame.fields.at("pressure");
  for (std::size_t p = 0; p < frame.count; ++p)
    out << fmt::format("{},{},{},{},{}\n", particles.position[p][0], particles.position[p][1],
                       top[column(p)] - particles.position[p][1], pressure[p], reference[p]);
  out.close();
  if (!out) throw IoError("cannot write " + file.string());
}

}  // namespace

RenderOutcome render_run(const std::filesystem::path& run_dir, const RenderOptions& options) {
  // Not const: a key a summary lacks then reads as null and fails as a type error, where a const
  // operator[] would be undefined behaviour.
  nlohmann::json summary = read_run_summary(run_dir);
  nlohmann::json& scene = summary["scene"];
  const SceneFacts facts = scene_facts(scene, run_dir);
  if (summary["outputs"].value("frames", "").empty() || !std::filesystem::exists(run_dir / "frames.h5"))
    throw ReportInputError(fmt::format("{}: no frames.h5 (the run wrote no frames: output.frame_interval 0?)",
                                       run_dir.string()));
  const FrameReader reader(run_dir / "frames.h5");
  if (reader.steps().empty())
    throw ReportInputError(fmt::format("{}: frames.h5 holds no frame", run_dir.string()));

  RenderOutcome outcome;
  outcome.folder = run_dir / "render";
  std::filesystem::create_directories(outcome.folder / "frames");
  PictureStyle style;
  style.domain_size = facts.domain_size;
  style.particle_spacing = facts.particle_spacing;
  // Hydrostatic scale rho0 g H at the top; a little tension shows below 0 (checker-boarding swings both
  // ways).
  const double scale = facts.density * facts.gravity * facts.column_height;
  style.pressure_min = -0.25 * scale, style.pressure_max = 1.25 * scale;
  style.pixels_per_metre = kBoxWidthPixels / facts.domain_size[0];
  style.view_height = view_height(reader, facts);
  FramePicture picture(style);
  auto caption = [&](const Frame& frame, const std::string& what) {
    return std::vector<std::string>{
        fmt::format("{}   t = {:.3f} s   step {}{}", scene["name"].get<std::string>(), frame.time, frame.step,
                    what),
        describe_solver(scene), describe_material(scene)};
  };

  GifWriter gif(outcome.folder / "run.gif", picture.width(), picture.height(), kGifDelayCentiseconds,
                picture_palette());
  for (const std::int64_t step : reader.steps()) {
    const Frame frame = reader.read(step);
    picture.draw(frame, caption(frame, ""), std::nullopt);
    picture.write_png(outcome.folder / "frames" / fmt::format("frame-{:09d}.png", step));
    gif.add_frame(picture.pixels(), picture.stride());
    ++outcome.frames;
  }
  gif.close();

  for (const KickEvent& kick : kick_events(run_dir / "events.jsonl")) {
    if (!std::binary_search(reader.steps().begin(), reader.steps().end(), kick.step)) {
      outcome.notes.push_back(fmt::format(
          "kick {} (step {}): no frame at its step (a run older than kick frames)", kick.line, kick.step));
      continue;
    }
    const Frame frame = reader.read(kick.step);
    picture.draw(frame, caption(frame, fmt::format("   kick (events.jsonl line {})", kick.line)),
                 kick.outline);
    const std::string name = fmt::format("kick-{:03d}-step-{:09d}.png", kick.line, kick.step);
    picture.write_png(outcome.folder / name);
    outcome.kick_pictures.push_back(name);
  }

  if (!options.plots) return outcome;
  run_plot_script("energy.py", {run_dir.string(), (outcome.folder / "energy.png").string()});
  outcome.plots.push_back("energy.png");
  // The latest state the kicks have not touched yet: the last frame before the first kick, else the last.
  std::int64_t late_step = reader.steps().back();
  if (summary["first_kick"].is_object()) {
    const auto before = std::lower_bound(reader.steps().begin(), reader.steps().end(),
                                         summary["first_kick"]["step"].get<std::int64_t>());
    if (before != reader.steps().begin()) late_step = *std::prev(before);
  }
  const Frame last = reader.read(late_step);
  if (!last.fields.count("mass")) {
    outcome.notes.push_back("pressure_depth.png: the frames have no particle mass (a run older than it)");
    return outcome;
  }
  write_pressure_depth(last, facts, outcome.folder / "pressure_depth.csv");
  run_plot_script(
      "pressure_depth.py",
      {(outcome.folder / "pressure_depth.csv").string(), (outcome.folder / "pressure_depth.png").string(),
       fmt::format("{}", last.time), fmt::format("{}", facts.density), fmt::format("{}", facts.gravity),
       fmt::format("{}", facts.column_height), scene["name"].get<std::string>()});
  outcome.plots.push_back("pressure_depth.png");
  return outcome;
}

}  // namespace ks
