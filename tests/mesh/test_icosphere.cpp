// Tests of mesh/icosphere.hpp: counts, valences, radius, topology and volume convergence.

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "medspring/mesh/icosphere.hpp"
#include "medspring/mesh/quality.hpp"
#include "medspring/mesh/topology.hpp"
#include "medspring/mesh/tri_mesh.hpp"

using namespace medspring;

namespace {

int pow4(int s) {
  int p = 1;
  for (int i = 0; i < s; ++i) p *= 4;
  return p;
}

}  // namespace

TEST(Icosphere, VertexFaceAndEdgeCounts) {
  for (int s = 0; s <= 4; ++s) {
    const TriMesh m = make_icosphere(s);
    EXPECT_EQ(m.num_vertices(), 10 * pow4(s) + 2) << "s=" << s;
    EXPECT_EQ(m.num_faces(), 20 * pow4(s)) << "s=" << s;
    const MeshTopology topo = build_topology(m);
    EXPECT_EQ(static_cast<int>(topo.edges.size()), 30 * pow4(s)) << "s=" << s;
  }
}

TEST(Icosphere, TwelveValenceFiveRestValenceSix) {
  for (int s = 0; s <= 4; ++s) {
    const TriMesh m = make_icosphere(s);
    const MeshTopology topo = build_topology(m);
    EXPECT_EQ(count_valence(topo, 5), 12) << "s=" << s;
    EXPECT_EQ(count_valence(topo, 6), m.num_vertices() - 12) << "s=" << s;
    for (int v = 0; v < m.num_vertices(); ++v) {
      const int val = static_cast<int>(topo.one_ring[v].size());
      EXPECT_TRUE(val == 5 || val == 6) << "s=" << s << " v=" << v << " valence " << val;
      EXPECT_TRUE(topo.ring_ordered[v]) << "s=" << s << " v=" << v;
    }
    if (s == 0) {
      EXPECT_EQ(count_valence(topo, 6), 0);
    }
  }
}

TEST(Icosphere, AllVerticesOnTheSphere) {
  const Vec3 center(1.5, -2.0, 0.25);
  for (int s = 0; s <= 4; ++s) {
    for (double radius : {1.0, 7.5}) {
      const TriMesh m = make_icosphere(s, radius, center);
      for (int v = 0; v < m.num_vertices(); ++v)
        ASSERT_NEAR((m.vertices[v] - center).norm(), radius, 1e-12 * radius)
            << "s=" << s << " v=" << v;
      EXPECT_TRUE(validate_indices(m).empty()) << validate_indices(m);
    }
  }
}

TEST(Icosphere, ClosedManifoldOrientedOutwardGenusZero) {
  for (int s = 0; s <= 4; ++s) {
    const TriMesh m = make_icosphere(s, 2.0, Vec3(3, 4, 5));
    const TopologyReport r = check_topology(m);
    EXPECT_TRUE(r.closed) << "s=" << s;
    EXPECT_TRUE(r.manifold) << "s=" << s;
    EXPECT_TRUE(r.oriented) << "s=" << s;
    EXPECT_TRUE(r.outward) << "s=" << s;
    EXPECT_EQ(r.genus, 0) << "s=" << s;
    EXPECT_EQ(r.euler_characteristic, 2) << "s=" << s;
    EXPECT_EQ(r.components, 1) << "s=" << s;
    EXPECT_EQ(r.boundary_edges, 0);
    EXPECT_EQ(r.nonmanifold_edges, 0);
    EXPECT_EQ(r.nonmanifold_vertices, 0);
    EXPECT_EQ(r.isolated_vertices, 0);
    EXPECT_EQ(r.misoriented_edges, 0);
    EXPECT_TRUE(r.problems().empty()) << r.problems();
  }
}

TEST(Icosphere, FaceNormalsPointAwayFromCenter) {
  const Vec3 center(-1, 0.5, 2);
  const TriMesh m = make_icosphere(2, 3.0, center);
  for (int f = 0; f < m.num_faces(); ++f) {
    const Face& t = m.faces[f];
    const Vec3 centroid = (m.vertices[t[0]] + m.vertices[t[1]] + m.vertices[t[2]]) / 3.0;
    EXPECT_GT(face_area_normal(m, f).dot(centroid - center), 0) << "face " << f;
  }
}

TEST(Icosphere, VolumeConvergesToBall) {
  const double r = 2.5;
  const double exact = 4.0 / 3.0 * M_PI * r * r * r;
  double previous_error = 1e300;
  for (int s = 0; s <= 4; ++s) {
    const TriMesh m = make_icosphere(s, r, Vec3(0.3, -0.2, 0.1));
    const double vol = signed_volume(m);
    EXPECT_GT(vol, 0) << "s=" << s;
    EXPECT_LT(vol, exact) << "an inscribed polyhedron is smaller than the ball, s=" << s;
    const double error = std::abs(vol - exact) / exact;
    EXPECT_LT(error, previous_error) << "error must shrink with each level, s=" << s;
    previous_error = error;
  }
  EXPECT_LT(previous_error, 0.01) << "within 1% at s=4";
}

TEST(Icosphere, SurfaceAreaConvergesToSphere) {
  const double r = 1.0;
  const double exact = 4.0 * M_PI * r * r;
  double previous_error = 1e300;
  for (int s = 0; s <= 4; ++s) {
    const double error = std::abs(surface_area(make_icosphere(s, r)) - exact) / exact;
    EXPECT_LT(error, previous_error) << "s=" << s;
    previous_error = error;
  }
  EXPECT_LT(previous_error, 0.01);
}

TEST(Icosphere, LevelForEdgeGivesMeanEdgeAtMostRequested) {
  // Requested edges from coarser than the icosahedron to fine, as fractions of the radius.
  for (double radius : {1.0, 10.0}) {
    for (double frac : {1.2, 0.9, 0.6, 0.54, 0.4, 0.28, 0.2, 0.14, 0.1, 0.07, 0.05, 0.035}) {
      const double edge = frac * radius;
      const int level = icosphere_level_for_edge(radius, edge);
      ASSERT_GE(level, 0);
      ASSERT_LE(level, 6) << "these edges need at most level 6";
      const MeshQuality q = measure_quality(make_icosphere(level, radius));
      EXPECT_LE(q.edge_mean, edge) << "radius " << radius << ", requested edge " << edge
                                   << ": level " << level << " has mean edge " << q.edge_mean;
    }
  }
}

TEST(Icosphere, LevelForEdgeIsTheSmallestSuchLevel) {
  for (double radius : {1.0, 10.0}) {
    for (double frac = 1.2; frac > 0.02; frac *= 0.93) {
      const double edge = frac * radius;
      const int level = icosphere_level_for_edge(radius, edge);
      if (level == 0 || level > 5) continue;
      const MeshQuality coarser = measure_quality(make_icosphere(level - 1, radius));
      EXPECT_GT(coarser.edge_mean, edge)
          << "level " << level - 1 << " would already do for edge " << edge;
    }
  }
}

TEST(Icosphere, LevelForEdgeIsMonotoneAndCapped) {
  int previous = 0;
  for (double edge = 2.0; edge > 1e-4; edge *= 0.8) {
    const int level = icosphere_level_for_edge(1.0, edge);
    EXPECT_GE(level, previous) << "a finer edge never needs fewer levels (edge " << edge << ")";
    previous = level;
  }
  EXPECT_EQ(icosphere_level_for_edge(1.0, 1e-9), 7);
  EXPECT_EQ(icosphere_level_for_edge(1.0, 1e-9, 3), 3);
  EXPECT_EQ(icosphere_level_for_edge(1.0, 10.0), 0);
}

TEST(Icosphere, MeanEdgeRoughlyHalvesPerLevel) {
  double previous = measure_quality(make_icosphere(0)).edge_mean;
  EXPECT_NEAR(previous, 1.0515, 1e-3);  // icosahedron edge on the unit sphere
  for (int s = 1; s <= 4; ++s) {
    const double mean = measure_quality(make_icosphere(s)).edge_mean;
    EXPECT_GT(mean / previous, 0.45) << "s=" << s;
    EXPECT_LT(mean / previous, 0.6) << "s=" << s;
    previous = mean;
  }
}
