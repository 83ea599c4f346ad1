// Tests of mesh/halfedge_mesh.hpp (local edits) and mesh/remesh.hpp (isotropic remeshing).

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <random>
#include <set>
#include <vector>

#include "medspring/core/error.hpp"
#include "medspring/mesh/halfedge_mesh.hpp"
#include "medspring/mesh/icosphere.hpp"
#include "medspring/mesh/quality.hpp"
#include "medspring/mesh/remesh.hpp"
#include "medspring/mesh/self_intersection.hpp"
#include "medspring/mesh/topology.hpp"
#include "medspring/mesh/tri_mesh.hpp"

using namespace medspring;

namespace {

TriMesh tetrahedron() {
  TriMesh m;
  m.vertices = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0), Vec3(0, 0, 1)};
  m.faces = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  return m;
}

TriMesh ellipsoid(int subdivisions, double sx) {
  TriMesh m = make_icosphere(subdivisions, 1.0);
  Mat3 A = Mat3::Identity();
  A(0, 0) = sx;
  transform(m, A, Vec3::Zero());
  return m;
}

// Closed, manifold, oriented, genus 0 and index-clean; `what` labels failures.
void expect_sphere_topology(const TriMesh& m, const std::string& what) {
  EXPECT_EQ(validate_indices(m), "") << what;
  const TopologyReport r = check_topology(m);
  EXPECT_TRUE(r.closed) << what << ": " << r.problems();
  EXPECT_TRUE(r.manifold) << what << ": " << r.problems();
  EXPECT_TRUE(r.oriented) << what << ": " << r.problems();
  EXPECT_EQ(r.genus, 0) << what;
  EXPECT_EQ(r.components, 1) << what;
  EXPECT_EQ(r.isolated_vertices, 0) << what;
  EXPECT_EQ(r.euler_characteristic, 2) << what;
}

int random_alive_edge(const HalfEdgeMesh& m, std::mt19937& rng) {
  for (;;) {
    const int e = static_cast<int>(rng() % static_cast<std::uint32_t>(m.num_edge_slots()));
    if (m.edge_alive(e)) return e;
  }
}

// The half-edge structure agrees with itself: every live half-edge's face is a 3-cycle, twins
// run opposite ways, and outgoing half-edges really leave their vertex.
void expect_halfedge_consistent(const HalfEdgeMesh& m) {
  for (int e = 0; e < m.num_edge_slots(); ++e) {
    if (!m.edge_alive(e)) continue;
    for (int h : {2 * e, 2 * e + 1}) {
      ASSERT_EQ(m.next(m.next(m.next(h))), h) << "face of half-edge " << h << " is not a triangle";
      ASSERT_EQ(m.from(m.next(h)), m.to(h));
      ASSERT_EQ(m.face(m.next(h)), m.face(h));
      ASSERT_EQ(m.from(m.twin(h)), m.to(h));
      ASSERT_NE(m.face(h), m.face(m.twin(h)));
      ASSERT_TRUE(m.vertex_alive(m.to(h)));
      ASSERT_NE(m.to(h), m.from(h));
    }
  }
  for (int v = 0; v < m.num_vertex_slots(); ++v)
    if (m.vertex_alive(v)) {
      ASSERT_EQ(m.from(m.out(v)), v);
    }
}

}  // namespace

// --- HalfEdgeMesh --------------------------------------------------------------------------

TEST(HalfEdgeMesh, RoundTripsAnIcosphere) {
  const TriMesh s = make_icosphere(2, 1.5, Vec3(1, 2, 3));
  const HalfEdgeMesh m(s);
  EXPECT_EQ(m.num_vertex_slots(), s.num_vertices());
  EXPECT_EQ(m.num_edge_slots(), 30 * 16);
  expect_halfedge_consistent(m);
  std::vector<int> map;
  const TriMesh back = m.to_mesh(&map);
  EXPECT_EQ(back.vertices, s.vertices);
  ASSERT_EQ(map.size(), s.vertices.size());
  for (size_t i = 0; i < map.size(); ++i) EXPECT_EQ(map[i], static_cast<int>(i));
  // Same faces, each possibly starting at another corner.
  ASSERT_EQ(back.num_faces(), s.num_faces());
  std::set<std::array<int, 3>> a, b;
  auto canon = [](Face f) {
    std::rotate(f.begin(), std::min_element(f.begin(), f.end()), f.end());
    return f;
  };
  for (const Face& f : s.faces) a.insert(canon(f));
  for (const Face& f : back.faces) b.insert(canon(f));
  EXPECT_EQ(a, b);
}

TEST(HalfEdgeMesh, ValenceOneRingAndNormals) {
  const TriMesh s = make_icosphere(2, 1.0);
  const HalfEdgeMesh m(s);
  const MeshTopology topo = build_topology(s);
  std::vector<int> ring;
  for (int v = 0; v < s.num_vertices(); ++v) {
    EXPECT_EQ(m.valence(v), static_cast<int>(topo.one_ring[v].size()));
    m.one_ring(v, ring);
    ASSERT_EQ(ring.size(), topo.one_ring[v].size());
    // Counter-clockwise around the outward normal (the position, for a sphere at the origin).
    const Vec3& p = s.vertices[v];
    for (size_t i = 0; i < ring.size(); ++i) {
      const Vec3 a = s.vertices[ring[i]] - p, b = s.vertices[ring[(i + 1) % ring.size()]] - p;
      EXPECT_GT(a.cross(b).dot(p), 0) << "vertex " << v;
      EXPECT_GE(m.find_halfedge(v, ring[i]), 0);
    }
    EXPECT_GT(m.vertex_normal(v).dot(p), 0.99);
    EXPECT_NEAR(m.vertex_normal(v).norm(), 1.0, 1e-12);
    EXPECT_GT(m.face_normal_of(m.out(v)).dot(p), 0.9);
  }
  EXPECT_EQ(m.find_halfedge(0, 3), -1) << "vertices 0 and 3 of the icosahedron are antipodal";
}

TEST(HalfEdgeMesh, OpenMeshThrowsInputError) {
  TriMesh open = make_icosphere(1);
  open.faces.pop_back();
  EXPECT_THROW(HalfEdgeMesh{open}, InputError);
  TriMesh open_tet = tetrahedron();
  open_tet.faces.erase(open_tet.faces.begin());
  try {
    HalfEdgeMesh m(open_tet);
    FAIL() << "an open mesh must be refused";
  } catch (const InputError& e) {
    EXPECT_EQ(e.input(), "mesh");
  }
}

TEST(HalfEdgeMesh, MisorientedOrNonManifoldMeshThrowsInputError) {
  TriMesh flipped = make_icosphere(1);
  std::swap(flipped.faces[5][1], flipped.faces[5][2]);
  EXPECT_THROW(HalfEdgeMesh{flipped}, InputError);

  TriMesh fin = tetrahedron();
  fin.vertices.emplace_back(0.5, -1, -1);
  fin.faces.push_back({1, 0, 4});
  EXPECT_THROW(HalfEdgeMesh{fin}, InputError);
}

TEST(HalfEdgeMesh, SplitAddsAVertexAtTheMidpoint) {
  const TriMesh s = make_icosphere(1);
  HalfEdgeMesh m(s);
  const int e = 7;
  const Vec3 mid = 0.5 * (m.position(m.to(2 * e)) + m.position(m.to(2 * e + 1)));
  const int a = m.to(2 * e + 1), b = m.to(2 * e);
  const int v = m.split(e);
  EXPECT_EQ(v, s.num_vertices());
  EXPECT_TRUE(m.position(v).isApprox(mid, 1e-15));
  EXPECT_EQ(m.valence(v), 4);
  EXPECT_GE(m.find_halfedge(a, v), 0);
  EXPECT_GE(m.find_halfedge(v, b), 0);
  EXPECT_EQ(m.find_halfedge(a, b), -1);
  expect_halfedge_consistent(m);
  const TriMesh t = m.to_mesh();
  EXPECT_EQ(t.num_vertices(), s.num_vertices() + 1);
  EXPECT_EQ(t.num_faces(), s.num_faces() + 2);
  expect_sphere_topology(t, "after one split");
  EXPECT_TRUE(check_topology(t).outward);
  EXPECT_NEAR(signed_volume(t), signed_volume(s), 1e-12) << "a midpoint split keeps the shape";

  const int w = m.split(3, Vec3(0.1, 0.2, 0.3));
  EXPECT_EQ(m.position(w), Vec3(0.1, 0.2, 0.3));
}

TEST(HalfEdgeMesh, CollapseRemovesAVertex) {
  const TriMesh s = make_icosphere(2);
  HalfEdgeMesh m(s);
  const int h = 2 * 40;
  ASSERT_TRUE(m.can_collapse(h));
  const int a = m.from(h), b = m.to(h);
  const Vec3 p = 0.5 * (m.position(a) + m.position(b));
  const int va = m.valence(a), vb = m.valence(b);
  m.collapse(h, p);
  EXPECT_FALSE(m.vertex_alive(a));
  EXPECT_TRUE(m.vertex_alive(b));
  EXPECT_EQ(m.position(b), p);
  EXPECT_EQ(m.valence(b), va + vb - 4);
  expect_halfedge_consistent(m);
  std::vector<int> map;
  const TriMesh t = m.to_mesh(&map);
  EXPECT_EQ(t.num_vertices(), s.num_vertices() - 1);
  EXPECT_EQ(t.num_faces(), s.num_faces() - 2);
  EXPECT_EQ(std::count(map.begin(), map.end(), a), 0);
  EXPECT_EQ(std::count(map.begin(), map.end(), b), 1);
  expect_sphere_topology(t, "after one collapse");
  EXPECT_TRUE(check_topology(t).outward);
}

TEST(HalfEdgeMesh, FlipReplacesTheDiagonal) {
  const TriMesh s = make_icosphere(2);
  HalfEdgeMesh m(s);
  const int e = 11;
  ASSERT_TRUE(m.can_flip(e));
  const int h = 2 * e;
  const int a = m.from(h), b = m.to(h), c = m.to(m.next(h)), d = m.to(m.next(m.twin(h)));
  const int va = m.valence(a), vb = m.valence(b), vc = m.valence(c), vd = m.valence(d);
  m.flip(e);
  EXPECT_EQ(m.find_halfedge(a, b), -1);
  EXPECT_GE(m.find_halfedge(c, d), 0);
  EXPECT_GE(m.find_halfedge(d, c), 0);
  EXPECT_EQ(m.valence(a), va - 1);
  EXPECT_EQ(m.valence(b), vb - 1);
  EXPECT_EQ(m.valence(c), vc + 1);
  EXPECT_EQ(m.valence(d), vd + 1);
  expect_halfedge_consistent(m);
  const TriMesh t = m.to_mesh();
  EXPECT_EQ(t.num_vertices(), s.num_vertices());
  EXPECT_EQ(t.num_faces(), s.num_faces());
  expect_sphere_topology(t, "after one flip");
  EXPECT_TRUE(check_topology(t).outward);
}

TEST(HalfEdgeMesh, TetrahedronRefusesCollapseAndFlip) {
  const HalfEdgeMesh m(tetrahedron());
  for (int e = 0; e < m.num_edge_slots(); ++e) {
    EXPECT_FALSE(m.can_flip(e)) << "edge " << e;
    EXPECT_FALSE(m.can_collapse(2 * e)) << "edge " << e;
    EXPECT_FALSE(m.can_collapse(2 * e + 1)) << "edge " << e;
  }
}

TEST(HalfEdgeMesh, RandomEditsKeepASphereTopology) {
  for (std::uint32_t seed : {1u, 2u, 3u, 12345u}) {
    std::mt19937 rng(seed);
    const TriMesh s = make_icosphere(2, 1.0);
    HalfEdgeMesh m(s);
    int splits = 0, collapses = 0, flips = 0;
    for (int step = 0; step < 3000; ++step) {
      const int op = static_cast<int>(rng() % 3);
      const int e = random_alive_edge(m, rng);
      if (op == 0) {
        m.split(e);
        ++splits;
      } else if (op == 1) {
        const int h = 2 * e + static_cast<int>(rng() % 2);
        if (m.can_collapse(h)) {
          m.collapse(h, 0.5 * (m.position(m.from(h)) + m.position(m.to(h))));
          ++collapses;
        }
      } else if (m.can_flip(e)) {
        m.flip(e);
        ++flips;
      }
      if (step % 250 == 249) {
        expect_halfedge_consistent(m);
        const TriMesh t = m.to_mesh();
        expect_sphere_topology(t, "seed " + std::to_string(seed) + " step " + std::to_string(step));
        ASSERT_EQ(t.num_vertices(), s.num_vertices() + splits - collapses);
        ASSERT_EQ(t.num_faces(), s.num_faces() + 2 * (splits - collapses));
        if (HasFailure()) return;
      }
    }
    EXPECT_GT(splits, 100) << "seed " << seed;
    EXPECT_GT(collapses, 100) << "seed " << seed;
    EXPECT_GT(flips, 100) << "seed " << seed;

    // The half-edge view and a fresh topology of the result agree vertex by vertex.
    std::vector<int> map;
    const TriMesh t = m.to_mesh(&map);
    const MeshTopology topo = build_topology(t);
    std::vector<int> ring;
    for (int v = 0; v < t.num_vertices(); ++v) {
      ASSERT_TRUE(topo.ring_ordered[v]);
      m.one_ring(map[v], ring);
      ASSERT_EQ(ring.size(), topo.one_ring[v].size()) << "vertex " << v;
      std::vector<int> mapped;
      for (int u : topo.one_ring[v]) mapped.push_back(map[u]);
      // Same cyclic order: rotate so both start at the same neighbour.
      const auto it = std::find(mapped.begin(), mapped.end(), ring[0]);
      ASSERT_NE(it, mapped.end());
      std::rotate(mapped.begin(), it, mapped.end());
      EXPECT_EQ(mapped, ring) << "vertex " << v;
    }
  }
}

TEST(HalfEdgeMesh, RandomCollapsesDownToAFewVertices) {
  std::mt19937 rng(7);
  HalfEdgeMesh m(make_icosphere(1));
  int collapses = 0;
  for (int step = 0; step < 5000; ++step) {
    const int e = random_alive_edge(m, rng);
    const int h = 2 * e + static_cast<int>(rng() % 2);
    if (m.can_collapse(h)) {
      m.collapse(h, m.position(m.to(h)));
      ++collapses;
    }
  }
  const TriMesh t = m.to_mesh();
  EXPECT_GT(collapses, 30);
  expect_sphere_topology(t, "after many collapses");
  EXPECT_GE(t.num_vertices(), 4);
}

// --- remesh_isotropic ------------------------------------------------------------------------

TEST(RemeshIsotropic, EvensOutAStretchedIcosphere) {
  TriMesh m = ellipsoid(3, 3.0);
  const double volume_before = signed_volume(m);
  const MeshQuality before = measure_quality(m);
  const double L = 0.2;
  RemeshOptions opt;
  opt.target_edge = L;
  const RemeshStats stats = remesh_isotropic(m, opt);

  EXPECT_GT(stats.splits, 0);
  EXPECT_GT(stats.collapses, 0);
  EXPECT_GT(stats.flips, 0);

  const MeshQuality q = measure_quality(m);
  EXPECT_LT(q.edge_cv, before.edge_cv) << "the stretched input is uneven";
  EXPECT_LE(q.edge_cv, 0.25);
  EXPECT_GE(q.valence6_fraction, 0.7);
  EXPECT_NEAR(q.edge_mean, L, 0.25 * L);

  const TopologyReport r = check_topology(m);
  EXPECT_TRUE(r.closed) << r.problems();
  EXPECT_TRUE(r.manifold) << r.problems();
  EXPECT_TRUE(r.oriented) << r.problems();
  EXPECT_TRUE(r.outward) << r.problems();
  EXPECT_EQ(r.genus, 0);
  EXPECT_EQ(validate_indices(m), "");
  EXPECT_NEAR(signed_volume(m) / volume_before, 1.0, 0.03);
  EXPECT_EQ(count_self_intersections(m), 0);
}

TEST(RemeshIsotropic, CoarseningCollapsesAndRefiningSplits) {
  {
    TriMesh m = make_icosphere(4, 1.0);  // mean edge about 0.066
    const int before = m.num_vertices();
    RemeshOptions opt;
    opt.target_edge = 0.2;
    const RemeshStats stats = remesh_isotropic(m, opt);
    EXPECT_GT(stats.collapses, 0);
    EXPECT_LT(m.num_vertices(), before);
    EXPECT_EQ(m.num_vertices(), before + stats.splits - stats.collapses);
    expect_sphere_topology(m, "coarsened sphere");
    EXPECT_TRUE(check_topology(m).outward);
    EXPECT_GT(measure_quality(m).edge_mean, 0.13);
  }
  {
    TriMesh m = make_icosphere(2, 1.0);  // mean edge about 0.30
    const int before = m.num_vertices();
    RemeshOptions opt;
    opt.target_edge = 0.15;
    const RemeshStats stats = remesh_isotropic(m, opt);
    EXPECT_GT(stats.splits, 0);
    EXPECT_GT(m.num_vertices(), before);
    EXPECT_EQ(m.num_vertices(), before + stats.splits - stats.collapses);
    expect_sphere_topology(m, "refined sphere");
    EXPECT_TRUE(check_topology(m).outward);
    EXPECT_NEAR(measure_quality(m).edge_mean, 0.15, 0.25 * 0.15);
  }
}

// Refining by a larger factor (input edges about 3.7 L) must also finish. Run in a child process
// with a time and memory limit, so that a remesher that never stops fails this test instead of
// hanging the suite or exhausting the machine's memory.
TEST(RemeshIsotropic, StrongRefinementTerminates) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
#ifndef __SANITIZE_ADDRESS__  // AddressSanitizer reserves terabytes of address space for its shadow
        rlimit limit{};
        limit.rlim_cur = limit.rlim_max = rlim_t{1} << 30;  // 1 GiB of address space
        setrlimit(RLIMIT_AS, &limit);
#endif
        alarm(30);
        TriMesh m = make_icosphere(1, 1.0);  // mean edge about 0.55
        RemeshOptions opt;
        opt.target_edge = 0.15;
        opt.rounds = 1;
        const RemeshStats stats = remesh_isotropic(m, opt);
        const TopologyReport r = check_topology(m);
        const double mean = measure_quality(m).edge_mean;
        // A sphere of radius 1 at edge 0.15 needs about 1000 vertices; allow ten times that.
        const bool ok = stats.splits > 0 && r.closed && r.manifold && r.oriented && r.genus == 0 &&
                        m.num_vertices() < 10000 && std::abs(mean - 0.15) < 0.25 * 0.15;
        std::exit(ok ? 0 : 1);
      },
      ::testing::ExitedWithCode(0), "")
      << "remesh_isotropic(icosphere(1), target_edge 0.15) did not finish within 30 s and 1 GiB, "
         "or gave a bad mesh";
}

TEST(RemeshIsotropic, ProjectionKeepsVerticesOnTheReference) {
  TriMesh m = make_icosphere(2, 2.0);
  RemeshOptions opt;
  opt.target_edge = 0.25;
  opt.project = [](const Vec3& p) { return Vec3(2.0 * p.normalized()); };
  remesh_isotropic(m, opt);
  for (const Vec3& p : m.vertices) EXPECT_NEAR(p.norm(), 2.0, 1e-12);
  expect_sphere_topology(m, "projected remesh");
  EXPECT_TRUE(check_topology(m).outward);
  EXPECT_EQ(count_self_intersections(m), 0);
}

TEST(RemeshIsotropic, OpenMeshThrowsInputError) {
  TriMesh open = make_icosphere(2);
  open.faces.erase(open.faces.begin() + 3);
  RemeshOptions opt;
  opt.target_edge = 0.3;
  EXPECT_THROW(remesh_isotropic(open, opt), InputError);
}

TEST(RemeshIsotropic, IsDeterministic) {
  TriMesh a = ellipsoid(3, 2.0), b = ellipsoid(3, 2.0);
  RemeshOptions opt;
  opt.target_edge = 0.15;
  const RemeshStats sa = remesh_isotropic(a, opt);
  const RemeshStats sb = remesh_isotropic(b, opt);
  EXPECT_EQ(sa.splits, sb.splits);
  EXPECT_EQ(sa.collapses, sb.collapses);
  EXPECT_EQ(sa.flips, sb.flips);
  EXPECT_EQ(a.faces, b.faces);
  EXPECT_EQ(a.vertices, b.vertices);
}

// --- relax_tangential ------------------------------------------------------------------------

TEST(RelaxTangential, KeepsVolumeAndTopology) {
  for (const TriMesh& input : {make_icosphere(3, 1.0), ellipsoid(3, 3.0)}) {
    TriMesh m = input;
    const double before = signed_volume(m);
    relax_tangential(m, 0.5);
    EXPECT_EQ(m.num_vertices(), input.num_vertices());
    EXPECT_EQ(m.faces, input.faces) << "relaxation moves vertices only";
    EXPECT_NEAR(signed_volume(m) / before, 1.0, 0.01);
    expect_sphere_topology(m, "relaxed");
    EXPECT_TRUE(check_topology(m).outward);
  }
}

TEST(RelaxTangential, EvensOutAJitteredSphere) {
  TriMesh m = make_icosphere(3, 1.0);
  std::mt19937 rng(99);
  // Move each vertex a little along the sphere (tangentially), then back onto it.
  for (Vec3& p : m.vertices) {
    const Vec3 n = p.normalized();
    Vec3 r(static_cast<double>(rng() % 2001) / 1000.0 - 1.0,
           static_cast<double>(rng() % 2001) / 1000.0 - 1.0,
           static_cast<double>(rng() % 2001) / 1000.0 - 1.0);
    r -= n.dot(r) * n;
    p = (p + 0.03 * r).normalized();
  }
  const double cv_before = measure_quality(m).edge_cv;
  const double vol_before = signed_volume(m);
  for (int i = 0; i < 3; ++i) relax_tangential(m, 0.5);
  EXPECT_LT(measure_quality(m).edge_cv, cv_before);
  EXPECT_NEAR(signed_volume(m) / vol_before, 1.0, 0.01);
}

TEST(RelaxTangential, ZeroWeightChangesNothing) {
  const TriMesh s = make_icosphere(2, 1.0);
  TriMesh m = s;
  relax_tangential(m, 0.0);
  ASSERT_EQ(m.num_vertices(), s.num_vertices());
  for (int v = 0; v < s.num_vertices(); ++v)
    EXPECT_TRUE(m.vertices[v].isApprox(s.vertices[v], 1e-15));
}
