#include "reports/gif_writer.h"

#include <fmt/format.h>
#include <gif_lib.h>

#include <vector>

#include "core/errors.h"

namespace ks {

namespace {

void check(int result, GifFileType* gif, const std::filesystem::path& file, const char* what) {
  if (result != GIF_OK)
    throw IoError(fmt::format("{}: cannot write GIF {}: {}", file.string(), what, GifErrorString(gif->Error)));
}

}  // namespace

GifWriter::GifWriter(const std::filesystem::path& file, int width, int height, int delay_cs)
    : file_(file), width_(width), height_(height), delay_cs_(delay_cs) {
  int error = 0;
  gif_ = EGifOpenFileName(file.c_str(), false, &error);
  if (!gif_) throw IoError(fmt::format("{}: cannot create GIF: {}", file.string(), GifErrorString(error)));
  EGifSetGifVersion(gif_, true);  // GIF89a: animation needs its extensions
  check(EGifPutScreenDesc(gif_, width, height, 8, 0, nullptr), gif_, file_, "header");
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

void GifWriter::add_frame(const std::uint8_t* argb, int stride) {
  const std::size_t n = static_cast<std::size_t>(width_) * height_;
  std::vector<GifByteType> red(n), green(n), blue(n), indices(n);
  for (int y = 0; y < height_; ++y) {
    const auto* row = reinterpret_cast<const std::uint32_t*>(argb + static_cast<std::size_t>(y) * stride);
    for (int x = 0; x < width_; ++x) {
      const std::size_t i = static_cast<std::size_t>(y) * width_ + x;
      red[i] = (row[x] >> 16) & 0xff, green[i] = (row[x] >> 8) & 0xff, blue[i] = row[x] & 0xff;
    }
  }
  int colours = 256;
  std::vector<GifColorType> palette(256);
  if (GifQuantizeBuffer(width_, height_, &colours, red.data(), green.data(), blue.data(), indices.data(),
                        palette.data()) != GIF_OK)
    throw IoError(fmt::format("{}: cannot quantize a frame", file_.string()));
  ColorMapObject* map = GifMakeMapObject(256, palette.data());
  GraphicsControlBlock control{DISPOSAL_UNSPECIFIED, false, delay_cs_, NO_TRANSPARENT_COLOR};
  GifByteType extension[4];
  EGifGCBToExtension(&control, extension);
  int result = EGifPutExtension(gif_, GRAPHICS_EXT_FUNC_CODE, 4, extension);
  if (result == GIF_OK) result = EGifPutImageDesc(gif_, 0, 0, width_, height_, false, map);
  for (int y = 0; result == GIF_OK && y < height_; ++y)
    result = EGifPutLine(gif_, indices.data() + static_cast<std::size_t>(y) * width_, width_);
  GifFreeMapObject(map);
  check(result, gif_, file_, "frame");
}

void GifWriter::close() {
  int error = 0;
  GifFileType* gif = gif_;
  gif_ = nullptr;
  if (EGifCloseFile(gif, &error) != GIF_OK)
    throw IoError(fmt::format("{}: cannot finish GIF: {}", file_.string(), GifErrorString(error)));
}

}  // namespace ks
