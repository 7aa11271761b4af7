#pragma once
// One particle frame of a 2D run as a picture (cairo): the box, the particles coloured by pressure with a
// colour bar, caption lines (time, variant) above, and optionally a region outlined (a kick's).
#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "io/frames_hdf5.h"

struct _cairo_surface;

namespace ks {

struct PictureStyle {
  std::array<double, 2> domain_size{1.0, 2.0};  // m, the box
  double view_height = 2.0;  // m: the picture shows the box from the floor up to here (the water's part)
  double particle_spacing = 0.005;                // m, h / particles_per_cell: each particle's square
  double pressure_min = 0.0, pressure_max = 1.0;  // Pa, the colour bar's range (colours clip outside)
  double pixels_per_metre = 480.0;
};

struct Outline {
  std::array<double, 2> min, max;  // m
  std::string label;
};

class FramePicture {
 public:
  explicit FramePicture(const PictureStyle& style);
  ~FramePicture();
  FramePicture(const FramePicture&) = delete;
  FramePicture& operator=(const FramePicture&) = delete;

  // Draws the frame (its `pressure` field) over whatever was drawn before.
  void draw(const Frame& frame, const std::vector<std::string>& caption,
            const std::optional<Outline>& outline);
  void write_png(const std::filesystem::path& file) const;  // throws IoError

  int width() const { return width_; }
  int height() const { return height_; }
  // The pixels, cairo's ARGB32 (native-endian 32-bit words), `stride` bytes a row.
  const std::uint8_t* pixels() const;
  int stride() const;

 private:
  PictureStyle style_;
  int width_, height_;
  double box_width_px_, view_height_px_, bar_height_px_;
  double domain_left_, domain_top_, bar_left_;
  std::unique_ptr<_cairo_surface, void (*)(_cairo_surface*)> surface_;
};

// The colour of a value in [0, 1] (clamped): viridis, perceptually uniform and readable in grey.
std::array<double, 3> viridis(double fraction);

}  // namespace ks
