#pragma once
// Checks of the image files the reports write: a PNG's or a GIF's signature and size, read from its header.
#include <catch2/catch.hpp>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

namespace ks_test {

inline std::string read_bytes(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

inline std::uint32_t big_endian_32(const std::string& bytes, std::size_t at) {
  std::uint32_t value = 0;
  for (std::size_t i = 0; i < 4; ++i) value = value << 8 | static_cast<unsigned char>(bytes[at + i]);
  return value;
}

struct ImageSize {
  std::uint32_t width = 0, height = 0;
  bool operator==(const ImageSize&) const = default;
};

// A PNG's size from its IHDR chunk, which must come first after the signature.
inline ImageSize png_size(const std::filesystem::path& file) {
  const std::string bytes = read_bytes(file);
  INFO(file.string());
  REQUIRE(bytes.size() > 33);
  REQUIRE(bytes.substr(0, 8) == std::string("\x89PNG\r\n\x1a\n", 8));
  REQUIRE(bytes.substr(12, 4) == "IHDR");
  return {big_endian_32(bytes, 16), big_endian_32(bytes, 20)};
}

// A GIF89a's logical screen size (little-endian), once its header and its closing trailer are there.
inline ImageSize gif_size(const std::filesystem::path& file) {
  const std::string bytes = read_bytes(file);
  INFO(file.string());
  REQUIRE(bytes.size() > 13);
  REQUIRE(bytes.substr(0, 6) == "GIF89a");
  REQUIRE(static_cast<unsigned char>(bytes.back()) == 0x3b);  // the trailer: the file was finished
  auto little = [&](std::size_t at) {
    return static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[at]) |
                                      static_cast<unsigned char>(bytes[at + 1]) << 8);
  };
  return {little(6), little(8)};
}

}  // namespace ks_test
