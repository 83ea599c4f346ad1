// Tests of mesh/io: OBJ, PLY, STL and VTP round trips, frames and error reporting.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "medspring/core/error.hpp"
#include "medspring/mesh/icosphere.hpp"
#include "medspring/mesh/io/mesh_io.hpp"
#include "medspring/mesh/io/vtk_polydata.hpp"
#include "medspring/mesh/topology.hpp"
#include "medspring/mesh/tri_mesh.hpp"
#include "test_support.hpp"

namespace fs = std::filesystem;
using namespace medspring;

namespace {

// An icosphere away from the origin with coordinates that are not short decimals.
TriMesh sample_mesh() {
  return make_icosphere(2, 37.123456789, Vec3(-12.345678901, 101.5, 3.0e-3));
}

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

double rel_err(const Vec3& a, const Vec3& b) {
  return (a - b).norm() / std::max(1.0, b.norm());
}

void expect_same_mesh_exact(const TriMesh& got, const TriMesh& want, const std::string& what) {
  ASSERT_EQ(got.num_vertices(), want.num_vertices()) << what;
  ASSERT_EQ(got.num_faces(), want.num_faces()) << what;
  EXPECT_EQ(got.faces, want.faces) << what;
  for (int v = 0; v < want.num_vertices(); ++v) {
    EXPECT_EQ(got.vertices[v].x(), want.vertices[v].x()) << what << " vertex " << v;
    EXPECT_EQ(got.vertices[v].y(), want.vertices[v].y()) << what << " vertex " << v;
    EXPECT_EQ(got.vertices[v].z(), want.vertices[v].z()) << what << " vertex " << v;
  }
}

void expect_same_mesh_near(const TriMesh& got, const TriMesh& want, double rel,
                           const std::string& what) {
  ASSERT_EQ(got.num_vertices(), want.num_vertices()) << what;
  ASSERT_EQ(got.num_faces(), want.num_faces()) << what;
  EXPECT_EQ(got.faces, want.faces) << what;
  for (int v = 0; v < want.num_vertices(); ++v)
    EXPECT_LE(rel_err(got.vertices[v], want.vertices[v]), rel) << what << " vertex " << v;
}

// STL stores each triangle's corners: the reader welds them back, so the vertex numbering may
// differ. Faces keep their order and their corners keep their order and positions.
void expect_same_mesh_welded(const TriMesh& got, const TriMesh& want, double rel,
                             const std::string& what) {
  ASSERT_EQ(got.num_vertices(), want.num_vertices())
      << what << ": welding should recover every vertex";
  ASSERT_EQ(got.num_faces(), want.num_faces()) << what;
  std::vector<int> map(want.num_vertices(), -1);  // want id -> got id
  for (int f = 0; f < want.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int w = want.faces[f][k], g = got.faces[f][k];
      ASSERT_LE(rel_err(got.vertices[g], want.vertices[w]), rel)
          << what << " face " << f << " corner " << k;
      if (map[w] < 0) map[w] = g;
      ASSERT_EQ(map[w], g) << what << ": vertex " << w << " welded inconsistently";
    }
  EXPECT_EQ(check_topology(got).genus, 0) << what;
}

using medspring::test::TempDir;

TriMesh round_trip(MeshFormat format, const TriMesh& mesh, bool binary,
                   MeshReadInfo* info = nullptr) {
  std::stringstream buffer(std::ios::in | std::ios::out | std::ios::binary);
  MeshWriteOptions opt;
  opt.binary = binary;
  write_mesh(buffer, format, mesh, opt);
  buffer.seekg(0);
  return read_mesh(buffer, format, "roundtrip", info);
}

// Runs `read` and checks it throws InputError whose message names `name`.
void expect_input_error(const std::function<void()>& read, const std::string& name,
                        const std::string& what) {
  try {
    read();
    ADD_FAILURE() << what << ": expected InputError";
  } catch (const InputError& e) {
    EXPECT_TRUE(contains(e.what(), name))
        << what << ": message '" << e.what() << "' does not name " << name;
  } catch (const std::exception& e) {
    ADD_FAILURE() << what << ": threw a non-InputError: " << e.what();
  }
}

void expect_stream_error(const std::string& content, MeshFormat format, const std::string& name,
                         const std::string& what) {
  expect_input_error(
      [&] {
        std::istringstream in(content, std::ios::binary);
        read_mesh(in, format, name);
      },
      name, what);
}

std::string to_string(MeshFormat format, const TriMesh& mesh, bool binary) {
  std::ostringstream out(std::ios::binary);
  MeshWriteOptions opt;
  opt.binary = binary;
  write_mesh(out, format, mesh, opt);
  return out.str();
}

const char* kTetraPly =
    "ply\n"
    "format ascii 1.0\n"
    "element vertex 4\n"
    "property float x\n"
    "property float y\n"
    "property float z\n"
    "element face 4\n"
    "property list uchar int vertex_indices\n"
    "end_header\n"
    "0 0 0\n1 0 0\n0 1 0\n0 0 1\n"
    "3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";

}  // namespace

// --- round trips through streams -------------------------------------------------------------

TEST(MeshIo, ObjRoundTrip) {
  const TriMesh m = sample_mesh();
  MeshReadInfo info;
  const TriMesh back = round_trip(MeshFormat::Obj, m, true, &info);
  expect_same_mesh_near(back, m, 1e-6, "obj");
  EXPECT_EQ(info.space, "LPS");
  EXPECT_FALSE(info.converted_from_ras);
}

TEST(MeshIo, PlyBinaryRoundTripIsExact) {
  const TriMesh m = sample_mesh();
  expect_same_mesh_exact(round_trip(MeshFormat::Ply, m, true), m, "ply binary");
  EXPECT_TRUE(contains(to_string(MeshFormat::Ply, m, true), "format binary_little_endian"));
}

TEST(MeshIo, PlyAsciiRoundTrip) {
  const TriMesh m = sample_mesh();
  const std::string text = to_string(MeshFormat::Ply, m, false);
  EXPECT_TRUE(contains(text, "format ascii 1.0"));
  EXPECT_TRUE(contains(text, "SPACE=LPS"));
  expect_same_mesh_near(round_trip(MeshFormat::Ply, m, false), m, 1e-8, "ply ascii");
}

TEST(MeshIo, PlyDoublesSurviveExactlyWhenRepresentable) {
  // Coordinates that nine significant digits hold exactly survive even the ascii form.
  TriMesh m;
  m.vertices = {Vec3(0, 0, 0), Vec3(1.5, -2.25, 0.125), Vec3(-3.75, 4, 1024),
                Vec3(0.0625, 7, -8.5)};
  m.faces = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  expect_same_mesh_exact(round_trip(MeshFormat::Ply, m, false), m, "ply ascii exact values");
  expect_same_mesh_exact(round_trip(MeshFormat::Ply, m, true), m, "ply binary exact values");
}

TEST(MeshIo, StlBinaryRoundTrip) {
  const TriMesh m = sample_mesh();
  const std::string bytes = to_string(MeshFormat::Stl, m, true);
  EXPECT_EQ(bytes.size(), 84u + 50u * m.faces.size());
  expect_same_mesh_welded(round_trip(MeshFormat::Stl, m, true), m, 1e-6, "stl binary");
}

TEST(MeshIo, StlAsciiRoundTrip) {
  const TriMesh m = sample_mesh();
  const std::string text = to_string(MeshFormat::Stl, m, false);
  EXPECT_EQ(text.rfind("solid", 0), 0u);
  expect_same_mesh_welded(round_trip(MeshFormat::Stl, m, false), m, 1e-6, "stl ascii");
}

TEST(MeshIo, VtpBinaryAndAsciiRoundTripViaMesh) {
  const TriMesh m = sample_mesh();
  expect_same_mesh_exact(round_trip(MeshFormat::Vtp, m, true), m, "vtp binary");
  expect_same_mesh_near(round_trip(MeshFormat::Vtp, m, false), m, 1e-8, "vtp ascii");
  EXPECT_TRUE(contains(to_string(MeshFormat::Vtp, m, true), "format=\"binary\""));
  EXPECT_TRUE(contains(to_string(MeshFormat::Vtp, m, false), "format=\"ascii\""));
}

TEST(MeshIo, VtpRoundTripViaPolyData) {
  const TriMesh m = sample_mesh();
  PolyData data;
  data.points = m.vertices;
  data.triangles = m.faces;
  for (bool binary : {true, false}) {
    std::stringstream buffer(std::ios::in | std::ios::out | std::ios::binary);
    write_polydata(buffer, data, binary);
    buffer.seekg(0);
    const PolyData back = read_polydata(buffer, "poly.vtp");
    ASSERT_EQ(back.points.size(), data.points.size());
    EXPECT_EQ(back.triangles, data.triangles);
    EXPECT_TRUE(back.lines.empty());
    for (size_t i = 0; i < data.points.size(); ++i) {
      if (binary) {
        EXPECT_EQ(back.points[i], data.points[i]) << i;
      } else {
        EXPECT_LE(rel_err(back.points[i], data.points[i]), 1e-8) << i;
      }
    }
  }
}

TEST(MeshIo, PolyDataWithLinesAndPointData) {
  PolyData data;
  data.points = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1, 1, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)};
  data.lines = {{0, 1, 2}, {3, 4}};
  data.triangles = {{0, 1, 4}};
  data.point_data.push_back({"radius_mm", 1, {0.5, 1.5, 2.5, 3.5, 4.5}});
  data.point_data.push_back({"direction", 3, std::vector<double>(15, 0.25)});
  data.cell_data.push_back({"segment_id", 1, {7, 8, 9}});
  for (bool binary : {true, false}) {
    TempDir tmp;
    const fs::path path = tmp.path() / "skeleton.vtp";
    {
      std::ofstream out(path, std::ios::binary);
      write_polydata(out, data, binary);
    }
    std::ifstream in(path, std::ios::binary);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_TRUE(contains(text, "<Lines>")) << "binary=" << binary;
    EXPECT_TRUE(contains(text, "<PointData>"));
    EXPECT_TRUE(contains(text, "Name=\"radius_mm\""));
    EXPECT_TRUE(contains(text, "Name=\"direction\""));
    EXPECT_TRUE(contains(text, "NumberOfComponents=\"3\""));
    EXPECT_TRUE(contains(text, "<CellData>"));
    EXPECT_TRUE(contains(text, "Name=\"segment_id\""));
    EXPECT_TRUE(contains(text, "NumberOfLines=\"2\""));
    EXPECT_TRUE(contains(text, "NumberOfPolys=\"1\""));
    EXPECT_TRUE(contains(text, "NumberOfPoints=\"5\""));

    std::istringstream back_in(text, std::ios::binary);
    const PolyData back = read_polydata(back_in, path.string());
    EXPECT_EQ(back.points, data.points);
    EXPECT_EQ(back.lines, data.lines);
    EXPECT_EQ(back.triangles, data.triangles);
  }
}

// --- files ---------------------------------------------------------------------------------

TEST(MeshIo, WriteAndReadFilesInEveryFormat) {
  TempDir tmp;
  const TriMesh m = sample_mesh();
  struct Case {
    std::string name;
    bool binary;
  };
  const std::vector<Case> cases = {{"a.obj", true},  {"b.ply", true},    {"c.ply", false},
                                   {"d.stl", true},  {"e.stl", false},   {"f.vtp", true},
                                   {"g.vtp", false}, {"UPPER.PLY", true}};
  std::vector<std::string> expected_names;
  for (const Case& c : cases) {
    const fs::path path = tmp.path() / c.name;
    MeshWriteOptions opt;
    opt.binary = c.binary;
    opt.comment = "test provenance";
    write_mesh(path, m, opt);
    ASSERT_TRUE(fs::exists(path)) << c.name;
    expected_names.push_back(c.name);
    MeshReadInfo info;
    const TriMesh back = read_mesh(path, &info);
    EXPECT_EQ(info.space, "LPS") << c.name;
    EXPECT_FALSE(info.converted_from_ras) << c.name;
    const MeshFormat f = mesh_format_from_path(path);
    if (f == MeshFormat::Stl) {
      expect_same_mesh_welded(back, m, 1e-6, c.name);
    } else if (f == MeshFormat::Obj || !c.binary) {
      expect_same_mesh_near(back, m, 1e-6, c.name);
    } else {
      expect_same_mesh_exact(back, m, c.name);
    }
  }
  // Only the final files: no temporaries left behind.
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(tmp.path()))
    names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  std::sort(expected_names.begin(), expected_names.end());
  EXPECT_EQ(names, expected_names);
}

TEST(MeshIo, FormatFromPath) {
  EXPECT_EQ(mesh_format_from_path("x/y/mesh.obj"), MeshFormat::Obj);
  EXPECT_EQ(mesh_format_from_path("mesh.ply"), MeshFormat::Ply);
  EXPECT_EQ(mesh_format_from_path("mesh.STL"), MeshFormat::Stl);
  EXPECT_EQ(mesh_format_from_path("mesh.Vtp"), MeshFormat::Vtp);
  expect_input_error([] { mesh_format_from_path("some/dir/points.xyz"); }, "points.xyz", ".xyz");
  try {
    mesh_format_from_path("cloud.xyz");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_TRUE(contains(e.what(), "cloud.xyz")) << e.what();
    EXPECT_TRUE(contains(e.what(), ".xyz")) << e.what();
    EXPECT_EQ(e.input(), "cloud.xyz");
  }
  expect_input_error([] { mesh_format_from_path("noextension"); }, "noextension", "no extension");
}

TEST(MeshIo, WriteMeshRejectsUnknownExtension) {
  TempDir tmp;
  const fs::path path = tmp.path() / "out.xyz";
  expect_input_error([&] { write_mesh(path, sample_mesh()); }, "out.xyz", "write .xyz");
  EXPECT_TRUE(fs::is_empty(tmp.path()));
}

// --- frames ----------------------------------------------------------------------------------

TEST(MeshIo, PlyInRasIsConvertedToLps) {
  std::string ply = kTetraPly;
  ply.insert(ply.find("element vertex"), "comment SPACE=RAS\n");
  std::istringstream in(ply);
  MeshReadInfo info;
  const TriMesh m = read_mesh(in, MeshFormat::Ply, "ras.ply", &info);
  EXPECT_TRUE(info.converted_from_ras);
  EXPECT_EQ(info.space, "LPS");
  ASSERT_EQ(m.num_vertices(), 4);
  const std::vector<Vec3> ras = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)};
  for (int v = 0; v < 4; ++v) {
    EXPECT_EQ(m.vertices[v].x(), -ras[v].x()) << v;
    EXPECT_EQ(m.vertices[v].y(), -ras[v].y()) << v;
    EXPECT_EQ(m.vertices[v].z(), ras[v].z()) << v;
  }
  // RAS -> LPS is a rotation: the surface stays outward.
  EXPECT_TRUE(check_topology(m).outward);
}

TEST(MeshIo, PlyWithoutSpaceCommentIsLps) {
  std::istringstream in(kTetraPly);
  MeshReadInfo info;
  const TriMesh m = read_mesh(in, MeshFormat::Ply, "plain.ply", &info);
  EXPECT_FALSE(info.converted_from_ras);
  EXPECT_EQ(info.space, "LPS");
  EXPECT_EQ(m.vertices[1], Vec3(1, 0, 0));
}

TEST(MeshIo, ObjAndStlInRasAreConverted) {
  const std::string obj = "# SPACE=RAS\nv 1 2 3\nv 4 5 6\nv 7 8 10\nf 1 2 3\n";
  std::istringstream in(obj);
  MeshReadInfo info;
  const TriMesh m = read_mesh(in, MeshFormat::Obj, "ras.obj", &info);
  EXPECT_TRUE(info.converted_from_ras);
  EXPECT_EQ(m.vertices[0], Vec3(-1, -2, 3));
  EXPECT_EQ(m.vertices[2], Vec3(-7, -8, 10));

  const std::string stl =
      "solid exported SPACE=RAS\n facet normal 0 0 1\n  outer loop\n   vertex 1 2 3\n   vertex 4 5 "
      "6\n"
      "   vertex 7 8 10\n  endloop\n endfacet\nendsolid\n";
  std::istringstream sin(stl);
  MeshReadInfo sinfo;
  const TriMesh s = read_mesh(sin, MeshFormat::Stl, "ras.stl", &sinfo);
  EXPECT_TRUE(sinfo.converted_from_ras);
  ASSERT_EQ(s.num_vertices(), 3);
  EXPECT_EQ(s.vertices[1], Vec3(-4, -5, 6));
}

// --- malformed input ---------------------------------------------------------------------------

TEST(MeshIo, TruncatedBinaryPlyThrows) {
  const std::string full = to_string(MeshFormat::Ply, sample_mesh(), true);
  for (size_t cut : {size_t{1}, size_t{13}, full.size() / 2}) {
    expect_stream_error(full.substr(0, full.size() - cut), MeshFormat::Ply, "trunc.ply",
                        "binary PLY cut by " + std::to_string(cut));
  }
}

TEST(MeshIo, TruncatedAsciiPlyThrows) {
  const std::string full = kTetraPly;
  expect_stream_error(full.substr(0, full.size() - 8), MeshFormat::Ply, "short.ply",
                      "ascii PLY cut short");
}

TEST(MeshIo, PlyWithoutEndHeaderThrows) {
  std::string ply = kTetraPly;
  ply.erase(ply.find("end_header\n"), std::strlen("end_header\n"));
  expect_stream_error(ply, MeshFormat::Ply, "noend.ply", "PLY without end_header");
  expect_stream_error("ply\nformat ascii 1.0\nelement vertex 3\n", MeshFormat::Ply,
                      "header_only.ply", "header only");
  expect_stream_error("not a ply file\n", MeshFormat::Ply, "notply.ply", "no magic");
}

TEST(MeshIo, PlyFaceIndexOutOfRangeThrows) {
  std::string ply = kTetraPly;
  ply.replace(ply.find("3 1 2 3\n"), 8, "3 1 2 9\n");
  expect_stream_error(ply, MeshFormat::Ply, "badindex.ply", "PLY face index out of range");
}

TEST(MeshIo, ObjFaceIndexOutOfRangeThrows) {
  expect_stream_error("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", MeshFormat::Obj, "range.obj",
                      "OBJ index 4 of 3");
  expect_stream_error("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -4 1 2\n", MeshFormat::Obj, "negative.obj",
                      "OBJ relative index before the first vertex");
}

TEST(MeshIo, ObjIndexZeroThrows) {
  expect_stream_error("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", MeshFormat::Obj, "zero.obj",
                      "OBJ index 0");
}

TEST(MeshIo, ObjNegativeAndSlashedIndicesWork) {
  std::istringstream in(
      "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nvn 0 0 1\n"
      "f 1//1 3//1 2//1\nf -4 -3 -1\nf 1/1/1 4/1/1 3/1/1\nf 2 3 4\n");
  const TriMesh m = read_mesh(in, MeshFormat::Obj, "tet.obj");
  ASSERT_EQ(m.num_faces(), 4);
  EXPECT_EQ(m.faces[0], (Face{0, 2, 1}));
  EXPECT_EQ(m.faces[1], (Face{0, 1, 3}));
  EXPECT_EQ(m.faces[2], (Face{0, 3, 2}));
  EXPECT_TRUE(check_topology(m).outward);
}

TEST(MeshIo, ObjQuadIsSplitIntoTriangles) {
  std::istringstream in("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n");
  const TriMesh m = read_mesh(in, MeshFormat::Obj, "quad.obj");
  ASSERT_EQ(m.num_faces(), 2);
  EXPECT_EQ(m.faces[0], (Face{0, 1, 2}));
  EXPECT_EQ(m.faces[1], (Face{0, 2, 3}));
}

TEST(MeshIo, EmptyObjThrows) {
  expect_stream_error("# nothing here\nv 0 0 0\nv 1 0 0\n", MeshFormat::Obj, "empty.obj",
                      "OBJ without faces");
  expect_stream_error("", MeshFormat::Obj, "blank.obj", "empty OBJ");
}

TEST(MeshIo, StlNeitherBinaryNorAsciiThrows) {
  expect_stream_error("this is not an STL file at all\n", MeshFormat::Stl, "short.stl",
                      "short non-STL");
  // Long enough to be binary but its size does not match the triangle count it declares.
  std::string bad(84 + 50 * 3 + 7, '\0');
  const std::uint32_t n = 3;
  std::memcpy(bad.data() + 80, &n, 4);
  expect_stream_error(bad, MeshFormat::Stl, "wrongsize.stl", "binary STL of the wrong size");
  // A valid binary STL with a byte missing.
  const std::string full = to_string(MeshFormat::Stl, sample_mesh(), true);
  expect_stream_error(full.substr(0, full.size() - 1), MeshFormat::Stl, "cut.stl",
                      "truncated binary STL");
}

TEST(MeshIo, BinaryStlWhoseHeaderStartsWithSolidIsRead) {
  std::string bytes = to_string(MeshFormat::Stl, sample_mesh(), true);
  std::memcpy(bytes.data(), "solid", 5);
  std::istringstream in(bytes, std::ios::binary);
  const TriMesh m = read_mesh(in, MeshFormat::Stl, "solidheader.stl");
  EXPECT_EQ(m.num_faces(), sample_mesh().num_faces());
}

TEST(MeshIo, VtpUnclosedDataArrayThrows) {
  const std::string good = to_string(MeshFormat::Vtp, sample_mesh(), false);
  const size_t points = good.find("<Points>");
  ASSERT_NE(points, std::string::npos);
  const size_t close = good.find("</DataArray>", points);
  ASSERT_NE(close, std::string::npos);
  std::string bad = good;
  bad.erase(close, std::strlen("</DataArray>"));
  expect_stream_error(bad, MeshFormat::Vtp, "unclosed.vtp", "VTP with an unclosed DataArray");
  // Truncated in the middle of the points.
  expect_stream_error(good.substr(0, close - 20), MeshFormat::Vtp, "truncated.vtp",
                      "VTP cut inside Points");
}

TEST(MeshIo, VtpWithCompressorThrows) {
  std::string vtp = to_string(MeshFormat::Vtp, sample_mesh(), true);
  const size_t tag = vtp.find("<VTKFile");
  ASSERT_NE(tag, std::string::npos);
  vtp.insert(tag + std::strlen("<VTKFile"), " compressor=\"vtkZLibDataCompressor\"");
  expect_stream_error(vtp, MeshFormat::Vtp, "compressed.vtp", "VTP with compressor");
}

TEST(MeshIo, VtpOtherMalformedInputThrows) {
  expect_stream_error("<?xml version=\"1.0\"?>\n<NotVtk/>\n", MeshFormat::Vtp, "novtk.vtp",
                      "no VTKFile");
  std::string image = to_string(MeshFormat::Vtp, sample_mesh(), true);
  image.replace(image.find("type=\"PolyData\""), std::strlen("type=\"PolyData\""),
                "type=\"ImageData\"");
  expect_stream_error(image, MeshFormat::Vtp, "image.vtp", "not PolyData");
  std::string bad_base64 = to_string(MeshFormat::Vtp, sample_mesh(), true);
  const size_t at = bad_base64.find("format=\"binary\">");
  ASSERT_NE(at, std::string::npos);
  bad_base64.insert(bad_base64.find('>', at) + 1, "!!!");
  expect_stream_error(bad_base64, MeshFormat::Vtp, "badbase64.vtp", "invalid base64");
}

TEST(MeshIo, MissingFileThrowsNamingIt) {
  TempDir tmp;
  const fs::path missing = tmp.path() / "no_such_mesh.ply";
  expect_input_error([&] { read_mesh(missing); }, "no_such_mesh.ply", "missing file");
  expect_input_error([&] { read_mesh(tmp.path() / "folder.obj"); }, "folder.obj", "missing obj");
  fs::create_directories(tmp.path() / "dir.stl");
  expect_input_error([&] { read_mesh(tmp.path() / "dir.stl"); }, "dir.stl", "a folder");
}

TEST(MeshIo, MalformedFileOnDiskNamesThePath) {
  TempDir tmp;
  const fs::path path = tmp.path() / "broken.obj";
  {
    std::ofstream out(path);
    out << "v 0 0 0\nv 1 0 0\nf 1 2 3\n";
  }
  expect_input_error([&] { read_mesh(path); }, path.string(), "broken obj on disk");
}

TEST(MeshIo, WriteIntoMissingFolderThrows) {
  TempDir tmp;
  const fs::path path = tmp.path() / "missing_folder" / "out.ply";
  expect_input_error([&] { write_mesh(path, sample_mesh()); }, "out.ply",
                     "write into a missing folder");
}

TEST(MeshIo, NoteSpace) {
  MeshReadInfo info;
  note_space("comment nothing here", info);
  EXPECT_EQ(info.space, "LPS");
  note_space("comment space=ras", info);
  EXPECT_EQ(info.space, "RAS");
  note_space("comment SPACE=LPS", info);
  EXPECT_EQ(info.space, "LPS");
}

// --- limits checked for the fuzz targets (fuzz/fuzz_mesh_ply) ---------------------------------

TEST(MeshIo, PlyAbsurdElementCountIsRefusedUpFront) {
  std::string ply = kTetraPly;
  ply.replace(ply.find("element vertex 4"), 16, "element vertex 1000000000000");
  try {
    std::istringstream in(ply, std::ios::binary);
    read_mesh(in, MeshFormat::Ply, "huge.ply");
    FAIL() << "a PLY claiming 10^12 vertices was read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("1000000000000 vertex elements"), std::string::npos)
        << e.what();
  }
}

TEST(MeshIo, PlyElementsWithoutPropertiesCostNothing) {
  // Elements with no properties take no bytes; a reader that looped over their claimed count
  // spun for minutes on a few hundred bytes of header.
  std::string extra;
  for (int k = 0; k < 50; ++k) extra += "element junk" + std::to_string(k) + " 200000000\n";
  std::string ply = kTetraPly;
  ply.insert(ply.find("end_header"), extra);
  std::istringstream in(ply, std::ios::binary);
  const TriMesh mesh = read_mesh(in, MeshFormat::Ply, "junk.ply");
  EXPECT_EQ(mesh.num_vertices(), 4);
  EXPECT_EQ(mesh.num_faces(), 4);
}
