// The hybrid model: spokes linked to surface points, interior springs, and the paper's claim
// (the interior keeps the shape under a large force) on a synthetic organ.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <set>
#include <vector>

#include "medial/shapes.hpp"
#include "medspring/core/error.hpp"
#include "medspring/hybrid/hybrid_model.hpp"
#include "medspring/mesh/icosphere.hpp"
#include "medspring/model/model_io.hpp"
#include "medspring/scenario/run.hpp"

using namespace medspring;
using medspring::test::shape_mask;

namespace {

const Vec3 kAxes(14, 18, 40);  // long along z (superior), like a kidney

const MedialRep& ellipsoid_medial() {
  static const MedialRep rep = [] {
    const Mask mask =
        shape_mask(-kAxes - Vec3::Constant(4), kAxes + Vec3::Constant(4), Vec3(1, 1, 1),
                   [](const Vec3& p) { return p.cwiseQuotient(kAxes).squaredNorm() <= 1.0; });
    TriMesh surface = make_icosphere(3, 1.0);
    for (Vec3& v : surface.vertices) v = v.cwiseProduct(kAxes);
    return build_medial(mask, &surface, MedialOptions{});
  }();
  return rep;
}

TriMesh ellipsoid_surface() {
  TriMesh m = make_icosphere(3, 1.0);  // 642 vertices
  for (Vec3& v : m.vertices) v = v.cwiseProduct(kAxes);
  return m;
}

}  // namespace

TEST(HybridModel, ThePapersLinkingRuleGivesEachSurfacePointAtMostOneSpoke) {
  const TriMesh surface = ellipsoid_surface();
  const MedialRep& rep = ellipsoid_medial();
  HybridOptions o;
  o.ties_per_point = 0;  // the paper exactly
  o.skeleton_bending = false;
  HybridReport r;
  const SpringModel m = build_hybrid_model(surface, rep, o, &r);
  const int ns = surface.num_vertices(), atoms = static_cast<int>(rep.atoms.size());
  EXPECT_EQ(m.num_points(), ns + atoms);
  EXPECT_EQ(r.spokes, atoms * 18);
  EXPECT_EQ(r.spokes_kept + r.spokes_dropped_taken + r.spokes_dropped_missed, r.spokes);
  EXPECT_GT(r.spokes_dropped_taken, 0);  // 432 spokes on 642 points: some land on the same point
  EXPECT_EQ(m.count(SpringFamily::Tie), r.spokes_kept);
  EXPECT_EQ(m.count(SpringFamily::Skeleton), static_cast<int>(rep.atom_edges.size()));
  EXPECT_NEAR(r.tied_fraction, static_cast<double>(r.spokes_kept) / ns, 1e-12);
  EXPECT_NEAR(m.mass.sum(), o.surface.total_mass_kg, 1e-12);
  std::set<int> tied;
  for (const Spring& s : m.springs) {
    if (s.family != SpringFamily::Tie) continue;
    EXPECT_GE(s.points[0], ns);  // atom
    EXPECT_LT(s.points[1], ns);  // surface point
    EXPECT_TRUE(tied.insert(s.points[1]).second)
        << "surface point " << s.points[1] << " has two spokes";
    // The surface point is the one nearest the spoke's implied boundary, so the spring's rest
    // length is about the spoke's.
    EXPECT_NEAR(s.rest,
                (m.rest_positions.segment<3>(3 * s.points[0]) -
                 m.rest_positions.segment<3>(3 * s.points[1]))
                    .norm(),
                1e-15);
  }
  EXPECT_LT(r.max_tie_gap_mm,
            5.0);  // spoke ends lie on this surface, within about an edge of a vertex
}

TEST(HybridModel, ThePapersPresetIsThePapersModel) {
  // HybridOptions::paper() (`build --paper`): at most one tie per surface point, ties that keep
  // only their lengths, no skeleton bending, no return springs on the atoms, no volume term,
  // and every damper along its spring in every solver.
  const TriMesh surface = ellipsoid_surface();
  const MedialRep& rep = ellipsoid_medial();
  HybridReport r;
  const SpringModel m = build_hybrid_model(surface, rep, HybridOptions::paper(), &r);
  const int ns = surface.num_vertices();
  EXPECT_EQ(m.damper_mode, DamperMode::AlongSpringEverywhere);
  EXPECT_EQ(m.volume_modulus, 0.0);
  EXPECT_EQ(r.volume_modulus_pa, 0.0);
  EXPECT_EQ(m.clusters, 0);
  EXPECT_EQ(r.fill_in_ties, 0);
  std::map<int, int> ties_of;
  for (const Spring& s : m.springs) {
    EXPECT_EQ(s.cluster, -1) << family_name(s.family) << " spring in a cluster";
    if (s.family == SpringFamily::Tie) {
      EXPECT_EQ(s.count, 2);
      ++ties_of[s.points[1]];
    }
    // Skeleton springs join two atoms only: no 3-point (bending) springs.
    if (s.family == SpringFamily::Skeleton) {
      EXPECT_EQ(s.count, 2);
    }
    // Return springs hold surface points only.
    if (s.family == SpringFamily::Return) {
      EXPECT_LT(s.points[0], ns);
    }
    // Equation 1's dampers on every spring but the zero-length return springs (none by default).
    if (s.family != SpringFamily::Return) {
      EXPECT_GT(s.damping, 0.0) << family_name(s.family) << " spring without its damper";
    }
  }
  for (const auto& [v, n] : ties_of) EXPECT_EQ(n, 1) << "surface point " << v;
  EXPECT_EQ(m.count(SpringFamily::Tie), r.spokes_kept);
  EXPECT_EQ(m.count(SpringFamily::Skeleton), static_cast<int>(rep.atom_edges.size()));
  EXPECT_EQ(m.count(SpringFamily::Return), ns);
  // The same through model.json.
  const SpringModel back = model_from_json(model_to_json(m), "paper.json");
  EXPECT_EQ(back.damper_mode, DamperMode::AlongSpringEverywhere);
  EXPECT_EQ(back.clusters, 0);
  // Each of the paper's departures can be switched back on alone.
  HybridOptions ties = HybridOptions::paper();
  ties.ties_per_point = 2;
  EXPECT_GT(build_hybrid_model(surface, rep, ties).count(SpringFamily::Tie), r.spokes_kept);
  HybridOptions returns = HybridOptions::paper();
  returns.atom_return_springs = true;
  EXPECT_EQ(build_hybrid_model(surface, rep, returns).count(SpringFamily::Return),
            ns + static_cast<int>(rep.atoms.size()));
}

// Each surface point's atoms, from its spokes.
std::map<int, std::set<int>> atoms_of_points(const SpringModel& m) {
  std::map<int, std::set<int>> atoms_of;
  for (const Spring& s : m.springs)
    if (s.family == SpringFamily::Tie) atoms_of[s.points[1]].insert(s.points[0]);
  return atoms_of;
}

TEST(HybridModel, EverySurfacePointIsTiedToTwoAtomsByDefault) {
  const TriMesh surface = ellipsoid_surface();
  HybridReport r;
  const SpringModel m = build_hybrid_model(surface, ellipsoid_medial(), HybridOptions{}, &r);
  const int ns = surface.num_vertices();
  const std::map<int, std::set<int>> atoms_of = atoms_of_points(m);
  EXPECT_EQ(static_cast<int>(atoms_of.size()), ns);
  for (const auto& [v, a] : atoms_of) EXPECT_EQ(a.size(), 2u) << "surface point " << v;
  EXPECT_DOUBLE_EQ(r.tied_fraction, 1.0);
  // Skeleton bending: one 3-point spring per interior atom of a chain (more at junctions).
  int bending = 0;
  for (const Spring& s : m.springs) bending += s.family == SpringFamily::Skeleton && s.count == 3;
  EXPECT_GE(bending, static_cast<int>(ellipsoid_medial().atoms.size()) - 2);
  EXPECT_EQ(validate_model(m), "");
  EXPECT_GT(m.families[static_cast<int>(SpringFamily::Tie)].stiffness,
            10 * m.families[0].stiffness);
}

TEST(HybridModel, MoreTiesTieEachSurfacePointToItsNearestAtoms) {
  // --ties-per-point 6: six distinct atoms per point, the paper's spoke among them where it has
  // one, and the fill-in ties its nearest others.
  const TriMesh surface = ellipsoid_surface();
  HybridOptions o;
  o.ties_per_point = 6;
  const SpringModel m = build_hybrid_model(surface, ellipsoid_medial(), o);
  const int ns = surface.num_vertices();
  const std::map<int, std::set<int>> atoms_of = atoms_of_points(m);
  ASSERT_EQ(static_cast<int>(atoms_of.size()), ns);
  const std::vector<MedialAtom>& atoms = ellipsoid_medial().atoms;
  for (const auto& [v, tied] : atoms_of) {
    ASSERT_EQ(tied.size(), 6u) << "surface point " << v;
    // No untied atom is nearer than the farthest tied one, but for the paper's spoke (which
    // links by the spoke's end, not by distance).
    std::vector<double> tied_d, untied_d;
    for (int a = 0; a < static_cast<int>(atoms.size()); ++a)
      (tied.count(ns + a) ? tied_d : untied_d)
          .push_back((atoms[a].position - surface.vertices[v]).norm());
    std::sort(tied_d.begin(), tied_d.end());
    EXPECT_LE(tied_d[4], *std::min_element(untied_d.begin(), untied_d.end()) + 1e-12)
        << "surface point " << v;
  }
  EXPECT_EQ(validate_model(m), "");
  for (int bad : {-1, static_cast<int>(atoms.size()) + 1}) {
    o.ties_per_point = bad;
    EXPECT_THROW(build_hybrid_model(surface, ellipsoid_medial(), o), InputError) << bad;
  }
}

TEST(HybridModel, EachAtomsSpokesTurnAsOneCluster) {
  const TriMesh surface = ellipsoid_surface();
  const int ns = surface.num_vertices();
  const SpringModel m = build_hybrid_model(surface, ellipsoid_medial(), HybridOptions{});
  EXPECT_EQ(m.clusters, static_cast<int>(ellipsoid_medial().atoms.size()));
  for (const Spring& s : m.springs) {
    if (s.family == SpringFamily::Tie)
      EXPECT_EQ(s.cluster, s.points[0] - ns);  // the atom's cluster
    else
      EXPECT_EQ(s.cluster, -1) << family_name(s.family);
  }
  HybridOptions paper;
  paper.oriented_ties = false;
  const SpringModel plain = build_hybrid_model(surface, ellipsoid_medial(), paper);
  EXPECT_EQ(plain.clusters, 0);
  for (const Spring& s : plain.springs) EXPECT_EQ(s.cluster, -1);
}

TEST(HybridModel, ItsFileReadsBackSpringForSpringInOrder) {
  // Same order, same sums: a run from model.json is the run from memory, bit for bit.
  const SpringModel m =
      build_hybrid_model(ellipsoid_surface(), ellipsoid_medial(), HybridOptions{});
  const SpringModel back = model_from_json(model_to_json(m), "hybrid");
  ASSERT_EQ(back.springs.size(), m.springs.size());
  for (size_t k = 0; k < m.springs.size(); ++k) {
    EXPECT_EQ(back.springs[k].family, m.springs[k].family) << k;
    EXPECT_EQ(back.springs[k].points, m.springs[k].points) << k;
    EXPECT_EQ(back.springs[k].rest, m.springs[k].rest) << k;
    EXPECT_EQ(back.springs[k].cluster, m.springs[k].cluster) << k;
  }
}

TEST(HybridModel, BadMedialInputIsRefused) {
  const TriMesh surface = ellipsoid_surface();
  MedialRep empty;
  EXPECT_THROW(build_hybrid_model(surface, empty, HybridOptions{}), InputError);
  MedialRep bad = ellipsoid_medial();
  bad.atom_edges.push_back({0, 999});
  try {
    build_hybrid_model(surface, bad, HybridOptions{});
    FAIL() << "an atom edge to atom 999 was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("999"), std::string::npos) << e.what();
  }
  HybridOptions negative;
  negative.ties.stiffness = -1;
  EXPECT_THROW(build_hybrid_model(surface, ellipsoid_medial(), negative), InputError);
}

TEST(HybridModel, TheInteriorKeepsTheShapeUnderALargeForce) {
  // The paper's claim on a synthetic organ: the same push that the hybrid carries with little
  // change of volume makes the surface alone cave in.
  const TriMesh surface = ellipsoid_surface();
  const SpringModel hybrid = build_hybrid_model(surface, ellipsoid_medial(), HybridOptions{});
  const SpringModel alone = build_surface_model(surface);
  Scenario s = make_preset("global-force", hybrid);
  s.duration = 1.2;  // the force is fully on from 0.5 s
  auto lowest_volume = [&](const SpringModel& m) {
    Simulation sim(m, s.simulation);
    add_actions(sim, m, s);
    double lowest = 1;
    int inverted = 0;
    for (int k = 0; k < 1200; ++k) {
      sim.step();
      if (k % 100 == 99) {
        const ShapeMetrics sm = measure_shape(m, sim.state().x);
        lowest = std::min(lowest, sm.volume_ratio);
        inverted = std::max(inverted, sm.inverted_triangles);
      }
    }
    return std::make_pair(lowest, inverted);
  };
  const auto [vh, ih] = lowest_volume(hybrid);
  const auto [vs, is] = lowest_volume(alone);
  EXPECT_GT(vh, 0.9);
  EXPECT_LT(vs, vh - 0.1) << "surface-only " << vs << " hybrid " << vh;
  EXPECT_EQ(ih, 0);
  EXPECT_GT(is, 0);
}
