// Tests of mesh/topology.hpp and the index checks of mesh/tri_mesh.hpp.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include "medspring/mesh/icosphere.hpp"
#include "medspring/mesh/topology.hpp"
#include "medspring/mesh/tri_mesh.hpp"
#include "mesh/merge.hpp"

using namespace medspring;
using medspring::test::merge;

namespace {

// Unit right tetrahedron, faces counter-clockwise seen from outside.
TriMesh tetrahedron(const Vec3& offset = Vec3::Zero()) {
  TriMesh m;
  m.vertices = {Vec3(0, 0, 0) + offset, Vec3(1, 0, 0) + offset, Vec3(0, 1, 0) + offset,
                Vec3(0, 0, 1) + offset};
  m.faces = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  return m;
}

// Unit cube as 12 outward triangles; vertex i is (i & 1, (i >> 1) & 1, (i >> 2) & 1).
TriMesh cube() {
  TriMesh m;
  for (int i = 0; i < 8; ++i) m.vertices.emplace_back(i & 1, (i >> 1) & 1, (i >> 2) & 1);
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    m.faces.push_back({q[0], q[1], q[2]});
    m.faces.push_back({q[0], q[2], q[3]});
  }
  return m;
}

// Torus of radii R (tube centre) and r (tube) as an n x m grid of quads, each split in two.
TriMesh torus(int n, int m, double R, double r) {
  TriMesh t;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) {
      const double u = 2 * M_PI * i / n, v = 2 * M_PI * j / m;
      t.vertices.emplace_back((R + r * std::cos(v)) * std::cos(u),
                              (R + r * std::cos(v)) * std::sin(u), r * std::sin(v));
    }
  auto id = [&](int i, int j) { return ((i % n + n) % n) * m + (j % m + m) % m; };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) {
      const int a = id(i, j), b = id(i + 1, j), c = id(i + 1, j + 1), d = id(i, j + 1);
      t.faces.push_back({a, b, c});
      t.faces.push_back({a, c, d});
    }
  return t;
}

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

void expect_closed_sphere_like(const TriMesh& m, int v, int e, int f) {
  const TopologyReport r = check_topology(m);
  EXPECT_EQ(r.vertices, v);
  EXPECT_EQ(r.edges, e);
  EXPECT_EQ(r.faces, f);
  EXPECT_TRUE(r.closed);
  EXPECT_TRUE(r.manifold);
  EXPECT_TRUE(r.oriented);
  EXPECT_TRUE(r.outward);
  EXPECT_EQ(r.genus, 0);
  EXPECT_EQ(r.euler_characteristic, 2);
  EXPECT_EQ(r.components, 1);
  EXPECT_EQ(r.boundary_edges, 0);
  EXPECT_EQ(r.nonmanifold_edges, 0);
  EXPECT_EQ(r.nonmanifold_vertices, 0);
  EXPECT_EQ(r.misoriented_edges, 0);
  EXPECT_EQ(r.isolated_vertices, 0);
  EXPECT_EQ(r.problems(), "");
}

}  // namespace

TEST(Topology, ClosedTetrahedron) {
  expect_closed_sphere_like(tetrahedron(), 4, 6, 4);
}

TEST(Topology, ClosedCube) {
  const TriMesh c = cube();
  EXPECT_NEAR(signed_volume(c), 1.0, 1e-12);
  expect_closed_sphere_like(c, 8, 18, 12);
}

TEST(Topology, RemovingOneFaceOpensTheMesh) {
  for (TriMesh m : {tetrahedron(), cube()}) {
    m.faces.erase(m.faces.begin() + 1);
    const TopologyReport r = check_topology(m);
    EXPECT_EQ(r.boundary_edges, 3);
    EXPECT_FALSE(r.closed);
    EXPECT_FALSE(r.outward) << "an open mesh is never reported outward";
    EXPECT_EQ(r.genus, -1) << "genus is only defined for closed oriented manifolds";
    EXPECT_TRUE(r.manifold) << "a disc with a hole is still a manifold with boundary";
    EXPECT_TRUE(r.oriented);
    EXPECT_TRUE(contains(r.problems(), "boundary")) << r.problems();
  }
}

TEST(Topology, FlippingOneFaceBreaksOrientation) {
  for (TriMesh m : {tetrahedron(), cube()}) {
    std::swap(m.faces[0][1], m.faces[0][2]);
    const TopologyReport r = check_topology(m);
    EXPECT_GT(r.misoriented_edges, 0);
    EXPECT_EQ(r.misoriented_edges, 3)
        << "each edge of the flipped face disagrees with its neighbour";
    EXPECT_FALSE(r.oriented);
    EXPECT_TRUE(r.closed);
    EXPECT_FALSE(r.outward);
    EXPECT_EQ(r.genus, -1);
    EXPECT_TRUE(contains(r.problems(), "orientation")) << r.problems();
  }
}

TEST(Topology, InwardMeshIsReported) {
  for (TriMesh m : {tetrahedron(), cube(), make_icosphere(2)}) {
    flip_orientation(m);
    EXPECT_LT(signed_volume(m), 0);
    const TopologyReport r = check_topology(m);
    EXPECT_TRUE(r.closed);
    EXPECT_TRUE(r.manifold);
    EXPECT_TRUE(r.oriented);
    EXPECT_FALSE(r.outward);
    EXPECT_EQ(r.genus, 0);
    EXPECT_TRUE(contains(r.problems(), "inward")) << r.problems();
  }
}

TEST(Topology, ThreeFacesOnOneEdgeIsNonManifold) {
  TriMesh m;
  m.vertices = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0.5, 1, 0), Vec3(0.5, -1, 0.2), Vec3(0.5, 0, 1)};
  m.faces = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}};
  const TopologyReport r = check_topology(m);
  EXPECT_EQ(r.nonmanifold_edges, 1);
  EXPECT_FALSE(r.manifold);
  EXPECT_EQ(r.genus, -1);
  EXPECT_TRUE(contains(r.problems(), "3 or more faces")) << r.problems();

  const MeshTopology topo = build_topology(m);
  ASSERT_EQ(topo.nonmanifold_edges.size(), 1u);
  const auto edge = topo.edges[topo.nonmanifold_edges[0]];
  EXPECT_EQ(edge[0], 0);
  EXPECT_EQ(edge[1], 1);
}

TEST(Topology, ClosedTetrahedronWithAFinOnOneEdge) {
  TriMesh m = tetrahedron();
  m.vertices.emplace_back(0.5, -1, -1);
  m.faces.push_back({0, 1, 4});  // edge 0-1 now has three faces
  const TopologyReport r = check_topology(m);
  EXPECT_EQ(r.nonmanifold_edges, 1);
  EXPECT_FALSE(r.manifold);
  EXPECT_EQ(r.boundary_edges, 2);
}

TEST(Topology, TwoDisjointTetrahedraAreTwoComponents) {
  const TriMesh m = merge(tetrahedron(), tetrahedron(Vec3(5, 0, 0)));
  const TopologyReport r = check_topology(m);
  EXPECT_EQ(r.components, 2);
  EXPECT_EQ(r.genus, 0);
  EXPECT_EQ(r.euler_characteristic, 4);
  EXPECT_TRUE(r.closed);
  EXPECT_TRUE(r.manifold);
  EXPECT_TRUE(r.oriented);
  EXPECT_TRUE(r.outward);
}

TEST(Topology, TorusHasGenusOne) {
  for (auto [n, m] : {std::pair{12, 8}, std::pair{5, 3}, std::pair{30, 17}}) {
    const TriMesh t = torus(n, m, 3.0, 1.0);
    const TopologyReport r = check_topology(t);
    EXPECT_EQ(r.vertices, n * m);
    EXPECT_EQ(r.faces, 2 * n * m);
    EXPECT_EQ(r.edges, 3 * n * m);
    EXPECT_TRUE(r.closed) << n << "x" << m;
    EXPECT_TRUE(r.manifold) << n << "x" << m;
    EXPECT_TRUE(r.oriented) << n << "x" << m;
    EXPECT_TRUE(r.outward) << n << "x" << m;
    EXPECT_EQ(r.euler_characteristic, 0) << n << "x" << m;
    EXPECT_EQ(r.components, 1);
    EXPECT_EQ(r.genus, 1) << n << "x" << m;
  }
  // The fine torus encloses nearly 2 pi^2 R r^2.
  const double exact = 2 * M_PI * M_PI * 3.0 * 1.0;
  EXPECT_NEAR(signed_volume(torus(60, 40, 3.0, 1.0)) / exact, 1.0, 0.01);
}

TEST(Topology, TwoToriAndASphereComponentsAndGenus) {
  TriMesh t2 = torus(10, 6, 3.0, 1.0);
  transform(t2, Mat3::Identity(), Vec3(20, 0, 0));
  const TriMesh m =
      merge(merge(torus(10, 6, 3.0, 1.0), t2), make_icosphere(1, 1.0, Vec3(0, 0, 30)));
  const TopologyReport r = check_topology(m);
  EXPECT_EQ(r.components, 3);
  EXPECT_EQ(r.euler_characteristic, 2);  // 0 + 0 + 2
  EXPECT_EQ(r.genus, 2);                 // (2 * 3 - 2) / 2
}

TEST(Topology, IsolatedVertexIsCountedButNotInEuler) {
  TriMesh m = tetrahedron();
  m.vertices.emplace_back(9, 9, 9);
  const TopologyReport r = check_topology(m);
  EXPECT_EQ(r.isolated_vertices, 1);
  EXPECT_EQ(r.euler_characteristic, 2);
  EXPECT_EQ(r.components, 1);
  EXPECT_EQ(r.genus, 0);
}

TEST(Topology, EmptyMeshIsNotClosed) {
  const TopologyReport r = check_topology(TriMesh{});
  EXPECT_FALSE(r.closed);
  EXPECT_FALSE(r.outward);
  EXPECT_TRUE(contains(r.problems(), "no faces")) << r.problems();
}

TEST(Topology, BuildTopologyEdgesAndFaces) {
  const TriMesh m = cube();
  const MeshTopology topo = build_topology(m);
  ASSERT_EQ(topo.edges.size(), 18u);
  ASSERT_EQ(topo.edge_faces.size(), 18u);
  EXPECT_TRUE(topo.nonmanifold_edges.empty());
  std::set<std::pair<int, int>> seen;
  for (size_t e = 0; e < topo.edges.size(); ++e) {
    const auto [a, b] = topo.edges[e];
    EXPECT_LT(a, b);
    EXPECT_TRUE(seen.insert({a, b}).second) << "edge listed twice";
    for (int f : topo.edge_faces[e]) {
      ASSERT_GE(f, 0);
      const Face& t = m.faces[f];
      EXPECT_TRUE(std::count(t.begin(), t.end(), a) == 1 && std::count(t.begin(), t.end(), b) == 1);
    }
    EXPECT_NE(topo.edge_faces[e][0], topo.edge_faces[e][1]);
  }
  size_t incidences = 0;
  for (const auto& vf : topo.vertex_faces) incidences += vf.size();
  EXPECT_EQ(incidences, 3u * m.faces.size());
}

TEST(Topology, OneRingIsCounterClockwiseAroundOutwardNormal) {
  const TriMesh m =
      make_icosphere(2, 1.0);  // centred at the origin: the outward normal is the position
  const MeshTopology topo = build_topology(m);
  std::vector<std::set<int>> neighbours(m.num_vertices());
  for (const auto& e : topo.edges) {
    neighbours[e[0]].insert(e[1]);
    neighbours[e[1]].insert(e[0]);
  }
  for (int v = 0; v < m.num_vertices(); ++v) {
    ASSERT_TRUE(topo.ring_ordered[v]) << v;
    const auto& ring = topo.one_ring[v];
    EXPECT_EQ(std::set<int>(ring.begin(), ring.end()), neighbours[v])
        << "ring of " << v << " is its neighbours";
    EXPECT_EQ(ring.size(), topo.vertex_faces[v].size());
    const Vec3& p = m.vertices[v];
    for (size_t i = 0; i < ring.size(); ++i) {
      const Vec3 a = m.vertices[ring[i]] - p, b = m.vertices[ring[(i + 1) % ring.size()]] - p;
      EXPECT_GT(a.cross(b).dot(p), 0) << "vertex " << v << " ring position " << i;
    }
  }
}

TEST(Topology, OneRingOfInwardMeshTurnsTheOtherWay) {
  TriMesh m = make_icosphere(1, 1.0);
  flip_orientation(m);
  const MeshTopology topo = build_topology(m);
  for (int v = 0; v < m.num_vertices(); ++v) {
    ASSERT_TRUE(topo.ring_ordered[v]);
    const auto& ring = topo.one_ring[v];
    const Vec3& p = m.vertices[v];
    for (size_t i = 0; i < ring.size(); ++i) {
      const Vec3 a = m.vertices[ring[i]] - p, b = m.vertices[ring[(i + 1) % ring.size()]] - p;
      EXPECT_LT(a.cross(b).dot(p), 0);
    }
  }
}

TEST(Topology, CountValence) {
  const MeshTopology topo = build_topology(cube());
  int total = 0;
  for (int k = 0; k <= 8; ++k) total += count_valence(topo, k);
  EXPECT_EQ(total, 8);
  // Each valence count matches a direct count over the rings.
  for (int k = 3; k <= 6; ++k) {
    int expected = 0;
    for (const auto& r : topo.one_ring) expected += static_cast<int>(r.size()) == k;
    EXPECT_EQ(count_valence(topo, k), expected);
  }
  const MeshTopology tet = build_topology(tetrahedron());
  EXPECT_EQ(count_valence(tet, 3), 4);
  EXPECT_EQ(count_valence(tet, 4), 0);
}

TEST(ValidateIndices, ValidMeshesPass) {
  EXPECT_EQ(validate_indices(tetrahedron()), "");
  EXPECT_EQ(validate_indices(cube()), "");
  EXPECT_EQ(validate_indices(make_icosphere(3)), "");
  EXPECT_EQ(validate_indices(TriMesh{}), "");
}

TEST(ValidateIndices, CatchesOutOfRangeIndices) {
  TriMesh m = tetrahedron();
  m.faces[2] = {0, 4, 1};
  std::string msg = validate_indices(m);
  EXPECT_FALSE(msg.empty());
  EXPECT_TRUE(contains(msg, "face 2")) << msg;

  m = tetrahedron();
  m.faces[1] = {-1, 1, 2};
  msg = validate_indices(m);
  EXPECT_FALSE(msg.empty());
  EXPECT_TRUE(contains(msg, "face 1")) << msg;

  TriMesh no_vertices;
  no_vertices.faces = {{0, 1, 2}};
  EXPECT_FALSE(validate_indices(no_vertices).empty());
}

TEST(ValidateIndices, CatchesRepeatedIndices) {
  for (Face bad : {Face{0, 0, 1}, Face{1, 2, 1}, Face{3, 2, 2}}) {
    TriMesh m = tetrahedron();
    m.faces[3] = bad;
    const std::string msg = validate_indices(m);
    EXPECT_FALSE(msg.empty()) << bad[0] << bad[1] << bad[2];
    EXPECT_TRUE(contains(msg, "face 3")) << msg;
  }
}

TEST(ValidateIndices, CatchesNonFinitePositions) {
  for (double bad :
       {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
        -std::numeric_limits<double>::infinity()}) {
    TriMesh m = tetrahedron();
    m.vertices[2].y() = bad;
    const std::string msg = validate_indices(m);
    EXPECT_FALSE(msg.empty());
    EXPECT_TRUE(contains(msg, "vertex 2")) << msg;
  }
  // An unused vertex with NaN is still caught.
  TriMesh m = tetrahedron();
  m.vertices.emplace_back(std::nan(""), 0, 0);
  EXPECT_FALSE(validate_indices(m).empty());
}

TEST(TriMeshGeometry, VolumeAreaCentroidAndTransform) {
  TriMesh c = cube();
  EXPECT_NEAR(surface_area(c), 6.0, 1e-12);
  EXPECT_NEAR(signed_volume(c), 1.0, 1e-12);
  EXPECT_TRUE(volume_centroid(c).isApprox(Vec3(0.5, 0.5, 0.5), 1e-12));
  Vec3 lo, hi;
  bounding_box(c, lo, hi);
  EXPECT_EQ(lo, Vec3(0, 0, 0));
  EXPECT_EQ(hi, Vec3(1, 1, 1));

  // A mirror keeps the mesh outward (transform flips the faces when det < 0).
  Mat3 mirror = Mat3::Identity();
  mirror(0, 0) = -2;
  transform(c, mirror, Vec3(1, 2, 3));
  EXPECT_NEAR(signed_volume(c), 2.0, 1e-12);
  EXPECT_TRUE(check_topology(c).outward);

  TriMesh t = tetrahedron();
  EXPECT_NEAR(signed_volume(t), 1.0 / 6.0, 1e-15);
  flip_orientation(t);
  EXPECT_NEAR(signed_volume(t), -1.0 / 6.0, 1e-15);

  const std::vector<Vec3> n = vertex_normals(make_icosphere(2));
  const TriMesh s = make_icosphere(2);
  for (int v = 0; v < s.num_vertices(); ++v) {
    EXPECT_NEAR(n[v].norm(), 1.0, 1e-12);
    EXPECT_GT(n[v].dot(s.vertices[v]), 0.99);
  }
}
