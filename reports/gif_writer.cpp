#include "reports/gif_writer.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <gif_lib.h>
#include <unistd.h>

#include <stdexcept>
#include <vector>

#include "io/io_error.h"

namespace ks {

namespace {

void check(int result, GifFileType* gif, const std::filesystem::path& file, const char* what) {
  if (result != GIF_OK)
    throw IoError(
        fmt::format("{}: cannot write GIF {}: {}", file.string(), what, GifErrorString(gif->Error)));
}

}  // namespace

GifWriter::GifWriter(const std::filesystem::path& file, int width, int height, int delay_cs,
                     std::vector<Rgb> palette)
    : file_(file), width_(width), height_(height), delay_cs_(delay_cs), palette_(std::move(palette)) {
  if (palette_.size() < 2 || palette_.size() > 256)
    throw std::invalid_argument(fmt::format("GifWriter: a palette of {} colours", palette_.size()));
  // Created here rather than by giflib, which would make the file readable by its owner only (removed
  // first: an existing file keeps its mode).
  std::error_code ignored;
  std::filesystem::remove(file, ignored);
  const int fd = open(file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0666);
  int error = 0;
  if (fd < 0 || !(gif_ = EGifOpenFileHandle(fd, &error))) {
    if (fd >= 0) ::close(fd);
    throw IoError(fmt::format("{}: cannot create GIF", file.string()));
  }
  EGifSetGifVersion(gif_, true);                                  // GIF89a: animation needs its extensions
  std::vector<GifColorType> colours(256, GifColorType{0, 0, 0});  // a colour map has 2^k entries
  for (std::size_t i = 0; i < palette_.size(); ++i)
    colours[i] = {palette_[i][0], palette_[i][1], palette_[i][2]};
  ColorMapObject* map = GifMakeMapObject(256, colours.data());
  const int result = EGifPutScreenDesc(gif_, width, height, 8, 0, map);
  GifFreeMapObject(map);
  check(result, gif_, file_, "header");
  // The NETSCAPE2.0 application extension: loop forever (count 0).
  const GifByteType loop[] = {1, 0, 0};
  check(EGifPutExtensionLeader(gif_, APPLICATION_EXT_FUNC_CODE), gif_, file_, "loop extension");
  check(EGifPutExtensionBlock(gif_, 11, "NETSCAPE2.0"), gif_, file_, "loop extension");
  check(EGifPutExtensionBlock(gif_, 3, loop), gif_, file_, "loop extension");
  check(EGifPutExtensionTrailer(gif_), gif_, file_, "loop extension");
}

GifWriter::~GifWriter() {
  if (gif_) EGifCloseFile(gif_, nullptr);
}

std::uint8_t GifWriter::nearest(std::uint32_t rgb) {
  if (const auto it = nearest_.find(rgb); it != nearest_.end()) return it->second;
  const int r = (rgb >> 16) & 0xff, g = (rgb >> 8) & 0xff, b = rgb & 0xff;
  std::size_t best = 0;
  int best_distance = 1 << 30;
  for (std::size_t i = 0; i < palette_.size(); ++i) {  // the first of equals wins: deterministic
    const int dr = r - palette_[i][0], dg = g - palette_[i][1], db = b - palette_[i][2];
    const int distance = dr * dr + dg * dg + db * db;
    if (distance < best_distance) best = i, best_distance = distance;
  }
  return nearest_[rgb] = static_cast<std::uint8_t>(best);
}

void GifWriter::add_frame(const std::uint8_t* argb, int stride) {
  std::vector<GifByteType> row_indices(static_cast<std::size_t>(width_));
  GraphicsControlBlock control{DISPOSAL_UNSPECIFIED, false, delay_cs_, NO_TRANSPARENT_COLOR};
  GifByteType extension[4];
  EGifGCBToExtension(&control, extension);
  check(EGifPutExtension(gif_, GRAPHICS_EXT_FUNC_CODE, 4, extension), gif_, file_, "frame");
  check(EGifPutImageDesc(gif_, 0, 0, width_, height_, false, nullptr), gif_, file_, "frame");
  for (int y = 0; y < height_; ++y) {
    const auto* row = reinterpret_cast<const std::uint32_t*>(argb + static_cast<std::size_t>(y) * stride);
    for (int x = 0; x < width_; ++x) row_indices[x] = nearest(row[x] & 0xffffff);
    check(EGifPutLine(gif_, row_indices.data(), width_), gif_, file_, "frame");
  }
}

void GifWriter::close() {
  int error = 0;
  GifFileType* gif = gif_;
  gif_ = nullptr;
  if (EGifCloseFile(gif, &error) != GIF_OK)
    throw IoError(fmt::format("{}: cannot finish GIF: {}", file_.string(), GifErrorString(error)));
}

}  // namespace ks
