// Tests of mesh/self_intersection.hpp.

#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <vector>

#include "medspring/mesh/icosphere.hpp"
#include "medspring/mesh/self_intersection.hpp"
#include "medspring/mesh/tri_mesh.hpp"
#include "mesh/merge.hpp"

using namespace medspring;
using medspring::test::merge;

namespace {

void expect_pairs_well_formed(const std::vector<std::pair<int, int>>& pairs, int num_faces) {
  std::set<std::pair<int, int>> seen;
  for (const auto& [f, g] : pairs) {
    EXPECT_LT(f, g);
    EXPECT_GE(f, 0);
    EXPECT_LT(g, num_faces);
    EXPECT_TRUE(seen.insert({f, g}).second) << "pair listed twice";
  }
}

}  // namespace

TEST(SelfIntersection, IcosphereHasNone) {
  for (int s = 0; s <= 4; ++s) {
    const TriMesh m = make_icosphere(s, 3.0, Vec3(1, 2, 3));
    EXPECT_TRUE(find_self_intersections(m).empty()) << "s=" << s;
    EXPECT_EQ(count_self_intersections(m), 0) << "s=" << s;
  }
}

TEST(SelfIntersection, TwoDisjointIcospheresHaveNone) {
  const TriMesh m = merge(make_icosphere(3, 1.0), make_icosphere(3, 1.0, Vec3(2.05, 0, 0)));
  EXPECT_EQ(count_self_intersections(m), 0);
  // Nested spheres (one inside the other) do not cross either.
  const TriMesh nested = merge(make_icosphere(3, 1.0), make_icosphere(2, 0.5, Vec3(0.1, 0, 0)));
  EXPECT_EQ(count_self_intersections(nested), 0);
}

TEST(SelfIntersection, TwoOverlappingIcospheresHaveSome) {
  const TriMesh a = make_icosphere(3, 1.0);
  const TriMesh b = make_icosphere(3, 1.0, Vec3(1.0, 0.13, -0.07));
  const TriMesh m = merge(a, b);
  const auto pairs = find_self_intersections(m);
  EXPECT_GT(pairs.size(), 0u);
  expect_pairs_well_formed(pairs, m.num_faces());
  // Every crossing pairs a face of one sphere with a face of the other.
  for (const auto& [f, g] : pairs) {
    EXPECT_LT(f, a.num_faces());
    EXPECT_GE(g, a.num_faces());
  }
  // The crossing is a circle: many faces take part.
  EXPECT_GT(pairs.size(), 20u);
}

TEST(SelfIntersection, MaxPairsStopsEarly) {
  const TriMesh m = merge(make_icosphere(3, 1.0), make_icosphere(3, 1.0, Vec3(1.0, 0.13, -0.07)));
  const auto all = find_self_intersections(m);
  ASSERT_GT(all.size(), 3u);
  EXPECT_EQ(find_self_intersections(m, 3).size(), 3u);
  EXPECT_EQ(find_self_intersections(m, 1).size(), 1u);
  EXPECT_EQ(find_self_intersections(m, -1).size(), all.size());
  EXPECT_EQ(count_self_intersections(m), static_cast<int>(all.size()));
}

TEST(SelfIntersection, VertexPushedThroughTheSphereCreatesSome) {
  TriMesh m = make_icosphere(3, 1.0);
  ASSERT_EQ(count_self_intersections(m), 0);
  const int v = 17;
  m.vertices[v] = -1.3 * m.vertices[v];  // out through the far side
  const auto pairs = find_self_intersections(m);
  EXPECT_GT(pairs.size(), 0u);
  expect_pairs_well_formed(pairs, m.num_faces());
  // Each crossing involves a face of the moved vertex.
  for (const auto& [f, g] : pairs) {
    const auto has_v = [&](int face) {
      const Face& t = m.faces[face];
      return t[0] == v || t[1] == v || t[2] == v;
    };
    EXPECT_TRUE(has_v(f) || has_v(g)) << f << " " << g;
  }
}

TEST(SelfIntersection, FoldedNeighbourFacesAreFound) {
  // Two triangles sharing edge 0-1 with the second folded flat onto the first.
  TriMesh m;
  m.vertices = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0.3, 1, 0), Vec3(0.6, 0.8, 0)};
  m.faces = {{0, 1, 2}, {1, 0, 3}};
  // (1, 0, 3) traverses 0-1 the other way, so folded onto (0, 1, 2) its normal is opposite: a fold.
  const auto pairs = find_self_intersections(m);
  ASSERT_EQ(pairs.size(), 1u);
  EXPECT_EQ(pairs[0], std::make_pair(0, 1));

  // Folded to a tenth of a degree short of flat (a fin, as a balloon can leave): still a fold.
  const double a = 0.1 * M_PI / 180;
  m.vertices[3] = Vec3(0.6, 0.8 * std::cos(a), 0.8 * std::sin(a));
  EXPECT_EQ(count_self_intersections(m), 1);
  // Opened to a degree they are a sharp crease, not a fold.
  m.vertices[3] = Vec3(0.6, 0.8 * std::cos(10 * a), 0.8 * std::sin(10 * a));
  EXPECT_EQ(count_self_intersections(m), 0);

  // Unfolded (the second wing on the other side of the edge) they do not intersect.
  m.vertices[3] = Vec3(0.6, -0.8, 0);
  EXPECT_EQ(count_self_intersections(m), 0);
}

TEST(SelfIntersection, FacesSharingOneVertexCrossingAwayFromIt) {
  // Two triangles share vertex 0; the second pierces the first away from vertex 0.
  TriMesh m;
  m.vertices = {Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(0, 2, 0), Vec3(1, 1, 1), Vec3(0.5, 0.5, -1)};
  m.faces = {{0, 1, 2}, {0, 3, 4}};
  EXPECT_EQ(count_self_intersections(m), 1);
  // Touching only at the shared vertex is not an intersection.
  m.vertices[3] = Vec3(-1, 0, 1);
  m.vertices[4] = Vec3(0, -1, 1);
  EXPECT_EQ(count_self_intersections(m), 0);
}

TEST(SelfIntersection, NeighboursTouchingAtAnEdgesMidpointStirredByRoundingDoNotCross) {
  // An edge p-q split at its midpoint m (as a surface is refined near a tool), and on either
  // half a triangle of its own, 14 degrees apart: they touch only at m. Stirred by rounding
  // (and up to a millionth of their size) they stay apart, at any scale.
  for (double stir : {1e-15, 1e-12, 1e-9, 1e-6})
    for (double scale : {1e-3, 1.0}) {
      TriMesh m;
      m.vertices = {Vec3(-1, 0, 0), Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(-0.5, 0.8, 0),
                    Vec3(0.5, 0.8 * std::cos(0.24), 0.8 * std::sin(0.24))};
      m.faces = {{3, 1, 0}, {2, 4, 1}};
      unsigned state = 12345;
      for (int trial = 0; trial < 200; ++trial) {
        TriMesh moved = m;
        for (Vec3& v : moved.vertices)
          for (int a = 0; a < 3; ++a) {
            state = state * 1664525u + 1013904223u;
            v[a] = scale * (v[a] + stir * (static_cast<double>(state >> 8) / (1u << 24) - 0.5));
          }
        EXPECT_EQ(count_self_intersections(moved), 0)
            << "stir " << stir << ", scale " << scale << ", trial " << trial;
      }
    }
}

TEST(SelfIntersection, NeighboursOfASplitEdgeOnTheKidneyDoNotCross) {
  // Two triangles of the real kidney's refined surface (m), as a Newton step of the FEM left
  // them: they share the midpoint of a split edge and touch only there.
  TriMesh m;
  m.vertices = {Vec3(0.080273420959439179, -0.15524150252628816, 0.33059940431913992),
                Vec3(0.083289036538153602, -0.15486004096251324, 0.33233880048388109),
                Vec3(0.07974009528883623, -0.15276961112576071, 0.33320638654930262),
                Vec3(0.086837977817873557, -0.15695047063845755, 0.33147121427516285),
                Vec3(0.086498939739281078, -0.15497850673076205, 0.33488634036502596)};
  m.faces = {{0, 1, 2}, {3, 4, 1}};
  EXPECT_EQ(count_self_intersections(m), 0);
}

TEST(SelfIntersection, FacesSharingOneVertexFoldedNearlyFlatOverEachOther) {
  // The second triangle turned over the first about their shared vertex, a hair off its plane:
  // they overlap away from the vertex.
  TriMesh m;
  m.vertices = {Vec3(0, 0, 0), Vec3(2, 0, 0), Vec3(0, 2, 0), Vec3(1, 0.2, 1e-7),
                Vec3(0.2, 1, -1e-7)};
  m.faces = {{0, 1, 2}, {0, 4, 3}};
  EXPECT_EQ(count_self_intersections(m), 1);
  // Exactly in the plane, overlapping: still a crossing.
  m.vertices[3].z() = 0;
  m.vertices[4].z() = 0;
  EXPECT_EQ(count_self_intersections(m), 1);
}

TEST(SelfIntersection, SeparateCrossingTriangles) {
  TriMesh m;
  m.vertices = {Vec3(0, 0, 0),      Vec3(1, 0, 0),     Vec3(0, 1, 0),
                Vec3(0.2, 0.2, -1), Vec3(0.3, 0.2, 1), Vec3(0.2, 0.3, 1)};
  m.faces = {{0, 1, 2}, {3, 4, 5}};
  EXPECT_EQ(count_self_intersections(m), 1);
  // Lifted above the first triangle they no longer meet.
  for (int v : {3, 4, 5}) m.vertices[v].z() += 2.5;
  EXPECT_EQ(count_self_intersections(m), 0);
}

TEST(SegmentHitsTriangle, HandMadeCases) {
  const Vec3 a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  double t = -1;
  // Straight through the middle, halfway along the segment.
  EXPECT_TRUE(segment_hits_triangle(Vec3(0.2, 0.2, -1), Vec3(0.2, 0.2, 1), a, b, c, &t));
  EXPECT_NEAR(t, 0.5, 1e-12);
  // A quarter of the way along.
  t = -1;
  EXPECT_TRUE(segment_hits_triangle(Vec3(0.25, 0.25, -1), Vec3(0.25, 0.25, 3), a, b, c, &t));
  EXPECT_NEAR(t, 0.25, 1e-12);
  // Reversed direction: the parameter is measured from p.
  t = -1;
  EXPECT_TRUE(segment_hits_triangle(Vec3(0.25, 0.25, 3), Vec3(0.25, 0.25, -1), a, b, c, &t));
  EXPECT_NEAR(t, 0.75, 1e-12);
  // Oblique segment.
  t = -1;
  EXPECT_TRUE(segment_hits_triangle(Vec3(0, 0, -2), Vec3(0.6, 0.3, 1), a, b, c, &t));
  EXPECT_NEAR(t, 2.0 / 3.0, 1e-12);
  // Null t pointer is fine.
  EXPECT_TRUE(segment_hits_triangle(Vec3(0.1, 0.1, 1), Vec3(0.1, 0.1, -1), a, b, c));
}

TEST(SegmentHitsTriangle, Misses) {
  const Vec3 a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  double t = 42;
  // The line crosses the triangle but the segment stops short (both ends above).
  EXPECT_FALSE(segment_hits_triangle(Vec3(0.2, 0.2, 1), Vec3(0.2, 0.2, 3), a, b, c, &t));
  // ... or starts beyond it (both ends below).
  EXPECT_FALSE(segment_hits_triangle(Vec3(0.2, 0.2, -3), Vec3(0.2, 0.2, -0.5), a, b, c, &t));
  // Crosses the plane outside the triangle (beyond the hypotenuse, and on the negative side).
  EXPECT_FALSE(segment_hits_triangle(Vec3(0.7, 0.7, -1), Vec3(0.7, 0.7, 1), a, b, c, &t));
  EXPECT_FALSE(segment_hits_triangle(Vec3(-0.1, 0.5, -1), Vec3(-0.1, 0.5, 1), a, b, c, &t));
  EXPECT_FALSE(segment_hits_triangle(Vec3(0.5, -0.1, -1), Vec3(0.5, -0.1, 1), a, b, c, &t));
  // Parallel to the plane, above it and in it.
  EXPECT_FALSE(segment_hits_triangle(Vec3(-1, 0.2, 0.5), Vec3(2, 0.2, 0.5), a, b, c, &t));
  EXPECT_FALSE(segment_hits_triangle(Vec3(-1, 0.2, 0), Vec3(2, 0.2, 0), a, b, c, &t));
}

TEST(SegmentHitsTriangle, ScaleInvariant) {
  for (double s : {1e-4, 1.0, 1e4}) {
    const Vec3 a(0, 0, 0), b(s, 0, 0), c(0, s, 0);
    double t = -1;
    EXPECT_TRUE(
        segment_hits_triangle(Vec3(0.3 * s, 0.3 * s, -s), Vec3(0.3 * s, 0.3 * s, s), a, b, c, &t))
        << s;
    EXPECT_NEAR(t, 0.5, 1e-9) << s;
    EXPECT_FALSE(
        segment_hits_triangle(Vec3(0.8 * s, 0.8 * s, -s), Vec3(0.8 * s, 0.8 * s, s), a, b, c))
        << s;
  }
}

TEST(SelfIntersection, LargeIcosphereRuns) {
  const TriMesh m = make_icosphere(5, 50.0, Vec3(10, -20, 30));
  ASSERT_EQ(m.num_faces(), 20480);
  EXPECT_EQ(count_self_intersections(m), 0);
  TriMesh dented = m;
  dented.vertices[1000] = Vec3(10, -20, 30) - 1.2 * (m.vertices[1000] - Vec3(10, -20, 30));
  EXPECT_GT(count_self_intersections(dented), 0);
}

TEST(SelfIntersection, TrivialMeshes) {
  EXPECT_TRUE(find_self_intersections(TriMesh{}).empty());
  TriMesh one;
  one.vertices = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)};
  one.faces = {{0, 1, 2}};
  EXPECT_TRUE(find_self_intersections(one).empty());
}
