#pragma once
/// @file png.hpp
/// @brief RGB images, and PNG files of them (libpng): previews, renders, plots.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace medspring {

/// @brief An 8-bit RGB raster, rows top to bottom.
struct RgbImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> pixels;  ///< width * height * 3

  RgbImage() = default;
  RgbImage(int w, int h, std::uint8_t grey = 0)
      : width(w), height(h), pixels(static_cast<size_t>(w) * h * 3, grey) {}
  void set(int x, int y, std::uint8_t r, std::uint8_t g, std::uint8_t b) {
    if (x < 0 || y < 0 || x >= width || y >= height) return;
    std::uint8_t* p = &pixels[(static_cast<size_t>(y) * width + x) * 3];
    p[0] = r;
    p[1] = g;
    p[2] = b;
  }
  const std::uint8_t* at(int x, int y) const {
    return &pixels[(static_cast<size_t>(y) * width + x) * 3];
  }
};

/// @brief Encodes an image as PNG bytes.
std::string encode_png(const RgbImage& image);

/// @brief Writes a PNG exactly to `path` (callers stage temporary names).
/// @throws InputError when it cannot be written
void write_png(const std::filesystem::path& path, const RgbImage& image);

/// @brief Decodes an 8-bit RGB or RGBA, non-interlaced PNG (what renderers and screenshots
/// write; alpha is dropped). @throws InputError naming `name` for anything else or a damaged file
RgbImage decode_png(const std::string& bytes, const std::string& name);

/// @brief Places images side by side (top-aligned) with `gap` pixels of `background` between.
RgbImage hstack(const std::vector<RgbImage>& images, int gap = 4, std::uint8_t background = 0);

}  // namespace medspring
