#pragma once
// `kickscope render DIR`: pictures of one 2D run in DIR/render/: a PNG of every particle frame (coloured by
// pressure, with the time and the variant), the animation run.gif, a picture of each kick with its region
// outlined, and the matplotlib plots energy.png (energy terms against time, kicks marked) and
// pressure_depth.png (particle pressures against depth with the hydrostatic references, in the last frame
// before the first kick, or the last frame).
#include <filesystem>
#include <string>
#include <vector>

namespace ks {

struct RenderOptions {
  bool plots = true;  // the matplotlib plots (need python3 with matplotlib)
};

struct RenderOutcome {
  std::filesystem::path folder;            // DIR/render
  int frames = 0;                          // frame PNGs, also the GIF's frames
  std::vector<std::string> kick_pictures;  // file names in folder
  std::vector<std::string> plots;          // file names in folder
  std::vector<std::string> notes;          // what could not be drawn, and why
};

// Throws ReportInputError for a folder that is no run of a 2D scene with frames, IoError or PlotError
// when an output cannot be made.
RenderOutcome render_run(const std::filesystem::path& run_dir, const RenderOptions& options);

}  // namespace ks
