#pragma once
// An animated GIF (giflib), looping forever, one frame at a time; each frame gets its own 256-colour
// palette (giflib's median-cut quantizer).
#include <cstdint>
#include <filesystem>

struct GifFileType;

namespace ks {

class GifWriter {
 public:
  // Throws IoError when the file cannot be created. delay_cs: hundredths of a second per frame.
  GifWriter(const std::filesystem::path& file, int width, int height, int delay_cs);
  ~GifWriter();
  GifWriter(const GifWriter&) = delete;
  GifWriter& operator=(const GifWriter&) = delete;

  // Appends a frame of width x height ARGB32 pixels (cairo's layout), `stride` bytes a row.
  void add_frame(const std::uint8_t* argb, int stride);
  // Writes the trailer; throws IoError. The destructor closes without checking.
  void close();

 private:
  std::filesystem::path file_;
  int width_, height_, delay_cs_;
  GifFileType* gif_ = nullptr;
};

}  // namespace ks
