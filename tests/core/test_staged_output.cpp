// Tests of core/staged_output.hpp (outputs that appear whole or not at all) and core/png.hpp.

#include <gtest/gtest.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "medspring/core/error.hpp"
#include "medspring/core/png.hpp"
#include "medspring/core/staged_output.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
using namespace medspring;

namespace {

using medspring::test::TempDir;

using medspring::test::slurp;

void write_text(const fs::path& p, const std::string& s) {
  fs::create_directories(p.parent_path());
  std::ofstream out(p, std::ios::binary);
  out << s;
}

std::vector<std::string> list_names(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir))
    names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::uint32_t be32(const std::string& s, size_t at) {
  return (static_cast<std::uint32_t>(static_cast<unsigned char>(s[at])) << 24) |
         (static_cast<std::uint32_t>(static_cast<unsigned char>(s[at + 1])) << 16) |
         (static_cast<std::uint32_t>(static_cast<unsigned char>(s[at + 2])) << 8) |
         static_cast<std::uint32_t>(static_cast<unsigned char>(s[at + 3]));
}

struct PngChunk {
  std::string type;
  std::string data;
  std::uint32_t crc = 0;
};

// Splits PNG bytes (after the signature) into chunks; fails the test on a malformed layout.
std::vector<PngChunk> png_chunks(const std::string& png) {
  std::vector<PngChunk> chunks;
  size_t pos = 8;
  while (pos < png.size()) {
    EXPECT_LE(pos + 12, png.size()) << "chunk header runs past the end";
    if (pos + 12 > png.size()) break;
    const std::uint32_t len = be32(png, pos);
    EXPECT_LE(pos + 12 + len, png.size()) << "chunk data runs past the end";
    if (pos + 12 + len > png.size()) break;
    PngChunk c;
    c.type = png.substr(pos + 4, 4);
    c.data = png.substr(pos + 8, len);
    c.crc = be32(png, pos + 8 + len);
    chunks.push_back(c);
    pos += 12 + len;
  }
  return chunks;
}

}  // namespace

// --- temporary_sibling ---------------------------------------------------------------------

TEST(TemporarySibling, KeepsFullDoubleExtensionAndFolder) {
  const fs::path final = fs::path("/some/folder") / "brain.nii.gz";
  const fs::path tmp = temporary_sibling(final);
  EXPECT_EQ(tmp.parent_path(), final.parent_path());
  EXPECT_NE(tmp.filename(), final.filename());
  EXPECT_TRUE(ends_with(tmp.filename().string(), ".nii.gz")) << tmp;
  EXPECT_EQ(tmp.extension(), ".gz");
  EXPECT_EQ(tmp.stem().extension(), ".nii");
}

TEST(TemporarySibling, KeepsSingleExtensionAndHandlesNone) {
  const fs::path vtp = temporary_sibling(fs::path("out") / "surface.vtp");
  EXPECT_EQ(vtp.parent_path(), fs::path("out"));
  EXPECT_EQ(vtp.extension(), ".vtp");
  EXPECT_NE(vtp.filename(), fs::path("surface.vtp"));

  const fs::path bare = temporary_sibling(fs::path("out") / "README");
  EXPECT_EQ(bare.parent_path(), fs::path("out"));
  EXPECT_NE(bare.filename(), fs::path("README"));
  EXPECT_NE(bare.filename().string().find("README"), std::string::npos) << bare;
}

TEST(TemporarySibling, ManyDotsStillEndWithTheFinalExtension) {
  const fs::path tmp = temporary_sibling(fs::path("out") / "patient.001.seg.nii.gz");
  EXPECT_TRUE(ends_with(tmp.filename().string(), ".nii.gz")) << tmp;
  EXPECT_NE(tmp.filename(), fs::path("patient.001.seg.nii.gz"));
  EXPECT_EQ(tmp.parent_path(), fs::path("out"));
}

TEST(TemporarySibling, SuccessiveCallsGiveDistinctNames) {
  const fs::path final = fs::path("dir") / "mask.nii.gz";
  const fs::path a = temporary_sibling(final);
  const fs::path b = temporary_sibling(final);
  EXPECT_NE(a, b);
  EXPECT_TRUE(ends_with(a.string(), ".nii.gz"));
  EXPECT_TRUE(ends_with(b.string(), ".nii.gz"));
}

// --- StagedOutput --------------------------------------------------------------------------

TEST(StagedOutput, CommitRenamesStagedFilesIntoPlace) {
  TempDir tmp;
  const fs::path dir = tmp.path() / "out";
  {
    StagedOutput out(dir);
    EXPECT_EQ(out.directory(), dir);
    EXPECT_EQ(out.final_path("a.txt"), dir / "a.txt");
    const fs::path a = out.stage("a.txt");
    const fs::path b = out.stage("mask.nii.gz");
    EXPECT_TRUE(fs::is_directory(dir)) << "stage() creates the output folder";
    EXPECT_EQ(a.parent_path(), dir);
    EXPECT_EQ(b.parent_path(), dir);
    EXPECT_NE(a, out.final_path("a.txt"));
    EXPECT_NE(b, out.final_path("mask.nii.gz"));
    EXPECT_TRUE(ends_with(b.filename().string(), ".nii.gz"));
    write_text(a, "alpha");
    write_text(b, std::string("beta\0gamma", 10));
    EXPECT_FALSE(fs::exists(dir / "a.txt")) << "nothing appears before commit";
    EXPECT_FALSE(fs::exists(dir / "mask.nii.gz"));
    out.commit();
    EXPECT_FALSE(fs::exists(a)) << "the temporary was renamed, not copied";
    EXPECT_FALSE(fs::exists(b));
    EXPECT_EQ(slurp(dir / "a.txt"), "alpha");
    EXPECT_EQ(slurp(dir / "mask.nii.gz"), std::string("beta\0gamma", 10));
  }
  // Committed files survive destruction, and so does the folder.
  EXPECT_EQ(slurp(dir / "a.txt"), "alpha");
  EXPECT_EQ(list_names(dir), (std::vector<std::string>{"a.txt", "mask.nii.gz"}));
}

TEST(StagedOutput, CommitReplacesAnExistingFile) {
  TempDir tmp;
  fs::create_directories(tmp.path());
  write_text(tmp.path() / "result.txt", "old");
  {
    StagedOutput out(tmp.path());
    write_text(out.stage("result.txt"), "new");
    EXPECT_EQ(slurp(tmp.path() / "result.txt"), "old");
    out.commit();
  }
  EXPECT_EQ(slurp(tmp.path() / "result.txt"), "new");
  EXPECT_EQ(list_names(tmp.path()), std::vector<std::string>{"result.txt"});
}

TEST(StagedOutput, DestructionWithoutCommitRemovesTemporariesAndCreatedFolder) {
  TempDir tmp;
  const fs::path dir = tmp.path() / "nested" / "out";
  fs::path a, b;
  {
    StagedOutput out(dir);
    a = out.stage("one.vtp");
    b = out.stage("two.nii.gz");
    write_text(a, "1");
    write_text(b, "2");
    ASSERT_TRUE(fs::exists(a));
    ASSERT_TRUE(fs::exists(b));
  }
  EXPECT_FALSE(fs::exists(a));
  EXPECT_FALSE(fs::exists(b));
  EXPECT_FALSE(fs::exists(dir / "one.vtp"));
  EXPECT_FALSE(fs::exists(dir)) << "the folder it created and left empty is removed";
}

TEST(StagedOutput, DestructionKeepsFolderItDidNotCreate) {
  TempDir tmp;
  fs::create_directories(tmp.path());
  write_text(tmp.path() / "keep.txt", "mine");
  fs::path staged;
  {
    StagedOutput out(tmp.path());
    staged = out.stage("partial.ply");
    write_text(staged, "half");
  }
  EXPECT_FALSE(fs::exists(staged));
  EXPECT_TRUE(fs::is_directory(tmp.path()));
  EXPECT_EQ(list_names(tmp.path()), std::vector<std::string>{"keep.txt"});
  EXPECT_EQ(slurp(tmp.path() / "keep.txt"), "mine");
}

TEST(StagedOutput, DestructionKeepsEmptyPreexistingFolder) {
  TempDir tmp;
  fs::create_directories(tmp.path());
  {
    StagedOutput out(tmp.path());
    write_text(out.stage("x.txt"), "x");
  }
  EXPECT_TRUE(fs::is_directory(tmp.path())) << "an existing folder is not the object's to remove";
  EXPECT_TRUE(fs::is_empty(tmp.path()));
}

TEST(StagedOutput, DestructionKeepsCreatedFolderThatIsNotEmpty) {
  TempDir tmp;
  const fs::path dir = tmp.path() / "out";
  fs::path staged;
  {
    StagedOutput out(dir);
    staged = out.stage("x.txt");
    write_text(staged, "x");
    write_text(dir / "other.txt", "someone else's");
  }
  EXPECT_FALSE(fs::exists(staged));
  EXPECT_TRUE(fs::is_directory(dir));
  EXPECT_EQ(list_names(dir), std::vector<std::string>{"other.txt"});
}

TEST(StagedOutput, CommitOfUnwrittenFileThrowsNamingIt) {
  TempDir tmp;
  const fs::path dir = tmp.path() / "out";
  StagedOutput out(dir);
  out.stage("never.txt");
  try {
    out.commit();
    FAIL() << "commit of a staged file that was never written should throw";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("never.txt"), std::string::npos) << e.what();
  }
}

TEST(StagedOutput, StageIntoAPathThatIsAFileThrows) {
  TempDir tmp;
  fs::create_directories(tmp.path());
  const fs::path file = tmp.path() / "not_a_folder";
  write_text(file, "x");
  StagedOutput out(file);
  EXPECT_THROW(out.stage("a.txt"), InputError);
  EXPECT_EQ(slurp(file), "x");
}

// --- write_file_atomic ---------------------------------------------------------------------

TEST(WriteFileAtomic, WritesContentAndLeavesNoTemporary) {
  TempDir tmp;
  fs::create_directories(tmp.path());
  const fs::path target = tmp.path() / "data.nii.gz";
  std::string content;
  for (int i = 0; i < 5000; ++i) content += static_cast<char>(i * 7 % 256);
  write_file_atomic(target, content);
  EXPECT_EQ(slurp(target), content);
  EXPECT_EQ(list_names(tmp.path()), std::vector<std::string>{"data.nii.gz"});

  // Overwriting replaces the content, still with nothing left behind.
  write_file_atomic(target, "short");
  EXPECT_EQ(slurp(target), "short");
  EXPECT_EQ(list_names(tmp.path()), std::vector<std::string>{"data.nii.gz"});
}

TEST(WriteFileAtomic, EmptyContentGivesEmptyFile) {
  TempDir tmp;
  fs::create_directories(tmp.path());
  const fs::path target = tmp.path() / "empty.txt";
  write_file_atomic(target, "");
  ASSERT_TRUE(fs::exists(target));
  EXPECT_EQ(fs::file_size(target), 0u);
  EXPECT_EQ(list_names(tmp.path()), std::vector<std::string>{"empty.txt"});
}

TEST(WriteFileAtomic, MissingFolderThrowsNamingTheFile) {
  TempDir tmp;
  const fs::path target = tmp.path() / "does_not_exist" / "file.txt";
  try {
    write_file_atomic(target, "x");
    FAIL() << "writing into a missing folder should throw";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("file.txt"), std::string::npos) << e.what();
    EXPECT_EQ(e.input(), target.string());
  }
  EXPECT_FALSE(fs::exists(target));
}

// --- InputError ----------------------------------------------------------------------------

TEST(InputError, MessageIsInputThenProblem) {
  const InputError e("scan.nii.gz", "is not a volume");
  EXPECT_EQ(std::string(e.what()), "scan.nii.gz: is not a volume");
  EXPECT_EQ(e.input(), "scan.nii.gz");
}

// --- encode_png ----------------------------------------------------------------------------

TEST(EncodePng, SignatureHeaderAndPixels) {
  const int w = 5, h = 3;
  RgbImage img(w, h, 17);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      img.set(x, y, static_cast<std::uint8_t>(10 * x + y), static_cast<std::uint8_t>(200 - 3 * x),
              static_cast<std::uint8_t>(40 * y + x));
  img.set(-1, 0, 1, 2, 3);  // out of range: ignored
  img.set(w, h, 1, 2, 3);

  const std::string png = encode_png(img);
  ASSERT_GE(png.size(), 8u + 25u + 12u + 12u);
  const std::string signature("\x89PNG\r\n\x1a\n", 8);
  EXPECT_EQ(png.substr(0, 8), signature);

  // IHDR first: length 13, then width and height big-endian, 8-bit RGB, no interlace.
  EXPECT_EQ(be32(png, 8), 13u);
  EXPECT_EQ(png.substr(12, 4), "IHDR");
  EXPECT_EQ(be32(png, 16), static_cast<std::uint32_t>(w));
  EXPECT_EQ(be32(png, 20), static_cast<std::uint32_t>(h));
  EXPECT_EQ(static_cast<unsigned char>(png[24]), 8);  // bit depth
  EXPECT_EQ(static_cast<unsigned char>(png[25]), 2);  // colour type RGB
  EXPECT_EQ(static_cast<unsigned char>(png[26]), 0);
  EXPECT_EQ(static_cast<unsigned char>(png[27]), 0);
  EXPECT_EQ(static_cast<unsigned char>(png[28]), 0);

  const auto chunks = png_chunks(png);
  ASSERT_GE(chunks.size(), 3u);
  EXPECT_EQ(chunks.front().type, "IHDR");
  EXPECT_EQ(chunks.back().type, "IEND");
  EXPECT_TRUE(chunks.back().data.empty());
  for (const auto& c : chunks) {
    const std::string body = c.type + c.data;
    const auto crc = static_cast<std::uint32_t>(
        crc32(0, reinterpret_cast<const Bytef*>(body.data()), static_cast<uInt>(body.size())));
    EXPECT_EQ(c.crc, crc) << "CRC of chunk " << c.type;
  }

  std::string idat;
  for (const auto& c : chunks)
    if (c.type == "IDAT") idat += c.data;
  ASSERT_FALSE(idat.empty());

  // The pixels, through libpng's reader (which undoes whatever row filters its writer chose).
  const RgbImage back = decode_png(png, "img.png");
  ASSERT_EQ(back.width, w);
  ASSERT_EQ(back.height, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const auto* px = back.at(x, y);
      EXPECT_EQ(px[0], 10 * x + y) << x << "," << y;
      EXPECT_EQ(px[1], 200 - 3 * x) << x << "," << y;
      EXPECT_EQ(px[2], 40 * y + x) << x << "," << y;
    }
}

TEST(EncodePng, UniformGreyImage) {
  const RgbImage img(4, 7, 128);
  const std::string png = encode_png(img);
  EXPECT_EQ(be32(png, 16), 4u);
  EXPECT_EQ(be32(png, 20), 7u);
  const RgbImage back = decode_png(png, "grey.png");
  ASSERT_EQ(back.pixels.size(), 4u * 7u * 3u);
  for (size_t i = 0; i < back.pixels.size(); ++i) EXPECT_EQ(back.pixels[i], 128) << i;
}

TEST(WritePng, FileHoldsTheEncodedBytes) {
  TempDir tmp;
  fs::create_directories(tmp.path());
  RgbImage img(3, 2, 0);
  img.set(1, 1, 255, 0, 9);
  const fs::path p = tmp.path() / "img.png";
  write_png(p, img);
  EXPECT_EQ(slurp(p), encode_png(img));
}

TEST(Hstack, PlacesImagesSideBySideWithGap) {
  RgbImage a(2, 3, 10), b(1, 1, 20);
  const RgbImage s = hstack({a, b}, 2, 99);
  EXPECT_EQ(s.width, 5);
  EXPECT_EQ(s.height, 3);
  EXPECT_EQ(s.at(0, 0)[0], 10);
  EXPECT_EQ(s.at(1, 2)[1], 10);
  EXPECT_EQ(s.at(2, 0)[0], 99);  // gap
  EXPECT_EQ(s.at(3, 1)[2], 99);
  EXPECT_EQ(s.at(4, 0)[0], 20);
  EXPECT_EQ(s.at(4, 1)[0], 99);  // below the shorter image: background
}

TEST(FolderEntriesTransaction, CommitKeepsTheNewEntriesAndDropsThePreviousOnes) {
  TempDir tmp;
  const fs::path dir = tmp.path() / "out";
  write_text(dir / "stage" / "old.txt", "old stage");
  write_text(dir / "summary.json", "old summary");
  write_text(dir / "mine.txt", "not the command's");
  {
    FolderEntriesTransaction t(dir, {"stage", "summary.json", "other"});
    EXPECT_FALSE(fs::exists(dir / "stage"))
        << "a previous entry is moved aside, so the stage starts clean";
    EXPECT_EQ(slurp(t.backup() / "summary.json"), "old summary");
    write_text(dir / "stage" / "new.txt", "new stage");
    write_text(dir / "summary.json", "new summary");
    t.commit();
  }
  EXPECT_EQ(list_names(dir), (std::vector<std::string>{"mine.txt", "stage", "summary.json"}));
  EXPECT_EQ(list_names(dir / "stage"), std::vector<std::string>{"new.txt"});
  EXPECT_EQ(slurp(dir / "summary.json"), "new summary");
  EXPECT_EQ(slurp(dir / "mine.txt"), "not the command's");
}

TEST(FolderEntriesTransaction, WithoutCommitThePreviousEntriesComeBack) {
  TempDir tmp;
  const fs::path dir = tmp.path() / "out";
  write_text(dir / "stage" / "old.txt", "old stage");
  {
    FolderEntriesTransaction t(dir, {"stage", "summary.json"});
    write_text(dir / "stage" / "new.txt", "new stage");
    write_text(dir / "summary.json", "new summary");
  }
  EXPECT_EQ(list_names(dir), std::vector<std::string>{"stage"});
  EXPECT_EQ(list_names(dir / "stage"), std::vector<std::string>{"old.txt"});
}

TEST(FolderEntriesTransaction, WithoutCommitAFolderItMadeGoesUnlessSomeoneElseWroteThere) {
  TempDir tmp;
  const fs::path made = tmp.path() / "made";
  {
    FolderEntriesTransaction t(made, {"stage"});
    EXPECT_TRUE(fs::is_directory(made));
    write_text(made / "stage" / "a.txt", "a");
  }
  EXPECT_FALSE(fs::exists(made));
  const fs::path shared = tmp.path() / "shared";
  {
    FolderEntriesTransaction t(shared, {"stage"});
    write_text(shared / "stage" / "a.txt", "a");
    write_text(shared / "theirs.txt", "someone else's");
  }
  EXPECT_EQ(list_names(shared), std::vector<std::string>{"theirs.txt"});
}
