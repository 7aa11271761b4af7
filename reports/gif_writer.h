#pragma once
// An animated GIF (giflib), looping forever, one frame at a time, every frame in one palette given by the
// caller: a palette made for the pictures keeps white white and the colour scale the same in every frame,
// which a per-frame quantizer does not.
#include <array>
#include <cstdint>
#include <filesystem>
#include <unordered_map>
#include <vector>

struct GifFileType;

namespace ks {

class GifWriter {
 public:
  using Rgb = std::array<std::uint8_t, 3>;
  // Throws IoError when the file cannot be created. delay_cs: hundredths of a second per frame; palette:
  // 2 to 256 colours.
  GifWriter(const std::filesystem::path& file, int width, int height, int delay_cs, std::vector<Rgb> palette);
  ~GifWriter();
  GifWriter(const GifWriter&) = delete;
  GifWriter& operator=(const GifWriter&) = delete;

  // Appends a frame of width x height ARGB32 pixels (cairo's layout), `stride` bytes a row, each pixel
  // written as the nearest palette colour.
  void add_frame(const std::uint8_t* argb, int stride);
  // Writes the trailer; throws IoError. The destructor closes without checking.
  void close();

 private:
  std::filesystem::path file_;
  std::uint8_t nearest(std::uint32_t rgb);

  int width_, height_, delay_cs_;
  std::vector<Rgb> palette_;
  std::unordered_map<std::uint32_t, std::uint8_t> nearest_;  // a cache: pictures have few distinct colours
  GifFileType* gif_ = nullptr;
};

}  // namespace ks
