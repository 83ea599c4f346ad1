#include "medspring/core/png.hpp"

#include <zlib.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>

#include "medspring/core/error.hpp"

namespace medspring {

namespace {

void put32(std::string& s, std::uint32_t v) {
  s += static_cast<char>(v >> 24);
  s += static_cast<char>(v >> 16);
  s += static_cast<char>(v >> 8);
  s += static_cast<char>(v);
}

void chunk(std::string& out, const char* type, const std::string& data) {
  put32(out, static_cast<std::uint32_t>(data.size()));
  const std::string body = std::string(type, 4) + data;
  out += body;
  put32(out, static_cast<std::uint32_t>(crc32(0, reinterpret_cast<const Bytef*>(body.data()),
                                              static_cast<uInt>(body.size()))));
}

}  // namespace

std::string encode_png(const RgbImage& img) {
  std::string raw;
  raw.reserve(static_cast<size_t>(img.height) * (img.width * 3 + 1));
  for (int y = 0; y < img.height; ++y) {
    raw += '\0';  // filter: none
    raw.append(reinterpret_cast<const char*>(img.at(0, y)), static_cast<size_t>(img.width) * 3);
  }
  uLongf size = compressBound(static_cast<uLong>(raw.size()));
  std::string z(size, '\0');
  compress2(reinterpret_cast<Bytef*>(z.data()), &size, reinterpret_cast<const Bytef*>(raw.data()),
            static_cast<uLong>(raw.size()), 6);
  z.resize(size);
  std::string out = "\x89PNG\r\n\x1a\n";
  std::string ihdr;
  put32(ihdr, static_cast<std::uint32_t>(img.width));
  put32(ihdr, static_cast<std::uint32_t>(img.height));
  ihdr += static_cast<char>(8);  // bit depth
  ihdr += static_cast<char>(2);  // colour type: RGB
  ihdr += std::string(3, '\0');  // compression, filter, interlace
  chunk(out, "IHDR", ihdr);
  chunk(out, "IDAT", z);
  chunk(out, "IEND", "");
  return out;
}

void write_png(const std::filesystem::path& path, const RgbImage& image) {
  std::ofstream out(path, std::ios::binary);
  const std::string bytes = encode_png(image);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) throw InputError(path.string(), "cannot write the PNG");
}

RgbImage decode_png(const std::string& bytes, const std::string& name) {
  auto bad = [&](const std::string& why) {
    return InputError(name, "is not a PNG medspring can read: " + why);
  };
  if (bytes.size() < 8 || bytes.compare(0, 8, "\x89PNG\r\n\x1a\n") != 0)
    throw bad("no PNG signature");
  auto be32 = [&](size_t at) {
    return (static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[at])) << 24) |
           (static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[at + 1])) << 16) |
           (static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[at + 2])) << 8) |
           static_cast<std::uint32_t>(static_cast<unsigned char>(bytes[at + 3]));
  };
  int w = 0, h = 0, channels = 0;
  std::string z;
  for (size_t at = 8; at + 12 <= bytes.size();) {
    const std::uint32_t len = be32(at);
    if (at + 12 + len > bytes.size()) throw bad("truncated");
    const std::string type = bytes.substr(at + 4, 4);
    if (type == "IHDR") {
      w = static_cast<int>(be32(at + 8));
      h = static_cast<int>(be32(at + 12));
      const int depth = static_cast<unsigned char>(bytes[at + 16]),
                color = static_cast<unsigned char>(bytes[at + 17]);
      if (depth != 8 || (color != 2 && color != 6) || bytes[at + 20] != 0)
        throw bad("expected 8-bit RGB or RGBA, not interlaced");
      channels = color == 2 ? 3 : 4;
      if (w <= 0 || h <= 0 || static_cast<long long>(w) * h > (1LL << 28)) throw bad("absurd size");
    } else if (type == "IDAT") {
      z += bytes.substr(at + 8, len);
    } else if (type == "IEND") {
      break;
    }
    at += 12 + len;
  }
  if (channels == 0) throw bad("no IHDR");
  const size_t stride = static_cast<size_t>(w) * channels;
  std::string raw((stride + 1) * h, '\0');
  uLongf size = static_cast<uLongf>(raw.size());
  if (uncompress(reinterpret_cast<Bytef*>(raw.data()), &size,
                 reinterpret_cast<const Bytef*>(z.data()), static_cast<uLong>(z.size())) != Z_OK ||
      size != raw.size())
    throw bad("damaged image data");
  // Undo each row's filter (none, sub, up, average, Paeth) in place.
  std::vector<std::uint8_t> prev(stride, 0), row(stride);
  RgbImage out(w, h);
  for (int y = 0; y < h; ++y) {
    const int filter = static_cast<unsigned char>(raw[y * (stride + 1)]);
    const auto* in = reinterpret_cast<const std::uint8_t*>(raw.data() + y * (stride + 1) + 1);
    for (size_t i = 0; i < stride; ++i) {
      const int a = i >= static_cast<size_t>(channels) ? row[i - channels] : 0, b = prev[i],
                c = i >= static_cast<size_t>(channels) ? prev[i - channels] : 0;
      int p = 0;
      switch (filter) {
        case 0:
          p = 0;
          break;
        case 1:
          p = a;
          break;
        case 2:
          p = b;
          break;
        case 3:
          p = (a + b) / 2;
          break;
        case 4: {
          const int e = a + b - c, pa = std::abs(e - a), pb = std::abs(e - b), pc = std::abs(e - c);
          p = (pa <= pb && pa <= pc) ? a : (pb <= pc ? b : c);
          break;
        }
        default:
          throw bad("unknown row filter");
      }
      row[i] = static_cast<std::uint8_t>(in[i] + p);
    }
    for (int x = 0; x < w; ++x)
      out.set(x, y, row[x * channels], row[x * channels + 1], row[x * channels + 2]);
    prev = row;
  }
  return out;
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
