#include "medspring/core/png.hpp"

#include <png.h>

#include <algorithm>
#include <cstring>
#include <fstream>

#include "medspring/core/error.hpp"

namespace medspring {

namespace {

// libpng reports a problem through its error callback, which must not return: it throws
// this (libpng is C, but built to let a C++ exception pass through its frames).
struct PngFailure {
  std::string what;
};

void on_error(png_structp, png_const_charp message) {
  throw PngFailure{message};
}
void on_warning(png_structp, png_const_charp) {}

void append(png_structp png, png_bytep data, png_size_t length) {
  auto* out = static_cast<std::string*>(png_get_io_ptr(png));
  out->append(reinterpret_cast<const char*>(data), length);
}

struct Reader {
  const std::string& bytes;
  size_t at = 0;
};

void take(png_structp png, png_bytep data, png_size_t length) {
  auto* r = static_cast<Reader*>(png_get_io_ptr(png));
  if (length > r->bytes.size() - r->at) throw PngFailure{"the file ends early"};
  std::memcpy(data, r->bytes.data() + r->at, length);
  r->at += length;
}

}  // namespace

std::string encode_png(const RgbImage& img) {
  std::string out;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, on_error, on_warning);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!info) {
    png_destroy_write_struct(&png, nullptr);
    throw std::bad_alloc();
  }
  try {
    png_set_write_fn(png, &out, append, nullptr);
    png_set_IHDR(png, info, static_cast<png_uint_32>(img.width),
                 static_cast<png_uint_32>(img.height), 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    for (int y = 0; y < img.height; ++y)
      png_write_row(
          png, const_cast<png_bytep>(img.pixels.data() + static_cast<size_t>(y) * img.width * 3));
    png_write_end(png, nullptr);
  } catch (const PngFailure& f) {
    png_destroy_write_struct(&png, &info);
    throw std::runtime_error("PNG encoding failed: " + f.what);
  }
  png_destroy_write_struct(&png, &info);
  return out;
}

void write_png(const std::filesystem::path& path, const RgbImage& image) {
  std::ofstream out(path, std::ios::binary);
  const std::string bytes = encode_png(image);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) throw InputError(path.string(), "cannot write the PNG");
}

RgbImage decode_png(const std::string& bytes, const std::string& name) {
  if (bytes.size() < 8 || png_sig_cmp(reinterpret_cast<png_const_bytep>(bytes.data()), 0, 8) != 0)
    throw InputError(name, "is not a PNG image");
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, nullptr, on_error, on_warning);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!info) {
    png_destroy_read_struct(&png, nullptr, nullptr);
    throw std::bad_alloc();
  }
  Reader reader{bytes};
  RgbImage img;
  try {
    png_set_read_fn(png, &reader, take);
    png_read_info(png, info);
    const int type = png_get_color_type(png, info), depth = png_get_bit_depth(png, info);
    if (depth != 8 || (type != PNG_COLOR_TYPE_RGB && type != PNG_COLOR_TYPE_RGB_ALPHA) ||
        png_get_interlace_type(png, info) != PNG_INTERLACE_NONE)
      throw PngFailure{"expected an 8-bit RGB or RGBA, non-interlaced PNG"};
    if (type == PNG_COLOR_TYPE_RGB_ALPHA) png_set_strip_alpha(png);
    png_read_update_info(png, info);
    img = RgbImage(static_cast<int>(png_get_image_width(png, info)),
                   static_cast<int>(png_get_image_height(png, info)));
    for (int y = 0; y < img.height; ++y)
      png_read_row(png, img.pixels.data() + static_cast<size_t>(y) * img.width * 3, nullptr);
    png_read_end(png, nullptr);
  } catch (const PngFailure& f) {
    png_destroy_read_struct(&png, &info, nullptr);
    throw InputError(name, "is not a readable PNG: " + f.what);
  }
  png_destroy_read_struct(&png, &info, nullptr);
  return img;
}

RgbImage hstack(const std::vector<RgbImage>& images, int gap, std::uint8_t background) {
  int w = 0, h = 0;
  for (const auto& im : images) {
    w += im.width;
    h = std::max(h, im.height);
  }
  w += gap * std::max<int>(0, static_cast<int>(images.size()) - 1);
  RgbImage out(w, h, background);
  int x0 = 0;
  for (const auto& im : images) {
    for (int y = 0; y < im.height; ++y)
      for (int x = 0; x < im.width; ++x) {
        const auto* p = im.at(x, y);
        out.set(x0 + x, y, p[0], p[1], p[2]);
      }
    x0 += im.width + gap;
  }
  return out;
}

}  // namespace medspring
