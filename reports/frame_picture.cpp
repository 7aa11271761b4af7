#include "reports/frame_picture.h"

#include <cairo.h>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "io/io_error.h"

namespace ks {

namespace {

constexpr double kMargin = 16.0, kLineHeight = 16.0, kBarWidth = 16.0, kBarGap = 14.0, kLabelWidth = 78.0;
constexpr int kCaptionLines = 3;
constexpr const char* kFont = "DejaVu Sans";

// Writes `text` with its left end at (x, y), shrunk to fit `max_width` pixels.
void show_text(cairo_t* cr, const std::string& text, double x, double y, double size, double max_width) {
  cairo_set_font_size(cr, size);
  cairo_text_extents_t extents;
  cairo_text_extents(cr, text.c_str(), &extents);
  if (extents.x_advance > max_width) cairo_set_font_size(cr, size * max_width / extents.x_advance);
  cairo_move_to(cr, x, y);
  cairo_show_text(cr, text.c_str());
}

// The smallest of 1, 2, 2.5, 5 times a power of ten at least `rough`: colour bar ticks at round values.
double tick_step(double rough) {
  const double power = std::pow(10.0, std::floor(std::log10(rough)));
  for (const double factor : {1.0, 2.0, 2.5, 5.0})
    if (factor * power >= rough) return factor * power;
  return 10.0 * power;
}

}  // namespace

std::array<double, 3> viridis(double fraction) {
  // viridis (van der Walt & Smith, matplotlib) sampled at 0, 0.1, ..., 1; linear in between.
  static constexpr std::array<std::array<double, 3>, 11> stops = {{{0x44, 0x01, 0x54},
                                                                   {0x48, 0x24, 0x75},
                                                                   {0x41, 0x44, 0x87},
                                                                   {0x35, 0x5f, 0x8d},
                                                                   {0x2a, 0x78, 0x8e},
                                                                   {0x21, 0x91, 0x8c},
                                                                   {0x22, 0xa8, 0x84},
                                                                   {0x44, 0xbf, 0x70},
                                                                   {0x7a, 0xd1, 0x51},
                                                                   {0xbd, 0xdf, 0x26},
                                                                   {0xfd, 0xe7, 0x25}}};
  const double t = std::clamp(std::isfinite(fraction) ? fraction : 1.0, 0.0, 1.0) * 10.0;
  const int i = std::min(9, static_cast<int>(t));
  const double w = t - i;
  std::array<double, 3> rgb;
  for (int c = 0; c < 3; ++c) rgb[c] = ((1.0 - w) * stops[i][c] + w * stops[i + 1][c]) / 255.0;
  return rgb;
}

FramePicture::FramePicture(const PictureStyle& style)
    : style_(style),
      box_width_px_(std::round(style.domain_size[0] * style.pixels_per_metre)),
      view_height_px_(std::round(style.view_height * style.pixels_per_metre)),
      bar_height_px_(std::clamp(view_height_px_ - 60.0, 160.0, 360.0)),
      domain_left_(kMargin),
      domain_top_(kMargin + kCaptionLines * kLineHeight + 8.0),
      bar_left_(kMargin + box_width_px_ + kBarGap),
      surface_(nullptr, cairo_surface_destroy) {
  width_ = static_cast<int>(bar_left_ + kBarWidth + kLabelWidth);
  height_ = static_cast<int>(domain_top_ + std::max(view_height_px_, bar_height_px_ + 60.0) + kMargin);
  surface_.reset(cairo_image_surface_create(CAIRO_FORMAT_ARGB32, width_, height_));
}

FramePicture::~FramePicture() = default;

void FramePicture::draw(const Frame& frame, const std::vector<std::string>& caption,
                        const std::optional<Outline>& outline) {
  cairo_t* cr = cairo_create(surface_.get());
  const double s = style_.pixels_per_metre;
  const double box_w = box_width_px_, box_h = view_height_px_;
  auto px = [&](double x) { return domain_left_ + x * s; };
  auto py = [&](double y) { return domain_top_ + box_h - y * s; };  // y up in the box, down in the image
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  cairo_select_font_face(cr, kFont, CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);

  cairo_set_source_rgb(cr, 0, 0, 0);
  for (std::size_t line = 0; line < caption.size() && line < kCaptionLines; ++line)
    show_text(cr, caption[line], kMargin, kMargin + (line + 1) * kLineHeight - 4.0, line == 0 ? 13.0 : 11.0,
              width_ - 2 * kMargin);

  // Particles, clipped to the box (a blown-up run's particles may be far outside it).
  cairo_save(cr);
  cairo_rectangle(cr, px(0), domain_top_, box_w, box_h);
  cairo_clip(cr);
  cairo_set_antialias(cr, CAIRO_ANTIALIAS_NONE);
  const std::vector<double>& pressure = frame.fields.at("pressure");
  // One pixel more than the spacing: without antialiasing, exact-size squares leave moire gaps between them.
  const double side = std::ceil(style_.particle_spacing * s) + 1.0;
  const double range = style_.pressure_max - style_.pressure_min;
  for (std::size_t p = 0; p < frame.count; ++p) {
    const double x = frame.position[2 * p], y = frame.position[2 * p + 1];
    if (!std::isfinite(x) || !std::isfinite(y)) continue;
    const auto rgb = viridis((pressure[p] - style_.pressure_min) / range);
    cairo_set_source_rgb(cr, rgb[0], rgb[1], rgb[2]);
    cairo_rectangle(cr, px(x) - 0.5 * side, py(y) - 0.5 * side, side, side);
    cairo_fill(cr);
  }
  cairo_restore(cr);

  // The walls and the floor; the top is the box's lid, or a dashed line where the view stops below it.
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_line_width(cr, 1.0);
  cairo_move_to(cr, px(0) - 0.5, domain_top_ - 0.5);
  cairo_line_to(cr, px(0) - 0.5, domain_top_ + box_h + 0.5);
  cairo_line_to(cr, px(0) + box_w + 0.5, domain_top_ + box_h + 0.5);
  cairo_line_to(cr, px(0) + box_w + 0.5, domain_top_ - 0.5);
  cairo_stroke(cr);
  const bool cropped = style_.view_height < style_.domain_size[1];
  if (cropped) {
    const double dash = 4.0;
    cairo_set_dash(cr, &dash, 1, 0.0);
    cairo_set_source_rgb(cr, 0.5, 0.5, 0.5);
  }
  cairo_move_to(cr, px(0) - 0.5, domain_top_ - 0.5);
  cairo_line_to(cr, px(0) + box_w + 0.5, domain_top_ - 0.5);
  cairo_stroke(cr);
  cairo_set_dash(cr, nullptr, 0, 0.0);
  if (cropped) {
    cairo_set_source_rgb(cr, 0.4, 0.4, 0.4);
    show_text(
        cr,
        fmt::format("y = {:.2g} m (the box goes on to {:.3g} m)", style_.view_height, style_.domain_size[1]),
        px(0) + 4.0, domain_top_ + 12.0, 10.0, box_w - 8.0);
  }

  if (outline) {
    const double pad = style_.particle_spacing;  // the box of the region's particle centres, plus their size
    const double x0 = px(outline->min[0] - pad), x1 = px(outline->max[0] + pad);
    const double y0 = py(outline->max[1] + pad), y1 = py(outline->min[1] - pad);
    cairo_set_source_rgb(cr, 0.85, 0.1, 0.1);
    cairo_set_line_width(cr, 2.0);
    cairo_rectangle(cr, x0, y0, std::max(3.0, x1 - x0), std::max(3.0, y1 - y0));
    cairo_stroke(cr);
    cairo_set_font_size(cr, 12.0);
    cairo_text_extents_t extents;
    cairo_text_extents(cr, outline->label.c_str(), &extents);
    const double label_x = std::clamp(x0, px(0) + 2.0, px(0) + box_w - extents.x_advance - 2.0);
    const double label_y = y0 - 6.0 > domain_top_ + 14.0 ? y0 - 6.0 : y1 + 16.0;
    // On a white ground: over the particles, red on viridis would be unreadable.
    cairo_set_source_rgba(cr, 1, 1, 1, 0.85);
    cairo_rectangle(cr, label_x - 2.0, label_y - extents.height - 3.0, extents.x_advance + 4.0,
                    extents.height + 6.0);
    cairo_fill(cr);
    cairo_set_source_rgb(cr, 0.85, 0.1, 0.1);
    cairo_move_to(cr, label_x, label_y);
    cairo_show_text(cr, outline->label.c_str());
  }

  // The colour bar beside the box's top, ticks in kPa.
  const double bar_top = domain_top_ + 18.0, bar_h = bar_height_px_;
  for (int row = 0; row < static_cast<int>(bar_h); ++row) {
    const auto rgb = viridis(1.0 - (row + 0.5) / bar_h);
    cairo_set_source_rgb(cr, rgb[0], rgb[1], rgb[2]);
    cairo_rectangle(cr, bar_left_, bar_top + row, kBarWidth, 1.0);
    cairo_fill(cr);
  }
  cairo_set_source_rgb(cr, 0, 0, 0);
  cairo_set_line_width(cr, 1.0);
  cairo_rectangle(cr, bar_left_ + 0.5, bar_top + 0.5, kBarWidth - 1, std::floor(bar_h) - 1);
  cairo_stroke(cr);
  show_text(cr, "pressure (kPa)", bar_left_ - 4.0, domain_top_ + 10.0, 11.0, width_ - bar_left_);
  const double step_kpa = tick_step(range / 1e3 / 6.0);
  for (double kpa = std::ceil(style_.pressure_min / 1e3 / step_kpa) * step_kpa;
       kpa <= style_.pressure_max / 1e3; kpa += step_kpa) {
    const double fraction = (kpa * 1e3 - style_.pressure_min) / range;
    const double y = std::round(bar_top + (1.0 - fraction) * (std::floor(bar_h) - 1));
    cairo_move_to(cr, bar_left_ + kBarWidth, y + 0.5);
    cairo_line_to(cr, bar_left_ + kBarWidth + 4.0, y + 0.5);
    cairo_stroke(cr);
    show_text(cr, fmt::format("{:g}", std::abs(kpa) < 1e-9 * step_kpa ? 0.0 : kpa),
              bar_left_ + kBarWidth + 6.0, y + 4.0, 10.0, kLabelWidth - 8.0);
  }
  show_text(cr, "colours clip", bar_left_ - 4.0, bar_top + bar_h + 16.0, 10.0, width_ - bar_left_);
  show_text(cr, "outside", bar_left_ - 4.0, bar_top + bar_h + 28.0, 10.0, width_ - bar_left_);
  cairo_destroy(cr);
  cairo_surface_flush(surface_.get());
}

void FramePicture::write_png(const std::filesystem::path& file) const {
  if (cairo_surface_write_to_png(surface_.get(), file.c_str()) != CAIRO_STATUS_SUCCESS)
    throw IoError("cannot write " + file.string());
}

const std::uint8_t* FramePicture::pixels() const {
  return cairo_image_surface_get_data(surface_.get());
}

int FramePicture::stride() const {
  return cairo_image_surface_get_stride(surface_.get());
}

}  // namespace ks
