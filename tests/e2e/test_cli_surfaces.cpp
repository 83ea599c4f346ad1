// `medial` and `build` from a closed surface mesh alone; open and non-manifold meshes refused
// with what is wrong and where, unless --repair; the frame a mesh's header declares.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "e2e/cli_refusal.hpp"
#include "medspring/mesh/io/mesh_io.hpp"
#include "test_support.hpp"

using namespace medspring;
using medspring::test::expect_cli_refusal;
using medspring::test::run_cli;
using medspring::test::TempDir;
namespace fs = std::filesystem;

namespace {

// The phantom kidney's balloon surface, and broken copies of it.
struct Surfaces {
  TempDir dir{"medspring-surfaces"};
  fs::path good, open, nonmanifold, ras, two;
  Surfaces() {
    auto r = run_cli("-q phantom --out " + (dir / "p").string());
    EXPECT_EQ(r.status, 0) << r.output;
    r = run_cli("-q segment --mask " + (dir / "p" / "mask.nii.gz").string() +
                " --vertices 458 --out " + (dir / "s").string());
    EXPECT_EQ(r.status, 0) << r.output;
    good = dir / "s" / "surface.ply";
    const TriMesh m = read_mesh(good);
    TriMesh cut = m;  // three faces gone: an STL exported with a hole
    cut.faces.erase(cut.faces.begin() + 10, cut.faces.begin() + 13);
    open = dir / "open.stl";
    write_mesh(open, cut);
    TriMesh fin = m;  // a fin: a third face on the first face's first edge
    fin.vertices.push_back(m.vertices[fin.faces[0][2]] * 0.9);
    fin.faces.push_back({fin.faces[0][1], fin.faces[0][0], fin.num_vertices() - 1});
    nonmanifold = dir / "fin.obj";
    write_mesh(nonmanifold, fin);
    TriMesh pair = m;  // two organs in one file: the surface and a copy beside it
    for (const Vec3& v : m.vertices) pair.vertices.push_back(v + Vec3(200, 0, 0));
    for (const Face& f : m.faces)
      pair.faces.push_back(
          {f[0] + m.num_vertices(), f[1] + m.num_vertices(), f[2] + m.num_vertices()});
    two = dir / "two.ply";
    write_mesh(two, pair);
    // The same surface in RAS, as the header says (3D Slicer's older models).
    ras = dir / "ras.obj";
    std::ofstream o(ras);
    o.precision(17);
    o << "# SPACE=RAS\n";
    for (const Vec3& v : m.vertices) o << "v " << -v.x() << ' ' << -v.y() << ' ' << v.z() << '\n';
    for (const Face& f : m.faces)
      o << "f " << f[0] + 1 << ' ' << f[1] + 1 << ' ' << f[2] + 1 << '\n';
  }
};

const Surfaces& surfaces() {
  static const Surfaces s;
  return s;
}

nlohmann::json read_json(const fs::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

}  // namespace

TEST(CliSurfaces, AnOpenMeshIsRefusedWithWhereItIsOpen) {
  TempDir d("medspring-surface-out");
  for (const char* cmd : {"medial", "build"}) {
    const fs::path out = d / (std::string(cmd) + (std::string(cmd) == "build" ? ".json" : ""));
    expect_cli_refusal(
        std::string(cmd) + " --surface " + surfaces().open.string() + " --out " + out.string(), out,
        {"open.stl", "boundary edges (not closed), the first between vertices", " at (",
         "--repair"});
  }
}

TEST(CliSurfaces, ANonManifoldMeshIsRefusedWithWhereItIsNot) {
  TempDir d("medspring-surface-out");
  expect_cli_refusal(
      "medial --surface " + surfaces().nonmanifold.string() + " --out " + (d / "m").string(),
      d / "m", {"fin.obj", "1 edges on 3 or more faces, the first between vertices"});
  expect_cli_refusal(
      "build --surface " + surfaces().nonmanifold.string() + " --out " + (d / "h.json").string(),
      d / "h.json", {"fin.obj", "edges on 3 or more faces"});
}

TEST(CliSurfaces, TwoPiecesAreRefused) {
  TempDir d("medspring-surface-out");
  expect_cli_refusal("medial --surface " + surfaces().two.string() + " --out " + (d / "m").string(),
                     d / "m", {"two.ply", "2 separate pieces", "--repair keeps the largest"});
}

TEST(CliSurfaces, RepairMakesThemUsable) {
  TempDir d("medspring-surface-out");
  for (const fs::path& in : {surfaces().open, surfaces().nonmanifold, surfaces().two}) {
    const auto r = run_cli("medial --surface " + in.string() + " --repair --out " +
                           (d / in.stem().string()).string());
    EXPECT_EQ(r.status, 0) << r.output;
    EXPECT_NE(r.output.find(in.string() + ": "), std::string::npos) << r.output;  // what it did
    EXPECT_EQ(read_json(d / in.stem().string() / "medial.json")["atoms"].size(), 24u);
  }
}

TEST(CliSurfaces, BuildFromASurfaceAloneMakesItsMedialRepresentation) {
  TempDir d("medspring-surface-out");
  auto r = run_cli("-q build --surface " + surfaces().good.string() + " --out " +
                   (d / "alone.json").string());
  ASSERT_EQ(r.status, 0) << r.output;
  r = run_cli("-q medial --surface " + surfaces().good.string() + " --out " + (d / "m").string());
  ASSERT_EQ(r.status, 0) << r.output;
  r = run_cli("-q build --surface " + surfaces().good.string() + " --medial " +
              (d / "m" / "medial.json").string() + " --out " + (d / "two_steps.json").string());
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json alone = read_json(d / "alone.json"), steps = read_json(d / "two_steps.json");
  EXPECT_EQ(alone["report"]["atoms"], 24);
  for (const char* key : {"points", "surface_faces", "families", "volume"})
    EXPECT_EQ(alone[key], steps[key]) << key;
}

TEST(CliSurfaces, AMeshInRasGivesTheSameAtomsAsInLps) {
  TempDir d("medspring-surface-out");
  for (const auto& [name, in] :
       {std::pair{"lps", surfaces().good}, std::pair{"ras", surfaces().ras}}) {
    const auto r = run_cli("-q medial --surface " + in.string() + " --out " + (d / name).string());
    ASSERT_EQ(r.status, 0) << r.output;
  }
  const auto a = read_json(d / "lps" / "medial.json")["atoms"];
  const auto b = read_json(d / "ras" / "medial.json")["atoms"];
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i)
    for (int k = 0; k < 3; ++k)
      EXPECT_NEAR(a[i]["position"][k].get<double>(), b[i]["position"][k].get<double>(), 1e-6);
}
