// Tests of fem/tet_mesh.hpp: the structured box, the quality measures, the checks, TetGen's
// meshes of closed surfaces and the VTK writer.

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "expect_input_error.hpp"
#include "medspring/fem/tet_mesh.hpp"
#include "medspring/mesh/icosphere.hpp"
#include "medspring/mesh/tri_mesh.hpp"
#include "test_support.hpp"

using namespace medspring;
using medspring::test::expect_input_error;

namespace {

constexpr double kPi = 3.14159265358979323846;

std::set<std::array<int, 3>> unoriented(const std::vector<Face>& faces) {
  std::set<std::array<int, 3>> s;
  for (Face f : faces) {
    std::sort(f.begin(), f.end());
    s.insert(f);
  }
  return s;
}

// Volume enclosed by the boundary faces (divergence theorem): equals the tets' volume only
// when every face points outward.
double boundary_volume(const TetMesh& m) {
  double v = 0;
  for (const Face& f : m.boundary) v += m.nodes[f[0]].dot(m.nodes[f[1]].cross(m.nodes[f[2]])) / 6;
  return v;
}

// Torus of radii R and r as an n x m grid of quads, each split in two, outward.
TriMesh torus(int n, int m, double R, double r) {
  TriMesh t;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) {
      const double u = 2 * kPi * i / n, v = 2 * kPi * j / m;
      t.vertices.emplace_back((R + r * std::cos(v)) * std::cos(u),
                              (R + r * std::cos(v)) * std::sin(u), r * std::sin(v));
    }
  auto id = [&](int i, int j) { return (i % n) * m + (j % m); };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) {
      t.faces.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      t.faces.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  if (signed_volume(t) < 0) flip_orientation(t);
  return t;
}

// Unit right tetrahedron as a surface, outward.
TriMesh tetrahedron_surface(const Vec3& offset) {
  TriMesh m;
  m.vertices = {offset, offset + Vec3(1, 0, 0), offset + Vec3(0, 1, 0), offset + Vec3(0, 0, 1)};
  m.faces = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  return m;
}

// This process's TetGen folders left in the temporary directory.
int leftover_tetgen_folders() {
  const std::string prefix = "medspring-tetgen-" + std::to_string(getpid()) + "-";
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(std::filesystem::temp_directory_path()))
    if (e.path().filename().string().rfind(prefix, 0) == 0) ++n;
  return n;
}

// TetGen keeps the radius-edge bound in the interior only: a tet touching the surface may
// exceed it where splitting it would put a point too close to the surface (measured: up to
// 2.3 for a bound of 1.5 on refined icospheres, in under 1% of the tets).
void expect_radius_edge_bound(const TetMesh& m, double bound) {
  std::vector<char> on_surface(m.nodes.size(), 0);
  for (const Face& f : m.boundary)
    for (int v : f) on_surface[v] = 1;
  int touching_over = 0;
  for (int t = 0; t < m.num_tets(); ++t) {
    const Tet& k = m.tets[t];
    const TetMesh one{
        {m.nodes[k[0]], m.nodes[k[1]], m.nodes[k[2]], m.nodes[k[3]]}, {{0, 1, 2, 3}}, {}, 0};
    const double r = tet_quality(one).max_radius_edge;
    const bool touches = std::any_of(k.begin(), k.end(), [&](int v) { return on_surface[v]; });
    if (!touches) {
      EXPECT_LE(r, bound + 1e-6) << "interior tet " << t;
    }
    touching_over += touches && r > bound + 1e-6;
    EXPECT_LT(r, 2 * bound) << "tet " << t;
  }
  EXPECT_LE(touching_over, m.num_tets() / 50);
}

using medspring::test::slurp;

}  // namespace

// ---- the box ----

TEST(BoxTetMesh, FillsTheBoxWithPositiveTetsAndAClosedOutwardBoundary) {
  const Vec3 lo(-1, 0, 2), hi(1, 1.5, 2.5);
  const Vec3i cells(4, 3, 2);
  const TetMesh m = box_tet_mesh(lo, hi, cells);
  EXPECT_EQ(m.num_nodes(), 5 * 4 * 3);
  EXPECT_EQ(m.num_tets(), 6 * 4 * 3 * 2);
  EXPECT_EQ(m.surface_points, 0);
  EXPECT_EQ(validate_tet_mesh(m), "");

  const double box = 2 * 1.5 * 0.5;
  double sum = 0;
  for (int t = 0; t < m.num_tets(); ++t) {
    EXPECT_GT(tet_volume(m, t), 0) << "tet " << t;
    sum += tet_volume(m, t);
  }
  // Every tet is (cell volume) / 6; only the division by six rounds.
  EXPECT_NEAR(sum, box, 1e-14 * box);
  EXPECT_NEAR(tet_quality(m).volume, box, 1e-14 * box);

  // Two triangles per cell face on the box's surface.
  EXPECT_EQ(m.boundary.size(), 2u * 2 * (4 * 3 + 3 * 2 + 4 * 2));
  EXPECT_NEAR(boundary_volume(m), box, 1e-12);
  for (const Face& f : m.boundary) {
    // Each boundary face lies in one of the six sides.
    bool on_side = false;
    for (int d = 0; d < 3; ++d)
      for (double side : {lo[d], hi[d]})
        on_side |= m.nodes[f[0]][d] == side && m.nodes[f[1]][d] == side && m.nodes[f[2]][d] == side;
    EXPECT_TRUE(on_side);
  }
}

TEST(BoxTetMesh, NumbersNodesXFastestThenYThenZ) {
  const Vec3 lo(0, 0, 0), hi(3, 2, 1);
  const TetMesh m = box_tet_mesh(lo, hi, Vec3i(3, 2, 1));
  for (int k = 0; k <= 1; ++k)
    for (int j = 0; j <= 2; ++j)
      for (int i = 0; i <= 3; ++i) EXPECT_EQ(m.nodes[i + 4 * (j + 3 * k)], Vec3(i, j, k));
}

TEST(BoxTetMesh, RefusesEmptyOrInvertedBoxes) {
  expect_input_error([] { box_tet_mesh(Vec3::Zero(), Vec3::Ones(), Vec3i(1, 0, 1)); },
                     {"box mesh", "at least one cell"});
  expect_input_error([] { box_tet_mesh(Vec3::Ones(), Vec3::Zero(), Vec3i(1, 1, 1)); },
                     {"box mesh", "hi above lo"});
}

// ---- quality ----

TEST(TetQuality, KuhnCubeHasTheKnownAngles) {
  // Each Kuhn tet of the unit cube has dihedral angles of 45, 60 and 90 degrees, its
  // circumsphere is the cube's (radius sqrt(3)/2) and its shortest edge is 1.
  const TetMesh m = box_tet_mesh(Vec3::Zero(), Vec3::Ones(), Vec3i(1, 1, 1));
  const TetQuality q = tet_quality(m);
  EXPECT_EQ(q.tets, 6);
  EXPECT_NEAR(q.volume, 1, 1e-15);
  EXPECT_NEAR(q.min_volume, 1.0 / 6, 1e-15);
  EXPECT_NEAR(q.max_radius_edge, std::sqrt(3.0) / 2, 1e-12);
  EXPECT_NEAR(q.min_dihedral_deg, 45, 1e-9);
  EXPECT_NEAR(q.max_dihedral_deg, 90, 1e-9);
  // 12 cube edges, 6 face diagonals and the main diagonal, each counted once.
  EXPECT_NEAR(q.mean_edge, (12 + 6 * std::sqrt(2.0) + std::sqrt(3.0)) / 19, 1e-12);

  // A 60 degree angle is there too: at the cube's face-diagonal edges.
  const TetMesh one{m.nodes, {m.tets[0]}, {}, 0};
  bool has60 = false;
  const Tet& t = m.tets[0];
  for (int i = 0; i < 4; ++i)
    for (int j = i + 1; j < 4; ++j) {
      // Angle at edge (i, j) between the faces holding the two other nodes.
      int o[2], n = 0;
      for (int k = 0; k < 4; ++k)
        if (k != i && k != j) o[n++] = k;
      const Vec3 a = m.nodes[t[i]], e = (m.nodes[t[j]] - a).normalized();
      Vec3 u = m.nodes[t[o[0]]] - a, v = m.nodes[t[o[1]]] - a;
      u -= u.dot(e) * e;
      v -= v.dot(e) * e;
      has60 |= std::abs(std::acos(u.normalized().dot(v.normalized())) * 180 / kPi - 60) < 1e-9;
    }
  EXPECT_TRUE(has60);
  EXPECT_NEAR(tet_quality(one).min_dihedral_deg, 45, 1e-9);
}

TEST(TetQuality, RegularTetHasRatioSqrt6Over4) {
  TetMesh m;
  m.nodes = {{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}};
  m.tets = {{0, 1, 2, 3}};
  if (tet_volume(m, 0) < 0) std::swap(m.tets[0][2], m.tets[0][3]);
  const TetQuality q = tet_quality(m);
  EXPECT_NEAR(q.max_radius_edge, std::sqrt(6.0) / 4, 1e-12);
  EXPECT_NEAR(q.min_dihedral_deg, std::acos(1.0 / 3) * 180 / kPi, 1e-9);
  EXPECT_NEAR(q.max_dihedral_deg, std::acos(1.0 / 3) * 180 / kPi, 1e-9);
  EXPECT_NEAR(q.volume, 8.0 / 3, 1e-12);
  EXPECT_NEAR(q.mean_edge, 2 * std::sqrt(2.0), 1e-12);
}

// ---- boundary and checks ----

TEST(BoundaryFaces, AreTheUnsharedFacesOrientedOutward) {
  TetMesh m;
  m.nodes = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 1}};
  m.tets = {{0, 1, 2, 3}, {1, 2, 3, 4}};
  if (tet_volume(m, 1) < 0) std::swap(m.tets[1][2], m.tets[1][3]);
  m.boundary = boundary_faces(m.tets, m.num_nodes());
  EXPECT_EQ(m.boundary.size(), 6u);  // the shared face (1, 2, 3) is inside
  EXPECT_EQ(unoriented(m.boundary).count({1, 2, 3}), 0u);
  EXPECT_NEAR(boundary_volume(m), tet_quality(m).volume, 1e-15);
  EXPECT_EQ(validate_tet_mesh(m), "");
}

TEST(ValidateTetMesh, NamesTheFirstProblem) {
  const TetMesh good = box_tet_mesh(Vec3::Zero(), Vec3::Ones(), Vec3i(2, 1, 1));
  ASSERT_EQ(validate_tet_mesh(good), "");

  TetMesh m = good;
  std::swap(m.tets[3][0], m.tets[3][1]);
  EXPECT_NE(validate_tet_mesh(m).find("tet 3"), std::string::npos);
  EXPECT_NE(validate_tet_mesh(m).find("inverted"), std::string::npos);

  m = good;
  m.tets[2][1] = m.num_nodes();
  EXPECT_NE(validate_tet_mesh(m).find("outside"), std::string::npos);

  m = good;
  m.nodes[m.tets[0][3]] = m.nodes[m.tets[0][0]];  // collapses tets onto a point
  EXPECT_NE(validate_tet_mesh(m), "");

  m = good;
  m.tets.push_back(m.tets[0]);  // the same tet twice overlaps itself
  EXPECT_NE(validate_tet_mesh(m).find("overlap"), std::string::npos);

  m = good;
  m.boundary.pop_back();
  EXPECT_NE(validate_tet_mesh(m).find("boundary lists"), std::string::npos);

  m = good;
  std::swap(m.boundary[0][1], m.boundary[0][2]);  // inward
  EXPECT_NE(validate_tet_mesh(m).find("outward"), std::string::npos);

  // Two tets sharing one edge only: that edge is on four boundary faces.
  TetMesh bow;
  bow.nodes = {{0, 0, 0}, {0, 0, 1}, {1, 0, 0}, {0, 1, 0}, {-1, 0, 0}, {0, -1, 0}};
  bow.tets = {{0, 1, 2, 3}, {0, 1, 4, 5}};
  for (int t = 0; t < 2; ++t)
    if (tet_volume(bow, t) < 0) std::swap(bow.tets[t][2], bow.tets[t][3]);
  bow.boundary = boundary_faces(bow.tets, bow.num_nodes());
  EXPECT_NE(validate_tet_mesh(bow).find("not manifold"), std::string::npos);
}

// ---- TetGen ----

TEST(Tetrahedralize, FillsAnIcosphereExactlyKeepingItsPointsFirst) {
  const TriMesh s = make_icosphere(2, 1.0);
  const TetgenOptions opt;  // radius-edge 1.5, dihedral 12
  const TetMesh m = tetrahedralize(s.vertices, s.faces, opt, "sphere.obj");
  EXPECT_EQ(validate_tet_mesh(m), "");
  EXPECT_EQ(m.surface_points, s.num_vertices());
  ASSERT_GE(m.num_nodes(), s.num_vertices());
  for (int i = 0; i < s.num_vertices(); ++i) EXPECT_EQ(m.nodes[i], s.vertices[i]) << "node " << i;

  const double enclosed = signed_volume(s);
  const TetQuality q = tet_quality(m);
  EXPECT_NEAR(q.volume, enclosed, 1e-9 * enclosed);
  EXPECT_NEAR(boundary_volume(m), enclosed, 1e-9 * enclosed);
  EXPECT_GT(q.min_volume, 0);
  expect_radius_edge_bound(m, opt.max_radius_edge);
  // The dihedral bound TetGen only pursues (here it is met); the radius-edge bound it keeps.
  EXPECT_GE(q.min_dihedral_deg, 10);
  EXPECT_LE(q.max_dihedral_deg, 170);
  EXPECT_LE(q.max_radius_edge, opt.max_radius_edge + 1e-6);
  // The boundary refines the input triangles in place: every node on it lies on the input
  // sphere's polyhedron, so at most at the radius.
  for (const Face& f : m.boundary)
    for (int v : f) EXPECT_LE(m.nodes[v].norm(), 1 + 1e-12);
}

TEST(Tetrahedralize, SmallerMaxVolumeGivesMoreAndSmallerTets) {
  const TriMesh s = make_icosphere(2, 1.0);
  TetgenOptions opt;
  const TetMesh coarse = tetrahedralize(s.vertices, s.faces, opt, "sphere");
  opt.max_volume = 0.002;
  const TetMesh fine = tetrahedralize(s.vertices, s.faces, opt, "sphere");
  EXPECT_GT(fine.num_tets(), coarse.num_tets());
  EXPECT_GT(fine.num_tets(), signed_volume(s) / opt.max_volume);
  for (int t = 0; t < fine.num_tets(); ++t)
    ASSERT_LE(tet_volume(fine, t), opt.max_volume) << "tet " << t;
  expect_radius_edge_bound(fine, opt.max_radius_edge);
  EXPECT_NEAR(tet_quality(fine).volume, signed_volume(s), 1e-9 * signed_volume(s));
  for (int i = 0; i < s.num_vertices(); ++i) ASSERT_EQ(fine.nodes[i], s.vertices[i]);
}

TEST(Tetrahedralize, WithoutBoundarySplittingTheBoundaryIsTheInput) {
  const TriMesh s = make_icosphere(2, 1.0);
  TetgenOptions opt;
  opt.split_boundary = false;
  opt.max_volume = 0.005;
  const TetMesh m = tetrahedralize(s.vertices, s.faces, opt, "sphere");
  EXPECT_EQ(unoriented(m.boundary), unoriented(s.faces));
  // ... and oriented like it, as the input is outward.
  std::set<Face> in, out;
  auto rot = [](Face f) {
    std::rotate(f.begin(), std::min_element(f.begin(), f.end()), f.end());
    return f;
  };
  for (const Face& f : s.faces) in.insert(rot(f));
  for (const Face& f : m.boundary) out.insert(rot(f));
  EXPECT_EQ(in, out);
  EXPECT_GT(m.num_nodes(), s.num_vertices());  // interior points only
  EXPECT_NEAR(tet_quality(m).volume, signed_volume(s), 1e-9 * signed_volume(s));
}

TEST(Tetrahedralize, FillsANonConvexTorus) {
  const TriMesh s = torus(24, 12, 1.0, 0.35);
  TetgenOptions opt;
  opt.max_volume = 0.01;
  const TetMesh m = tetrahedralize(s.vertices, s.faces, opt, "torus");
  EXPECT_EQ(validate_tet_mesh(m), "");
  EXPECT_NEAR(tet_quality(m).volume, signed_volume(s), 1e-9 * signed_volume(s));
  expect_radius_edge_bound(m, opt.max_radius_edge);
  for (int i = 0; i < s.num_vertices(); ++i) ASSERT_EQ(m.nodes[i], s.vertices[i]);
  opt.split_boundary = false;
  const TetMesh kept = tetrahedralize(s.vertices, s.faces, opt, "torus");
  EXPECT_EQ(unoriented(kept.boundary), unoriented(s.faces));
}

TEST(Tetrahedralize, InwardSurfaceGivesTheSameSolid) {
  TriMesh s = make_icosphere(1, 2.0);
  flip_orientation(s);
  const TetMesh m = tetrahedralize(s.vertices, s.faces, {}, "inward");
  EXPECT_EQ(validate_tet_mesh(m), "");
  EXPECT_NEAR(tet_quality(m).volume, -signed_volume(s), 1e-9 * -signed_volume(s));
}

TEST(Tetrahedralize, RefusesSurfacesThatBoundNoSolid) {
  TriMesh open = make_icosphere(1);
  open.faces.pop_back();
  expect_input_error([&] { tetrahedralize(open.vertices, open.faces, {}, "open.obj"); },
                     {"open.obj", "not a closed manifold", "boundary edges"});

  // Two tetrahedra sharing one vertex: closed, but not a manifold there.
  TriMesh a = tetrahedron_surface(Vec3::Zero()), b = tetrahedron_surface(Vec3(1, 0, 0));
  TriMesh pinched = a;
  const int base = pinched.num_vertices() - 1;
  pinched.vertices.insert(pinched.vertices.end(), b.vertices.begin() + 1, b.vertices.end());
  for (Face f : b.faces) {
    for (int& v : f) v = v == 0 ? 1 : v + base;  // b's corner 0 is a's corner 1
    pinched.faces.push_back(f);
  }
  expect_input_error([&] { tetrahedralize(pinched.vertices, pinched.faces, {}, "pinched.obj"); },
                     {"pinched.obj", "not a closed manifold", "non-manifold vertices"});

  // Two overlapping tetrahedra.
  TriMesh crossing = a;
  for (const Vec3& v : tetrahedron_surface(Vec3(0.25, 0.25, 0.25)).vertices)
    crossing.vertices.push_back(v);
  for (Face f : a.faces) crossing.faces.push_back({f[0] + 4, f[1] + 4, f[2] + 4});
  expect_input_error([&] { tetrahedralize(crossing.vertices, crossing.faces, {}, "crossing.obj"); },
                     {"crossing.obj", "intersects itself"});

  TriMesh stray = make_icosphere(1);
  stray.vertices.emplace_back(0, 0, 0);
  expect_input_error([&] { tetrahedralize(stray.vertices, stray.faces, {}, "stray.obj"); },
                     {"stray.obj", "on no face"});

  TriMesh bad = make_icosphere(1);
  bad.faces[0][1] = 1000;
  expect_input_error([&] { tetrahedralize(bad.vertices, bad.faces, {}, "bad.obj"); }, {"bad.obj"});
  EXPECT_EQ(leftover_tetgen_folders(), 0);
}

TEST(Tetrahedralize, RefusesPointsTetGenWouldMerge) {
  // Split one face of an icosahedron around two points 1e-10 apart: TetGen merges them (its
  // tolerance is 1e-8 of the box), so one input point would not be a node of any tet.
  TriMesh s = make_icosphere(1);
  const Face f = s.faces[0];
  const Vec3 c = (s.vertices[f[0]] + s.vertices[f[1]] + s.vertices[f[2]]) / 3;
  const int a = s.num_vertices(), b = a + 1;
  s.vertices.push_back(c);
  s.vertices.push_back(c + 1e-10 * (s.vertices[f[0]] - c));
  s.faces[0] = {f[0], f[1], b};
  for (const Face& g :
       std::vector<Face>{{f[1], a, b}, {f[1], f[2], a}, {f[2], f[0], a}, {f[0], b, a}})
    s.faces.push_back(g);
  expect_input_error(
      [&] { tetrahedralize(s.vertices, s.faces, {}, "close.obj"); },
      {"close.obj", "input point " + std::to_string(a), "merged", "replaced by point"});
}

TEST(Tetrahedralize, RefusesOptionsTetGenCannotMeet) {
  const TriMesh s = make_icosphere(1);
  TetgenOptions opt;
  opt.max_radius_edge = 0.9;
  expect_input_error([&] { tetrahedralize(s.vertices, s.faces, opt, "s"); },
                     {"s", "max_radius_edge"});
  opt = {};
  opt.min_dihedral_deg = 75;
  expect_input_error([&] { tetrahedralize(s.vertices, s.faces, opt, "s"); },
                     {"s", "min_dihedral_deg"});
  opt = {};
  opt.timeout_s = 0;
  expect_input_error([&] { tetrahedralize(s.vertices, s.faces, opt, "s"); }, {"s", "timeout_s"});
}

TEST(Tetrahedralize, StopsTetGenAtTheTimeoutAndCleansUp) {
  const TriMesh s = make_icosphere(3);
  TetgenOptions opt;
  opt.max_volume = 1e-7;  // tens of millions of tets: minutes of work
  opt.timeout_s = 0.2;
  const auto start = std::chrono::steady_clock::now();
  expect_input_error([&] { tetrahedralize(s.vertices, s.faces, opt, "big.obj"); },
                     {"big.obj", "did not finish", "timeout_s"});
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 5);
  EXPECT_EQ(leftover_tetgen_folders(), 0);
}

TEST(Tetrahedralize, NamesThePackageWhenTetGenIsMissing) {
  const TriMesh s = make_icosphere(1);
  const char* old = std::getenv("PATH");
  const std::string saved = old ? old : "";
  medspring::test::TempDir empty("medspring-nopath");
  setenv("PATH", empty.path().c_str(), 1);
  expect_input_error([&] { tetrahedralize(s.vertices, s.faces, {}, "s.obj"); },
                     {"s.obj", "install the Debian package tetgen"});
  setenv("PATH", saved.c_str(), 1);
}

namespace {

// A stand-in `tetgen` (a shell script) first on PATH while the object lives.
class FakeTetgen {
 public:
  explicit FakeTetgen(const std::string& body) : m_dir("medspring-faketetgen") {
    const auto script = m_dir / "tetgen";
    std::ofstream(script) << "#!/bin/sh\n" << body << "\n";
    std::filesystem::permissions(script, std::filesystem::perms::owner_all);
    const char* old = std::getenv("PATH");
    m_saved = old ? old : "";
    setenv("PATH", m_dir.path().c_str(), 1);
  }
  ~FakeTetgen() { setenv("PATH", m_saved.c_str(), 1); }

 private:
  medspring::test::TempDir m_dir;
  std::string m_saved;
};

}  // namespace

TEST(Tetrahedralize, ReportsWhatWentWrongWithTetGen) {
  const TriMesh s = make_icosphere(0);
  auto run = [&] { tetrahedralize(s.vertices, s.faces, {}, "s.obj"); };
  // The input file is the last argument; TetGen writes <input without .smesh>.1.node/.ele.
  const std::string out = "for a; do in=$a; done; out=${in%.smesh}.1; ";
  {
    FakeTetgen fake("echo 'Delaunizing vertices...'; echo 'Error:  fake failure.'; exit 3");
    expect_input_error(run, {"s.obj", "TetGen failed", "exit status 3", "fake failure"});
  }
  {
    FakeTetgen fake("echo 'Constrained Delaunay...'; kill -ABRT $$");
    expect_input_error(run, {"s.obj", "TetGen failed", "signal 6", "Constrained Delaunay"});
  }
  {
    FakeTetgen fake("exit 0");
    expect_input_error(run, {"s.obj", "wrote no surface.1.node"});
  }
  {
    FakeTetgen fake(out + "echo '12 3 0 0' > $out.node; echo '0 1 2 x' >> $out.node");
    expect_input_error(run, {"s.obj", "surface.1.node is unreadable", "line 2"});
  }
  {
    // The first node moved: its points are not the input's.
    FakeTetgen fake(
        out + "echo '1 3 0 0' > $out.node; echo '0 5 5 5' >> $out.node; echo '0 4 0' > $out.ele");
    expect_input_error(run, {"s.obj", "12 input points"});
  }
  {
    FakeTetgen fake("exec /bin/sleep 30");
    TetgenOptions opt;
    opt.timeout_s = 0.1;
    expect_input_error([&] { tetrahedralize(s.vertices, s.faces, opt, "s.obj"); },
                       {"s.obj", "did not finish"});
  }
  EXPECT_EQ(leftover_tetgen_folders(), 0);
}

TEST(Tetrahedralize, LeavesNoTemporaryFiles) {
  const TriMesh s = make_icosphere(1);
  tetrahedralize(s.vertices, s.faces, {}, "s");
  EXPECT_EQ(leftover_tetgen_folders(), 0);
}

// ---- VTK ----

TEST(WriteTetVtk, WritesAnUnstructuredGridWithVectors) {
  medspring::test::TempDir dir("medspring-vtk");
  const TetMesh m = box_tet_mesh(Vec3::Zero(), Vec3(1, 2, 3), Vec3i(1, 2, 1));
  std::vector<Vec3> u(m.nodes.size());
  for (size_t i = 0; i < u.size(); ++i) u[i] = 0.125 * m.nodes[i];
  const std::string path = (dir / "mesh.vtk").string();
  write_tet_vtk(path, m, &u, "u");
  const std::string text = slurp(path);
  EXPECT_EQ(text.rfind("# vtk DataFile", 0), 0u);
  const std::string n = std::to_string(m.num_nodes()), t = std::to_string(m.num_tets());
  EXPECT_NE(text.find("DATASET UNSTRUCTURED_GRID\n"), std::string::npos);
  EXPECT_NE(text.find("POINTS " + n + " double\n"), std::string::npos);
  EXPECT_NE(text.find("CELLS " + t + " " + std::to_string(5 * m.num_tets()) + "\n"),
            std::string::npos);
  EXPECT_NE(text.find("CELL_TYPES " + t + "\n"), std::string::npos);
  EXPECT_NE(text.find("POINT_DATA " + n + "\nVECTORS u double\n"), std::string::npos);
  // One cell type line per tet, all VTK_TETRA.
  std::istringstream types(text.substr(text.find("CELL_TYPES")));
  std::string line;
  std::getline(types, line);
  int tetra = 0;
  while (std::getline(types, line) && line != "POINT_DATA " + n) tetra += line == "10" ? 1 : 1000;
  EXPECT_EQ(tetra, m.num_tets());
  // Nothing else is left in the folder (no temporary).
  int files = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir.path())) ++files;
  EXPECT_EQ(files, 1);

  write_tet_vtk((dir / "plain.vtk").string(), m);
  EXPECT_EQ(slurp(dir / "plain.vtk").find("POINT_DATA"), std::string::npos);
}

TEST(WriteTetVtk, NamesThePathItCannotWrite) {
  medspring::test::TempDir dir("medspring-vtk");
  const TetMesh m = box_tet_mesh(Vec3::Zero(), Vec3::Ones(), Vec3i(1, 1, 1));
  const std::string path = (dir / "missing" / "mesh.vtk").string();
  expect_input_error([&] { write_tet_vtk(path, m); }, {path});
  std::vector<Vec3> short_vectors(3);
  expect_input_error([&] { write_tet_vtk((dir / "m.vtk").string(), m, &short_vectors); },
                     {"m.vtk", "3 node vectors for 8 nodes"});
}
