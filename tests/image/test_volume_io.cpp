#include <gtest/gtest.h>
#include <zlib.h>

#include <cstring>
#include <fstream>
#include <limits>

#include "medspring/core/error.hpp"
#include "medspring/image/volume_io.hpp"
#include "test_support.hpp"

using namespace medspring;
using medspring::test::TempDir;

namespace {

ImageF sample_volume() {
  ImageGeometry g;
  g.size = {11, 9, 7};
  g.spacing_mm = Vec3(0.75, 1.25, 3.0);
  g.origin_mm = Vec3(177.9, -11.3, 94.3);
  g.direction = Vec3(-1, -1, 1).asDiagonal();  // RAS-stored, as clinical NIfTI files are
  ImageF v(g);
  for (size_t i = 0; i < v.data.size(); ++i)
    v.data[i] = static_cast<float>(static_cast<int>(i % 200) - 100);
  return v;
}

void expect_same_geometry(const ImageGeometry& a, const ImageGeometry& b) {
  EXPECT_EQ(a.size, b.size);
  EXPECT_LT((a.spacing_mm - b.spacing_mm).norm(), 1e-4);
  EXPECT_LT((a.origin_mm - b.origin_mm).norm(), 1e-3);
  EXPECT_LT((a.direction - b.direction).norm(), 1e-5);
}

using medspring::test::slurp;

void expect_input_error(const std::filesystem::path& p, const std::string& fragment) {
  try {
    read_volume(p);
    FAIL() << "expected an InputError for " << p;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(p.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

}  // namespace

TEST(VolumeIo, RoundTripKeepsGeometryAndValuesInEachFormat) {
  TempDir dir;
  const ImageF v = sample_volume();
  for (const std::string name : {"v.nii.gz", "v.nii", "v.nrrd", "v.mha"}) {
    write_volume(dir / name, v);
    const ImageF r = read_volume(dir / name);
    expect_same_geometry(r.geometry, v.geometry);
    ASSERT_EQ(r.data.size(), v.data.size());
    for (size_t i = 0; i < v.data.size(); ++i) ASSERT_EQ(r.data[i], v.data[i]) << name;
    const VolumeInfo info = read_volume_info(dir / name);
    EXPECT_EQ(info.dimensions, 3);
    EXPECT_EQ(info.components, 1);
  }
}

TEST(VolumeIo, MaskRoundTripIsUint8) {
  TempDir dir;
  const ImageF v = sample_volume();
  Mask m(v.geometry, 0);
  for (size_t i = 0; i < m.data.size(); i += 3) m.data[i] = 1;
  write_mask(dir / "m.nii.gz", m);
  const VolumeInfo info = read_volume_info(dir / "m.nii.gz");
  EXPECT_EQ(info.pixel_type, "unsigned_char");
  const ImageF r = read_volume(dir / "m.nii.gz");
  for (size_t i = 0; i < m.data.size(); ++i) ASSERT_EQ(r.data[i], m.data[i]);
}

TEST(VolumeIo, MissingFileIsNamed) {
  TempDir dir;
  expect_input_error(dir / "absent.nii.gz", "no such file");
}

TEST(VolumeIo, FileThatIsNotAnImage) {
  TempDir dir;
  std::ofstream(dir / "notes.txt") << "this is not an image\n";
  expect_input_error(dir / "notes.txt", "not an image");
  std::ofstream(dir / "fake.nii.gz") << "garbage that only looks like a gzipped nifti by name";
  EXPECT_THROW(read_volume(dir / "fake.nii.gz"), InputError);
}

TEST(VolumeIo, TruncatedNiftiGzIsRefused) {
  TempDir dir;
  write_volume(dir / "full.nii.gz", sample_volume());
  const std::string bytes = slurp(dir / "full.nii.gz");
  for (double keep : {0.3, 0.6, 0.9}) {
    const auto name = dir / ("cut" + std::to_string(static_cast<int>(keep * 10)) + ".nii.gz");
    std::ofstream(name, std::ios::binary)
        << bytes.substr(0, static_cast<size_t>(bytes.size() * keep));
    EXPECT_THROW(read_volume(name), InputError) << keep;
  }
}

TEST(VolumeIo, TruncatedUncompressedNiftiIsRefused) {
  TempDir dir;
  write_volume(dir / "full.nii", sample_volume());
  const std::string bytes = slurp(dir / "full.nii");
  std::ofstream(dir / "cut.nii", std::ios::binary) << bytes.substr(0, bytes.size() - 100);
  expect_input_error(dir / "cut.nii", "truncated");
}

TEST(VolumeIo, TwoDimensionalImageIsRefused) {
  TempDir dir;
  ImageGeometry g;
  g.size = {16, 16, 1};
  write_volume(dir / "slice.nii.gz", ImageF(g, 5.f));
  expect_input_error(dir / "slice.nii.gz", "2-D");
}

TEST(VolumeIo, MemoryLimitRefusesUpFront) {
  TempDir dir;
  write_volume(dir / "v.nii.gz", sample_volume());
  VolumeReadOptions o;
  o.max_bytes = 1000;  // far less than 11 x 9 x 7 floats
  try {
    read_volume(dir / "v.nii.gz", o);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("memory"), std::string::npos) << e.what();
  }
}

TEST(VolumeIo, ReadsTheSharedCtWithItsGeometry) {
  const auto ct = medspring::test::shared_data() / "abdomen_ct_3mm" / "ct.nii.gz";
  if (!std::filesystem::exists(ct)) GTEST_SKIP() << "shared data not present";
  const VolumeInfo info = read_volume_info(ct);
  EXPECT_EQ(info.geometry.size, (std::array<int, 3>{122, 101, 112}));
  EXPECT_LT((info.geometry.spacing_mm - Vec3(3, 3, 3)).norm(), 1e-6);
  // A RAS-stored NIfTI: ITK reports LPS direction diag(-1, -1, 1) and a negated x, y origin.
  EXPECT_LT((info.geometry.direction - Mat3(Vec3(-1, -1, 1).asDiagonal())).norm(), 1e-6);
  EXPECT_LT((info.geometry.origin_mm - Vec3(177.956, -11.319, 94.302)).norm(), 1e-2);
}

TEST(VolumeIo, DicomSeriesFolderRoundTrip) {
  TempDir dir;
  const ImageF v = sample_volume();
  write_dicom_series(dir / "series", v, "medspring test");
  const VolumeInfo info = read_volume_info(dir / "series");
  EXPECT_EQ(info.format, "DICOM");
  const ImageF r = read_volume(dir / "series");
  expect_same_geometry(r.geometry, v.geometry);
  ASSERT_EQ(r.data.size(), v.data.size());
  for (size_t i = 0; i < v.data.size(); ++i) ASSERT_EQ(r.data[i], v.data[i]);
}

TEST(VolumeIo, FolderWithoutDicomIsRefused) {
  TempDir dir;
  std::filesystem::create_directories(dir / "empty");
  expect_input_error(dir / "empty", "no DICOM");
}

// Sizes past an int used to wrap when copied into the grid (3000000000 became negative), which
// slipped past the memory limit and let ITK try to allocate the lot.
TEST(VolumeIo, SizeBeyondAnIntIsRefusedBeforeAllocating) {
  TempDir dir;
  std::ofstream(dir / "huge.nrrd", std::ios::binary)
      << "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 3000000000 4 4\nspacings: 1 1 1\nencoding: "
         "raw\n\n"
      << std::string(64, '\0');
  expect_input_error(dir / "huge.nrrd", "claims 3000000000 voxels along axis 0");
}

// Found by fuzz/fuzz_volume: ITK aborted the whole process (a vnl assertion) on a NIfTI whose
// sform held a NaN or an infinity, instead of reporting the file.
TEST(VolumeIo, NiftiWithNonFiniteSformIsRefusedNotAborted) {
  TempDir dir;
  for (const char* ext : {".nii", ".nii.gz"}) {
    write_volume(dir / "v.nii", sample_volume());
    std::string bytes = slurp(dir / "v.nii");
    const std::int16_t sform_code = 1;
    const float nan = std::numeric_limits<float>::quiet_NaN(),
                inf = std::numeric_limits<float>::infinity();
    std::memcpy(bytes.data() + 254, &sform_code, 2);
    std::memcpy(bytes.data() + 280 + 4 * 9, &nan, 4);  // srow_z[1]
    std::memcpy(bytes.data() + 280, &inf, 4);          // srow_x[0]
    const std::filesystem::path bad = dir / (std::string("bad") + ext);
    if (std::string(ext) == ".nii") {
      std::ofstream(bad, std::ios::binary) << bytes;
    } else {
      gzFile f = gzopen(bad.string().c_str(), "wb");
      gzwrite(f, bytes.data(), static_cast<unsigned>(bytes.size()));
      gzclose(f);
    }
    expect_input_error(bad, "number in its sform");
    // niftilib reads a header whose sizeof_hdr is wrong (it goes by the magic), so the check must
    // too.
    const std::int32_t wrong_size = 16777216;
    std::memcpy(bytes.data(), &wrong_size, 4);
    std::ofstream(dir / "bad-size.nii", std::ios::binary) << bytes;
    expect_input_error(dir / "bad-size.nii", "number in its sform");
    // Found by fuzz_volume: an entry near float's limit made ITK's SVD of the orientation spin.
    const float huge = -1.7e38f, one = 1.0f;
    std::memcpy(bytes.data() + 280, &one, 4);
    std::memcpy(bytes.data() + 280 + 4 * 9, &one, 4);
    std::memcpy(bytes.data() + 280 + 4 * 4, &huge, 4);  // srow_y[0]
    std::ofstream(dir / "huge.nii", std::ios::binary) << bytes;
    expect_input_error(dir / "huge.nii", "out-of-range number in its sform");
  }
}

// Found by fuzz/fuzz_volume: ITK's MetaIO divided by zero (SIGFPE, the process died) on an
// ElementDataFile pattern whose step is 0; patterns are refused before ITK reads them.
TEST(VolumeIo, MetaImageFilePatternIsRefusedNotCrashed) {
  TempDir dir;
  std::ofstream(dir / "pattern.mha", std::ios::binary)
      << "ObjectType = Image\nNDims = 3\nDimSize = 4 4 4\nElementType = MET_UCHAR\nElementDataFile "
         "= slice%03d.raw 1 4 0\n";
  expect_input_error(dir / "pattern.mha", "pattern");
}

// Found by fuzz/fuzz_volume: MetaIO copies each header key into a 255-byte buffer, so a longer
// key overflowed it and glibc aborted the process.
TEST(VolumeIo, MetaImageWithAnOverlongKeyIsRefusedNotAborted) {
  TempDir dir;
  std::ofstream(dir / "key.mha", std::ios::binary)
      << "ObjectType = Image\nNDims = 3\nDimSize = 4 4 4\n"
      << std::string(300, 'K') << " = 1\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n"
      << std::string(64, '\0');
  expect_input_error(dir / "key.mha", "300 characters long");
}
