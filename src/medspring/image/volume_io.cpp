#include "medspring/image/volume_io.hpp"

#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include "medspring/core/error.hpp"
#include "medspring/core/log.hpp"
#include "medspring/image/itk_bridge.hpp"

namespace fs = std::filesystem;

namespace medspring {

namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
  return s;
}

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::uint64_t default_memory_limit() {
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  if (pages <= 0 || page <= 0) return 8ull << 30;
  return static_cast<std::uint64_t>(pages) * static_cast<std::uint64_t>(page) / 4 * 3;
}

std::string human_bytes(double b) {
  const char* unit[] = {"B", "KiB", "MiB", "GiB", "TiB", "PiB"};
  int u = 0;
  while (b >= 1024 && u < 5) {
    b /= 1024;
    ++u;
  }
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.1f %s", b, unit[u]);
  return buf;
}

ImageGeometry from_raw(const itk_bridge::RawGeometry& r) {
  ImageGeometry g;
  for (int a = 0; a < 3; ++a) {
    g.size[a] = r.size[a];
    g.spacing_mm[a] = r.spacing[a];
    g.origin_mm[a] = r.origin[a];
    for (int b = 0; b < 3; ++b) g.direction(a, b) = r.direction[3 * a + b];
  }
  return g;
}

itk_bridge::RawGeometry to_raw(const ImageGeometry& g) {
  itk_bridge::RawGeometry r;
  for (int a = 0; a < 3; ++a) {
    r.size[a] = g.size[a];
    r.spacing[a] = g.spacing_mm[a];
    r.origin[a] = g.origin_mm[a];
    for (int b = 0; b < 3; ++b) r.direction[3 * a + b] = g.direction(a, b);
  }
  return r;
}

void check_geometry(const std::string& name, const ImageGeometry& g) {
  for (int a = 0; a < 3; ++a) {
    if (!(g.spacing_mm[a] > 0) || !std::isfinite(g.spacing_mm[a]))
      throw InputError(name, "has voxel spacing " + std::to_string(g.spacing_mm[a]) +
                                 " along axis " + std::to_string(a) +
                                 "; expected a positive size in mm");
    if (!std::isfinite(g.origin_mm[a])) throw InputError(name, "has a non-finite origin");
  }
  if (!g.direction.allFinite() || std::abs(std::abs(g.direction.determinant()) - 1.0) > 1e-3)
    throw InputError(name, "has a direction matrix that is not a rotation");
}

// NIfTI headers tell how many bytes of voxels must follow; ITK does not check, so we do.
struct NiftiLayout {
  std::uint64_t vox_offset = 0;
  std::uint64_t data_bytes = 0;
  // Saturating: sizes from a header can multiply past 2^64, which must read as "more than any
  // file holds", never wrap to a small number.
  std::uint64_t needed() const {
    return vox_offset > UINT64_MAX - data_bytes ? UINT64_MAX : vox_offset + data_bytes;
  }
};

std::uint64_t mul_saturating(std::uint64_t a, std::uint64_t b) {
  return b != 0 && a > UINT64_MAX / b ? UINT64_MAX : a * b;
}

bool parse_nifti_header(const unsigned char* h, size_t n, NiftiLayout& out) {
  if (n < 348) return false;
  auto rd32 = [&](size_t off, bool swap) {
    std::uint32_t v;
    std::memcpy(&v, h + off, 4);
    return swap ? __builtin_bswap32(v) : v;
  };
  auto rd16 = [&](size_t off, bool swap) {
    std::uint16_t v;
    std::memcpy(&v, h + off, 2);
    return swap ? __builtin_bswap16(v) : v;
  };
  auto rd64 = [&](size_t off, bool swap) {
    std::uint64_t v;
    std::memcpy(&v, h + off, 8);
    return swap ? __builtin_bswap64(v) : v;
  };
  const std::uint32_t s = rd32(0, false);
  bool swap = false;
  if (s == 348 || __builtin_bswap32(s) == 348) {
    swap = s != 348;
    const int ndim = static_cast<std::int16_t>(rd16(40, swap));
    if (ndim < 1 || ndim > 7) return false;
    std::uint64_t nvox = 1;
    for (int d = 1; d <= ndim; ++d)
      nvox = mul_saturating(nvox, static_cast<std::uint16_t>(std::max<std::int16_t>(
                                      1, static_cast<std::int16_t>(rd16(40 + 2 * d, swap)))));
    const int bitpix = static_cast<std::int16_t>(rd16(72, swap));
    std::uint32_t off_bits = rd32(108, swap);
    float off;
    std::memcpy(&off, &off_bits, 4);
    out.vox_offset = off >= 0 && off < 1e9 ? static_cast<std::uint64_t>(off) : 352;
    out.data_bytes = mul_saturating(nvox, static_cast<std::uint64_t>(std::max(bitpix, 0) / 8));
    return true;
  }
  if ((s == 540 || __builtin_bswap32(s) == 540) && n >= 540) {
    swap = s != 540;
    const std::int64_t ndim = static_cast<std::int64_t>(rd64(16, swap));
    if (ndim < 1 || ndim > 7) return false;
    std::uint64_t nvox = 1;
    for (int d = 1; d <= ndim; ++d) {
      const std::int64_t dim =
          static_cast<std::int64_t>(rd64(16 + 8 * d, swap));  // signed in NIfTI-2
      nvox = mul_saturating(nvox, static_cast<std::uint64_t>(std::max<std::int64_t>(1, dim)));
    }
    const int bitpix = static_cast<std::int16_t>(rd16(14, swap));
    out.vox_offset = rd64(168, swap);
    out.data_bytes = mul_saturating(nvox, static_cast<std::uint64_t>(std::max(bitpix, 0) / 8));
    return true;
  }
  return false;
}

// ITK aborts the whole process (a vnl assertion, not an exception) on a NIfTI sform holding NaN
// or infinity, and its SVD of the orientation spins for seconds on entries near float's limit
// (fuzz_volume: -1.7e38), so the orientation fields are checked before ITK reads the header:
// finite, and within a kilometre (1e6 mm), far beyond any scanner's field.
void check_nifti_orientation(const fs::path& path) {
  const std::string name = path.string(), low = lower(name);
  if (!ends_with(low, ".nii") && !ends_with(low, ".nii.gz") && !ends_with(low, ".hdr") &&
      !ends_with(low, ".hdr.gz"))
    return;
  gzFile f = gzopen(name.c_str(), "rb");  // reads plain files as they are
  if (!f) return;                         // ITK reports what cannot be opened
  unsigned char h[540];
  const int got = gzread(f, h, sizeof h);
  gzclose(f);
  if (got < 348) return;
  // Told apart as niftilib does (which ITK uses): the version by the magic, the byte order by
  // dim[0] being 1 to 7; sizeof_hdr is not trusted, niftilib reads headers whose value is wrong.
  const bool nifti2 =
      got >= 540 && (std::memcmp(h + 4, "n+2", 3) == 0 || std::memcmp(h + 4, "ni2", 3) == 0);
  bool swap = false;
  if (nifti2) {
    std::uint64_t d0;
    std::memcpy(&d0, h + 16, 8);
    swap = !(d0 >= 1 && d0 <= 7) && __builtin_bswap64(d0) >= 1 && __builtin_bswap64(d0) <= 7;
  } else {
    std::uint16_t d0;
    std::memcpy(&d0, h + 40, 2);
    swap = !(d0 >= 1 && d0 <= 7) && __builtin_bswap16(d0) >= 1 && __builtin_bswap16(d0) <= 7;
  }
  auto code = [&](size_t off) {
    if (nifti2) {
      std::uint32_t v;
      std::memcpy(&v, h + off, 4);
      return static_cast<std::int32_t>(swap ? __builtin_bswap32(v) : v);
    }
    std::uint16_t v;
    std::memcpy(&v, h + off, 2);
    return static_cast<std::int32_t>(static_cast<std::int16_t>(swap ? __builtin_bswap16(v) : v));
  };
  constexpr double kLargest = 1e6;  // mm
  auto all_finite = [&](size_t off, int count) {
    for (int k = 0; k < count; ++k) {
      double v;
      if (nifti2) {
        std::uint64_t b;
        std::memcpy(&b, h + off + 8 * k, 8);
        if (swap) b = __builtin_bswap64(b);
        std::memcpy(&v, &b, 8);
      } else {
        std::uint32_t b;
        std::memcpy(&b, h + off + 4 * k, 4);
        if (swap) b = __builtin_bswap32(b);
        float x;
        std::memcpy(&x, &b, 4);
        v = x;
      }
      if (!std::isfinite(v) || std::abs(v) > kLargest) return false;
    }
    return true;
  };
  // NIfTI-1: qform_code 252, sform_code 254, quatern_b..qoffset_z 256, srow_x/y/z 280 (floats);
  // NIfTI-2: 344, 348, 352, 400 (doubles).
  if (code(nifti2 ? 344 : 252) > 0 && !all_finite(nifti2 ? 352 : 256, 6))
    throw InputError(
        name,
        "has a non-finite or out-of-range number in its qform (quatern_b/c/d, qoffset_x/y/z); "
        "expected finite numbers of at most 1e6 mm");
  if (code(nifti2 ? 348 : 254) > 0 && !all_finite(nifti2 ? 400 : 280, 12))
    throw InputError(name,
                     "has a non-finite or out-of-range number in its sform (srow_x/y/z); expected "
                     "finite numbers "
                     "of at most 1e6 mm");
}

// ITK's MetaIO trusts a header in two ways that kill the process: it copies each key into a
// 255-byte buffer (a longer one overflows it; glibc aborts), and it takes an ElementDataFile
// holding '%' for a printf pattern "name min max step" that it loops over unchecked (a step of 0
// divides by zero, a negative one never ends). Both are refused before ITK reads the header.
void check_metaimage_header(const fs::path& path) {
  const std::string name = path.string(), low = lower(name);
  if (!ends_with(low, ".mha") && !ends_with(low, ".mhd")) return;
  // The header is text and ElementDataFile ends it; voxels of a .mha follow on the next line.
  // Headers are a few hundred bytes: the first MiB is read, and a header not over by then refused.
  constexpr std::size_t kMaxHeader = 1 << 20;
  std::ifstream file(path, std::ios::binary);
  std::string head(kMaxHeader, '\0');
  file.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(file.gcount()));
  const bool more = head.size() == kMaxHeader;
  std::istringstream in(head);
  std::string line;
  while (std::getline(in, line)) {
    if (more && in.eof())
      throw InputError(
          name,
          "has a header longer than 1 MiB with no ElementDataFile; expected a MetaImage header");
    const size_t key = line.find_first_not_of(" \t");
    if (key == std::string::npos) continue;
    const size_t eq = line.find('=', key);
    const size_t key_end =
        line.find_last_not_of(" \t\r", eq == std::string::npos ? std::string::npos : eq - 1);
    const size_t key_length = key_end == std::string::npos || key_end < key ? 0 : key_end + 1 - key;
    if (key_length > 250)
      throw InputError(name,
                       "has a header line whose key is " + std::to_string(key_length) +
                           " characters long; expected MetaImage keys such as NDims or DimSize");
    if (line.compare(key, 15, "ElementDataFile") != 0) continue;
    const std::string value = eq == std::string::npos ? std::string() : line.substr(eq + 1);
    if (value.find('%') == std::string::npos) return;
    std::string shown;
    for (char c : value.substr(0, 60))
      shown += std::isprint(static_cast<unsigned char>(c)) ? c : '?';
    throw InputError(name, "names its voxel files by a pattern (ElementDataFile =" + shown +
                               "); expected LOCAL, one data file or a LIST");
  }
}

void check_nifti_complete(const fs::path& path) {
  const std::string name = path.string();
  if (ends_with(lower(name), ".nii.gz")) {
    gzFile f = gzopen(name.c_str(), "rb");
    if (!f) throw InputError(name, "cannot open for reading");
    std::vector<unsigned char> buf(1 << 16);
    std::uint64_t total = 0;
    NiftiLayout layout;
    bool have_header = false;
    std::vector<unsigned char> head;
    while (true) {
      const int got = gzread(f, buf.data(), static_cast<unsigned>(buf.size()));
      if (got < 0) {
        int err = 0;
        const std::string msg = gzerror(f, &err);
        gzclose(f);
        throw InputError(name,
                         "is a damaged gzip stream (" + msg + "); expected a complete .nii.gz");
      }
      if (got == 0) break;
      if (!have_header) {
        head.insert(head.end(), buf.begin(), buf.begin() + got);
        if (head.size() >= 540 || (head.size() >= 348 && head[0] != 0x1C))
          have_header = parse_nifti_header(head.data(), head.size(), layout);
      }
      total += static_cast<std::uint64_t>(got);
    }
    // gzread returns 0 at a truncated end as well; gzeof plus the error state tells them apart.
    int err = 0;
    const char* msg = gzerror(f, &err);
    const std::string zmsg = msg ? msg : "";
    gzclose(f);
    if (err != Z_OK && err != Z_STREAM_END)
      throw InputError(name, "is a damaged or truncated gzip stream (" + zmsg +
                                 "); expected a complete .nii.gz");
    if (!have_header && !parse_nifti_header(head.data(), head.size(), layout))
      throw InputError(name, "has no valid NIfTI header");
    if (total < layout.needed())
      throw InputError(name, "is truncated: it holds " + std::to_string(total) +
                                 " bytes once decompressed, but its header needs " +
                                 std::to_string(layout.needed()));
  } else if (ends_with(lower(name), ".nii")) {
    std::ifstream in(path, std::ios::binary);
    std::vector<unsigned char> head(540);
    in.read(reinterpret_cast<char*>(head.data()), 540);
    NiftiLayout layout;
    if (!parse_nifti_header(head.data(), static_cast<size_t>(in.gcount()), layout))
      throw InputError(name, "has no valid NIfTI header");
    const std::uint64_t size = fs::file_size(path);
    if (size < layout.needed())
      throw InputError(name, "is truncated: " + std::to_string(size) +
                                 " bytes, but its header needs " + std::to_string(layout.needed()));
  }
}

}  // namespace

VolumeInfo read_volume_info(const fs::path& path, const VolumeReadOptions& options) {
  const std::string name = path.string();
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(name, "no such file or folder");
  const bool folder = fs::is_directory(path, ec);
  if (!folder) {
    check_nifti_orientation(path);
    check_metaimage_header(path);
  }
  const itk_bridge::RawInfo raw = itk_bridge::read_info(name, folder);
  VolumeInfo info;
  info.dimensions = raw.dimensions;
  info.components = raw.components;
  info.pixel_type = raw.pixel_type;
  info.format = raw.format;
  info.geometry = from_raw(raw.geometry);
  if (info.components != 1)
    throw InputError(name, "has " + std::to_string(info.components) +
                               " components per voxel; expected a scalar (grey-level) volume");
  if (info.dimensions < 3 || info.geometry.size[2] <= 1)
    throw InputError(name, "is a 2-D image (" + std::to_string(raw.size_2d[0]) + "x" +
                               std::to_string(raw.size_2d[1]) + "); expected a 3-D volume");
  if (raw.extra_volumes > 1)
    throw InputError(name, "is a " + std::to_string(info.dimensions) + "-D image holding " +
                               std::to_string(raw.extra_volumes) +
                               " volumes; expected a single 3-D volume");
  const std::uint64_t limit = options.max_bytes ? options.max_bytes : default_memory_limit();
  const double bytes = 4.0 * info.geometry.size[0] * static_cast<double>(info.geometry.size[1]) *
                       info.geometry.size[2];
  if (bytes > static_cast<double>(limit))
    throw InputError(name, "would need " + human_bytes(bytes) + " of memory (" +
                               info.geometry.describe() + "); the limit is " +
                               human_bytes(static_cast<double>(limit)));
  check_geometry(name, info.geometry);
  return info;
}

ImageF read_volume(const fs::path& path, const VolumeReadOptions& options) {
  const VolumeInfo info = read_volume_info(path, options);
  const std::string name = path.string();
  if (info.format == "NIfTI") check_nifti_complete(path);
  itk_bridge::RawGeometry raw;
  ImageF out;
  itk_bridge::read_voxels(name, info.format == "DICOM", raw, out.data);
  out.geometry = from_raw(raw);
  check_geometry(name, out.geometry);
  if (out.data.size() != out.geometry.num_voxels())
    throw InputError(name, "holds fewer voxels than its header declares");
  for (float v : out.data)
    if (!std::isfinite(v))
      throw InputError(name, "holds non-finite voxel values (NaN or infinity)");
  return out;
}

void write_mask(const fs::path& path, const Mask& mask) {
  std::vector<float> v(mask.data.begin(), mask.data.end());
  itk_bridge::write_voxels(path.string(), to_raw(mask.geometry), v, itk_bridge::PixelType::UInt8);
}

void write_dicom_series(const fs::path& folder, const ImageF& image,
                        const std::string& description) {
  std::error_code ec;
  fs::create_directories(folder, ec);
  if (!fs::is_directory(folder, ec))
    throw InputError(folder.string(), "cannot create the DICOM folder");
  if (!fs::is_empty(folder, ec))
    throw InputError(folder.string(), "is not empty; expected a new folder for the DICOM series");
  std::vector<float> v(image.data.size());
  for (size_t i = 0; i < v.size(); ++i)
    v[i] = std::clamp(std::round(image.data[i]), -32768.f, 32767.f);
  itk_bridge::write_dicom_series(folder.string(), to_raw(image.geometry), v, description);
}

void write_volume(const fs::path& path, const ImageF& image, bool as_float) {
  if (as_float) {
    itk_bridge::write_voxels(path.string(), to_raw(image.geometry), image.data,
                             itk_bridge::PixelType::Float32);
    return;
  }
  std::vector<float> v(image.data.size());
  for (size_t i = 0; i < v.size(); ++i)
    v[i] = std::clamp(std::round(image.data[i]), -32768.f, 32767.f);
  itk_bridge::write_voxels(path.string(), to_raw(image.geometry), v, itk_bridge::PixelType::Int16);
}

}  // namespace medspring
