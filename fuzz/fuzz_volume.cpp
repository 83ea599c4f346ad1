// libFuzzer target: read_volume_info and read_volume, the project's own loading path (ITK
// underneath). They take a path, so the bytes go to a temporary file; the first byte picks the
// format (by extension), the rest is the file:
//   0 .nii, 1 .nii.gz (the rest gzip-compressed here, so the fuzzer works on the NIfTI inside),
//   2 .nii.gz (the rest as is: damaged gzip streams), 3 .mha, 4 .nrrd.
#include <unistd.h>
#include <zlib.h>

#include <filesystem>
#include <fstream>

#include "fuzz_support.hpp"
#include "medspring/image/volume_io.hpp"

namespace {

std::filesystem::path g_dir;

std::string gzip(const std::string& raw) {
  std::string out(compressBound(raw.size()) + 32, '\0');
  z_stream z{};
  deflateInit2(&z, Z_BEST_SPEED, Z_DEFLATED, 15 + 16, 8,
               Z_DEFAULT_STRATEGY);  // 15 + 16: gzip wrapper
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(raw.data()));
  z.avail_in = static_cast<uInt>(raw.size());
  z.next_out = reinterpret_cast<Bytef*>(out.data());
  z.avail_out = static_cast<uInt>(out.size());
  deflate(&z, Z_FINISH);
  out.resize(z.total_out);
  deflateEnd(&z);
  return out;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  medspring::set_log_level("off");
  // One folder per process: parallel fuzzers (-jobs) must not share a file.
  g_dir = std::filesystem::temp_directory_path() /
          ("medspring-fuzz-volume-" + std::to_string(getpid()));
  std::filesystem::create_directories(g_dir);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace medspring;
  if (size < 1) return 0;
  static const char* const kExt[] = {".nii", ".nii.gz", ".nii.gz", ".mha", ".nrrd"};
  const int kind = data[0] % 5;
  std::string bytes = fuzz::as_string(data + 1, size - 1);
  if (kind == 1) bytes = gzip(bytes);
  const std::filesystem::path path = g_dir / (std::string("input") + kExt[kind]);
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  }
  // A limit far below RAM, as a caller with a budget would set: headers claiming more must be
  // refused before anything is allocated.
  VolumeReadOptions options;
  options.max_bytes = 16ull << 20;
  try {
    const VolumeInfo info = read_volume_info(path, options);
    const ImageF image = read_volume(path, options);
    fuzz::check(image.geometry.size == info.geometry.size,
                "read_volume's grid differs from read_volume_info's");
    fuzz::check(image.data.size() == image.geometry.num_voxels(),
                "read_volume holds the wrong number of voxels");
  } catch (const InputError&) {
  }
  return 0;
}
