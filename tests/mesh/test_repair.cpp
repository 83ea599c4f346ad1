// Tests of mesh/repair.hpp: what is wrong with a surface and where, and the repairs of the
// defects exported meshes have.

#include <gtest/gtest.h>

#include <algorithm>

#include "medspring/mesh/icosphere.hpp"
#include "medspring/mesh/repair.hpp"
#include "medspring/mesh/topology.hpp"
#include "mesh/merge.hpp"

using namespace medspring;

namespace {

bool simulation_surface(const TriMesh& m) {
  const TopologyReport t = check_topology(m);
  return t.closed && t.manifold && t.oriented && t.outward && t.genus == 0;
}

// An icosphere with the faces around vertex 0 removed: a hole with a loop of five edges.
TriMesh sphere_with_hole() {
  TriMesh m = make_icosphere(2, 10.0);
  m.faces.erase(std::remove_if(m.faces.begin(), m.faces.end(),
                               [](const Face& f) { return f[0] == 0 || f[1] == 0 || f[2] == 0; }),
                m.faces.end());
  return m;
}

// STL-like: every face has its own three vertices.
TriMesh unshared(const TriMesh& in) {
  TriMesh m;
  for (const Face& f : in.faces) {
    const int base = m.num_vertices();
    for (int v : f) m.vertices.push_back(in.vertices[v]);
    m.faces.push_back({base, base + 1, base + 2});
  }
  return m;
}

}  // namespace

TEST(Repair, ASoundSurfaceHasNoDefectsAndNeedsNoRepair) {
  TriMesh m = make_icosphere(2, 5.0);
  EXPECT_EQ(describe_surface_defects(m), "");
  const RepairReport r = repair_surface(m);
  EXPECT_EQ(r.summary(), "nothing to repair");
  EXPECT_EQ(m.num_vertices(), make_icosphere(2, 5.0).num_vertices());
}

TEST(Repair, AHoleIsNamedWithItsEdgeCountAndWhereItIs) {
  const TriMesh m = sphere_with_hole();
  const std::string d = describe_surface_defects(m);
  EXPECT_NE(d.find("5 boundary edges (not closed)"), std::string::npos) << d;
  EXPECT_NE(d.find("the first between vertices"), std::string::npos) << d;
  EXPECT_NE(d.find(" at ("), std::string::npos) << d;
}

TEST(Repair, AHoleIsClosed) {
  TriMesh m = sphere_with_hole();
  const RepairReport r = repair_surface(m);
  EXPECT_EQ(r.filled_holes, 1);
  EXPECT_TRUE(simulation_surface(m)) << check_topology(m).problems();
  EXPECT_EQ(describe_surface_defects(m), "");
}

TEST(Repair, SeamsAreWeldedAndFlippedFacesTurned) {
  TriMesh m = unshared(make_icosphere(1, 3.0));
  std::swap(m.faces[7][1], m.faces[7][2]);
  std::swap(m.faces[30][1], m.faces[30][2]);
  EXPECT_NE(describe_surface_defects(m).find("boundary edges"), std::string::npos);
  const RepairReport r = repair_surface(m);
  EXPECT_GT(r.welded_vertices, 0);
  EXPECT_EQ(r.flipped_faces, 2);
  EXPECT_EQ(m.num_vertices(), 42);
  EXPECT_TRUE(simulation_surface(m)) << check_topology(m).problems();
}

TEST(Repair, AThirdFaceOnAnEdgeIsNamedAndDropped) {
  TriMesh m = make_icosphere(1, 3.0);
  const Face f = m.faces[0];
  m.vertices.push_back(Vec3(0, 0, 0));  // inside: a fin on edge f[0]-f[1]
  m.faces.push_back({f[1], f[0], m.num_vertices() - 1});
  const std::string d = describe_surface_defects(m);
  EXPECT_NE(d.find("1 edges on 3 or more faces, the first between vertices"), std::string::npos)
      << d;
  const RepairReport r = repair_surface(m);
  EXPECT_EQ(r.dropped_faces, 1);
  EXPECT_TRUE(simulation_surface(m)) << check_topology(m).problems();
}

TEST(Repair, TwoSpheresTouchingAtAVertexAreSplitAndTheLargerKept) {
  const TriMesh a = make_icosphere(2, 4.0);
  // b beside a, its vertex nearest to a's vertex 0 moved onto it and the two made one.
  TriMesh b = make_icosphere(1, 1.0, 1.5 * a.vertices[0]);
  int touch = 0;
  for (int v = 0; v < b.num_vertices(); ++v)
    if ((b.vertices[v] - a.vertices[0]).norm() < (b.vertices[touch] - a.vertices[0]).norm())
      touch = v;
  TriMesh m = test::merge(a, b);
  for (Face& f : m.faces)
    for (int& v : f)
      if (v == a.num_vertices() + touch) v = 0;
  const std::string d = describe_surface_defects(m);
  EXPECT_NE(d.find("non-manifold vertices"), std::string::npos) << d;
  EXPECT_NE(d.find("the first vertex 0"), std::string::npos) << d;
  const RepairReport r = repair_surface(m);
  EXPECT_EQ(r.split_vertices, 1);
  EXPECT_EQ(r.dropped_components, 1);
  EXPECT_EQ(m.num_faces(), a.num_faces());
  EXPECT_TRUE(simulation_surface(m)) << check_topology(m).problems();
}

TEST(Repair, AnInsideOutSurfaceIsTurnedOutward) {
  TriMesh m = make_icosphere(2, 2.0);
  flip_orientation(m);
  EXPECT_NE(describe_surface_defects(m).find("normals point inward"), std::string::npos);
  const RepairReport r = repair_surface(m);
  EXPECT_TRUE(r.turned_outward);
  EXPECT_TRUE(simulation_surface(m));
}
