#include <gtest/gtest.h>

#include "medspring/core/error.hpp"
#include "medspring/mesh/icosphere.hpp"
#include "medspring/mesh/topology.hpp"
#include "medspring/model/surface_model.hpp"

using namespace medspring;

TEST(SurfaceModel, SpringFamiliesFollowTheMesh) {
  const TriMesh mesh = make_icosphere(2, 25.0);  // 162 vertices: 12 of valence 5, 150 of valence 6
  SurfaceModelOptions o;
  const SpringModel m = build_surface_model(mesh, o);
  const MeshTopology topo = build_topology(mesh);
  EXPECT_EQ(m.num_points(), 162);
  EXPECT_EQ(m.count(SpringFamily::Structural), static_cast<int>(topo.edges.size()));
  // Valence 6: three opposite pairs; valence 5: five near-opposite pairs at half stiffness.
  EXPECT_EQ(m.count(SpringFamily::Angular), 150 * 3 + 12 * 5);
  EXPECT_EQ(m.count(SpringFamily::Return), 162);
  EXPECT_NEAR(m.mass.sum(), o.total_mass_kg, 1e-12);
  // Metres inside: a 25 mm sphere.
  EXPECT_NEAR(m.rest_positions.segment<3>(0).norm(), 0.025, 1e-12);
  for (const Spring& s : m.springs) {
    if (s.family == SpringFamily::Angular) {
      EXPECT_EQ(s.count, 3);
      EXPECT_DOUBLE_EQ(s.weights[1], -0.5);
      EXPECT_GT(s.rest, 0);  // a curved surface: A sits off the midpoint of P and Q
    }
    if (s.family == SpringFamily::Return) {
      EXPECT_DOUBLE_EQ(s.rest, 0.0);
    }
  }
}

TEST(SurfaceModel, AngularPairsAreOpposite) {
  const SpringModel m = build_surface_model(make_icosphere(2, 25.0));
  for (const Spring& s : m.springs) {
    if (s.family != SpringFamily::Angular) continue;
    const Vec3 a = m.rest_positions.segment<3>(3 * s.points[0]);
    const Vec3 p = m.rest_positions.segment<3>(3 * s.points[1]) - a,
               q = m.rest_positions.segment<3>(3 * s.points[2]) - a;
    // Opposite neighbours make an angle well beyond 120 degrees at A.
    EXPECT_LT(p.normalized().dot(q.normalized()), -0.5);
  }
}

TEST(SurfaceModel, UniformMassesByOption) {
  SurfaceModelOptions o;
  o.mass_from_area = false;
  const SpringModel m = build_surface_model(make_icosphere(1, 25.0), o);
  EXPECT_NEAR(m.mass.maxCoeff(), m.mass.minCoeff(), 1e-15);
}

TEST(SurfaceModel, OpenMeshAndBadParametersAreRefused) {
  TriMesh open = make_icosphere(1, 25.0);
  open.faces.pop_back();
  EXPECT_THROW(build_surface_model(open), InputError);
  SurfaceModelOptions o;
  o.structural.stiffness = -3;
  EXPECT_THROW(build_surface_model(make_icosphere(1, 25.0), o), InputError);
  o = {};
  o.total_mass_kg = 0;
  EXPECT_THROW(build_surface_model(make_icosphere(1, 25.0), o), InputError);
}
