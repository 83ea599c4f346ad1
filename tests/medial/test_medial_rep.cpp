// Atoms and spokes: the paper's equation 2, placement, parallel transport, and the JSON schema.
#include <gtest/gtest.h>

#include <cmath>

#include "medial/shapes.hpp"
#include "medspring/core/error.hpp"
#include "medspring/medial/medial_io.hpp"
#include "medspring/mesh/icosphere.hpp"

using namespace medspring;
using medspring::test::shape_mask;

namespace {

const Vec3 kAxes(30, 14, 10);

Mask ellipsoid() {
  return shape_mask(Vec3(-35, -18, -14), Vec3(35, 18, 14), Vec3(1, 1, 1),
                    [](const Vec3& p) { return p.cwiseQuotient(kAxes).squaredNorm() <= 1.0; });
}

// An ellipsoid surface matching the mask (a stretched icosphere).
TriMesh ellipsoid_surface() {
  TriMesh m = make_icosphere(4, 1.0);
  for (Vec3& v : m.vertices) v = v.cwiseProduct(kAxes);
  return m;
}

}  // namespace

TEST(Spokes, DirectionsFollowEquationTwo) {
  const Vec3 t = Vec3(1, 1, 0).normalized(), v = Vec3(0, 0, 1);
  for (double theta : {90.0, 60.0, 120.0}) {
    const auto d = spoke_directions(t, v, 18, theta);
    ASSERT_EQ(d.size(), 18u);
    // The first spoke: t rotated by theta toward v, in their plane.
    EXPECT_LT((d[0] - (std::cos(theta * M_PI / 180) * t + std::sin(theta * M_PI / 180) * v)).norm(),
              1e-12);
    for (size_t k = 0; k < d.size(); ++k) {
      EXPECT_NEAR(d[k].norm(), 1.0, 1e-12);
      EXPECT_NEAR(std::acos(std::clamp(d[k].dot(t), -1.0, 1.0)) * 180 / M_PI, theta, 1e-9);
      // Evenly rotated: consecutive spokes' projections 20 degrees apart.
      const Vec3 a = d[k] - d[k].dot(t) * t,
                 b = d[(k + 1) % d.size()] - d[(k + 1) % d.size()].dot(t) * t;
      EXPECT_NEAR(std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180 / M_PI,
                  20.0, 1e-6);
    }
  }
}

TEST(MedialRep, EllipsoidAtomsSpokesAndBoundary) {
  const Mask mask = ellipsoid();
  const TriMesh surface = ellipsoid_surface();
  MedialOptions o;  // 24 atoms, 18 spokes, 90 degrees: the paper's kidney
  const MedialRep rep = build_medial(mask, &surface, o);
  ASSERT_EQ(rep.atoms.size(), 24u);
  int ends = 0;
  for (const MedialAtom& a : rep.atoms) {
    ends += a.kind == AtomKind::End;
    EXPECT_GT(a.radius, 0);
    EXPECT_LT(a.position.cwiseQuotient(kAxes).squaredNorm(), 1.0);  // inside
    EXPECT_NEAR(a.direction.dot(a.reference), 0.0, 1e-9);
    ASSERT_EQ(a.spokes.size(), 18u);
    for (const Spoke& s : a.spokes) {
      EXPECT_TRUE(s.hit);
      EXPECT_NEAR(s.direction.dot(a.direction), 0.0, 1e-9);                          // theta = 90
      EXPECT_LT((s.boundary - (a.position + s.length * s.direction)).norm(), 1e-9);  // equation 2
      EXPECT_NEAR(s.boundary.cwiseQuotient(kAxes).squaredNorm(), 1.0, 0.03);  // on the ellipsoid
    }
  }
  EXPECT_EQ(ends, 2);
  // Evenly spaced along the skeleton.
  std::vector<double> arcs;
  for (const MedialAtom& a : rep.atoms) arcs.push_back(a.arc_mm);
  std::sort(arcs.begin(), arcs.end());
  const double step = arcs.back() / 23;
  for (size_t k = 1; k < arcs.size(); ++k) EXPECT_NEAR(arcs[k] - arcs[k - 1], step, 0.05 * step);
  EXPECT_EQ(rep.atom_edges.size(), 23u);
  const MedialMetrics m = measure_medial(rep, mask, surface);
  EXPECT_GT(m.min_clearance_mm, 0);
  EXPECT_LT(m.max_spoke_gap_mm, 1e-6);
}

TEST(MedialRep, ReferenceIsTransportedWithoutTwist) {
  // A bent tube: consecutive atoms' reference vectors turn only as much as the tangent does.
  const double R = 40, r = 6;
  const Mask m = shape_mask(Vec3(-8, -8, -8), Vec3(48, 48, 8), Vec3(1, 1, 1), [&](const Vec3& p) {
    const double a = std::clamp(std::atan2(p.y(), p.x()), 0.0, M_PI / 2);
    return (p - Vec3(R * std::cos(a), R * std::sin(a), 0)).norm() <= r;
  });
  MedialOptions o;
  o.atoms = 12;
  const MedialRep rep = build_medial(m, nullptr, o);
  std::vector<const MedialAtom*> chain;
  for (const MedialAtom& a : rep.atoms) chain.push_back(&a);
  std::sort(chain.begin(), chain.end(),
            [](const MedialAtom* a, const MedialAtom* b) { return a->arc_mm < b->arc_mm; });
  for (size_t k = 1; k < chain.size(); ++k) {
    // Transport the previous reference by the rotation taking one tangent to the next.
    const Vec3 t0 = chain[k - 1]->direction, t1 = chain[k]->direction;
    const Vec3 axis = t0.cross(t1);
    Vec3 moved = chain[k - 1]->reference;
    if (axis.norm() > 1e-12) {
      const double ang = std::atan2(axis.norm(), t0.dot(t1));
      const Vec3 u = axis.normalized();
      moved = std::cos(ang) * moved + std::sin(ang) * u.cross(moved) +
              (1 - std::cos(ang)) * u.dot(moved) * u;
    }
    EXPECT_GT(moved.dot(chain[k]->reference), std::cos(5 * M_PI / 180)) << k;
  }
}

TEST(MedialRep, CapSpokesFanTowardThePoles) {
  const Mask mask = ellipsoid();
  const TriMesh surface = ellipsoid_surface();
  MedialOptions o;
  o.cap_spokes = true;
  const MedialRep rep = build_medial(mask, &surface, o);
  int caps = 0;
  for (const MedialAtom& a : rep.atoms)
    for (const Spoke& s : a.spokes)
      if (s.cap) {
        ++caps;
        EXPECT_EQ(a.kind, AtomKind::End);
        // Toward the pole: away from the ellipsoid's centre along x.
        EXPECT_GT(s.direction.x() * a.position.x(), 0);
      }
  EXPECT_EQ(caps, 2 * (2 * 9 + 1));
  const MedialMetrics m = measure_medial(rep, mask, surface);
  EXPECT_GT(m.coverage, m.coverage_without_caps);
}

TEST(MedialRep, BadSettingsAndShapesAreRefused) {
  const Mask mask = ellipsoid();
  MedialOptions o;
  o.atoms = 1;
  EXPECT_THROW(build_medial(mask, nullptr, o), InputError);
  o = {};
  o.spokes = 2;
  EXPECT_THROW(build_medial(mask, nullptr, o), InputError);
  for (double theta : {0.0, 180.0, -5.0, 200.0}) {
    o = {};
    o.theta_deg = theta;
    EXPECT_THROW(build_medial(mask, nullptr, o), InputError) << theta;
  }
  const Mask ball = shape_mask(Vec3(-12, -12, -12), Vec3(12, 12, 12), Vec3(1, 1, 1),
                               [](const Vec3& p) { return p.norm() <= 10; });
  EXPECT_THROW(build_medial(ball, nullptr, MedialOptions{}), InputError);
}

TEST(MedialJson, RoundTripAndMalformedDocuments) {
  const MedialRep rep = build_medial(ellipsoid(), nullptr, MedialOptions{});
  const nlohmann::json doc = medial_to_json(rep, MedialOptions{});
  const MedialRep back = medial_from_json(nlohmann::json::parse(doc.dump()), "medial.json");
  ASSERT_EQ(back.atoms.size(), rep.atoms.size());
  for (size_t a = 0; a < rep.atoms.size(); ++a) {
    EXPECT_LT((back.atoms[a].position - rep.atoms[a].position).norm(), 1e-9);
    ASSERT_EQ(back.atoms[a].spokes.size(), rep.atoms[a].spokes.size());
    EXPECT_NEAR(back.atoms[a].spokes[3].length, rep.atoms[a].spokes[3].length, 1e-9);
  }
  EXPECT_EQ(back.atom_edges, rep.atom_edges);
  EXPECT_EQ(back.skeleton.branches.size(), rep.skeleton.branches.size());
  auto expect_bad = [](nlohmann::json j, const std::string& fragment) {
    try {
      medial_from_json(j, "medial.json");
      FAIL() << "accepted: " << fragment;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  expect_bad(nlohmann::json::object(), "format");
  nlohmann::json j = doc;
  j["version"] = 7;
  expect_bad(j, "version");
  j = doc;
  j["atoms"][2]["position"] = {1, 2};
  expect_bad(j, "atoms[2].position");
  j = doc;
  j["atom_edges"][0] = {0, 9999};
  expect_bad(j, "atom_edges[0]");
  j = doc;
  j["atoms"][0]["spokes"][1]["length"] = -4;
  expect_bad(j, "length");
}
