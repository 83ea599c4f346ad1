#include "medspring/hybrid/hybrid_model.hpp"

#include <algorithm>
#include <cmath>

#include "medspring/core/error.hpp"
#include "medspring/mesh/point_index.hpp"

namespace medspring {

nlohmann::json HybridReport::to_json() const {
  nlohmann::json by_family = nlohmann::json::object();
  for (int f = 0; f < kSpringFamilies; ++f)
    by_family[family_name(static_cast<SpringFamily>(f))] = springs[f];
  return {{"surface_points", surface_points},
          {"atoms", atoms},
          {"points", surface_points + atoms},
          {"springs", by_family},
          {"spokes", spokes},
          {"spokes_kept", spokes_kept},
          {"spokes_dropped_taken", spokes_dropped_taken},
          {"spokes_dropped_missed", spokes_dropped_missed},
          {"fill_in_ties", fill_in_ties},
          {"tied_fraction", tied_fraction},
          {"mean_tie_gap_mm", mean_tie_gap_mm},
          {"max_tie_gap_mm", max_tie_gap_mm},
          {"volume_modulus_pa", volume_modulus_pa},
          {"rest_volume_ml", rest_volume_ml}};
}

HybridOptions HybridOptions::paper() {
  HybridOptions o;
  o.ties_per_point = 0;
  o.oriented_ties = false;
  o.skeleton_bending = false;
  o.volume_modulus = 0;
  o.atom_return_springs = false;
  o.surface.damper_mode = DamperMode::AlongSpringEverywhere;
  return o;
}

namespace {

void check_options(const MedialRep& medial, const HybridOptions& o) {
  if (medial.atoms.empty()) throw InputError("medial representation", "has no atoms");
  if (!(o.interior_mass_fraction >= 0 && o.interior_mass_fraction < 1))
    throw InputError("interior mass fraction", "expected a value in [0, 1)");
  for (const auto* f : {&o.skeleton, &o.ties})
    if (!(f->stiffness >= 0) || !(f->damping >= 0) || !std::isfinite(f->stiffness) ||
        !std::isfinite(f->damping))
      throw InputError("interior spring parameters", "expected finite stiffness and damping >= 0");
  if (!(o.volume_modulus >= 0) || !std::isfinite(o.volume_modulus))
    throw InputError("bulk modulus (--bulk-modulus)",
                     "is " + std::to_string(o.volume_modulus) +
                         "; expected a finite value >= 0 Pa (0: no volume term)");
  const int atoms = static_cast<int>(medial.atoms.size());
  if (o.ties_per_point < 0 || o.ties_per_point > atoms)
    throw InputError("ties per point (--ties-per-point)",
                     "is " + std::to_string(o.ties_per_point) + "; expected 0 to the " +
                         std::to_string(atoms) + " atoms (0: the paper's spokes only)");
  for (const auto& e : medial.atom_edges)
    if (e[0] < 0 || e[0] >= atoms || e[1] < 0 || e[1] >= atoms || e[0] == e[1])
      throw InputError("medial representation",
                       "an atom edge (" + std::to_string(e[0]) + ", " + std::to_string(e[1]) +
                           ") refers to no atom pair of " + std::to_string(atoms));
}

// The atoms as mass points after the surface's, weighed by cross-section (r^2).
void add_atoms(SpringModel& m, const MedialRep& medial, const HybridOptions& o) {
  const int ns = m.surface_points, atoms = static_cast<int>(medial.atoms.size());
  double r2 = 0;
  for (const MedialAtom& a : medial.atoms) r2 += a.radius * a.radius;
  const double interior_mass = o.surface.total_mass_kg * o.interior_mass_fraction;
  m.rest_positions.conservativeResize(3 * (ns + atoms));
  m.mass.conservativeResize(ns + atoms);
  m.point_damping.conservativeResize(ns + atoms);
  const double light =
      1e-3 * o.surface.total_mass_kg / ns;  // with no interior mass, atoms still need some
  for (int a = 0; a < atoms; ++a) {
    const MedialAtom& atom = medial.atoms[a];
    m.rest_positions.segment<3>(3 * (ns + a)) = o.surface.mesh_units_to_m * atom.position;
    const double share = r2 > 0 ? atom.radius * atom.radius / r2 : 1.0 / atoms;
    m.mass[ns + a] = std::max(light, interior_mass * share);
    m.point_damping[ns + a] = o.surface.point_damping_per_s * m.mass[ns + a];
  }
}

void add_pair(SpringModel& m, int i, int j, SpringFamily family, const FamilyParameters& p) {
  m.springs.push_back(
      make_spring({{i, 1.0}, {j, -1.0}}, Vec3::Zero(), family, p, m.rest_positions));
}

// The paper's rule: each spoke becomes a tie from its atom to the surface point nearest its
// implied boundary, first come first served. Returns the atom whose spoke reached each surface
// point (-1: none).
std::vector<int> link_spokes(SpringModel& m, const TriMesh& surface, const MedialRep& medial,
                             const HybridOptions& o, HybridReport& r) {
  const int ns = m.surface_points;
  const PointIndex index(surface.vertices);
  std::vector<int> spoke_atom(ns, -1);
  double gap_sum = 0;
  for (int a = 0; a < static_cast<int>(medial.atoms.size()); ++a)
    for (const Spoke& sp : medial.atoms[a].spokes) {
      ++r.spokes;
      if (!sp.hit) {
        ++r.spokes_dropped_missed;
        continue;
      }
      const int v = index.nearest(sp.boundary);
      if (v < 0 || spoke_atom[v] >= 0) {
        ++r.spokes_dropped_taken;
        continue;
      }
      spoke_atom[v] = a;
      ++r.spokes_kept;
      const double gap = (surface.vertices[v] - sp.boundary).norm();
      gap_sum += gap;
      r.max_tie_gap_mm = std::max(r.max_tie_gap_mm, gap);
      add_pair(m, ns + a, v, SpringFamily::Tie, o.ties);
    }
  if (r.spokes_kept == 0)
    throw InputError("medial representation",
                     "no spoke reaches the surface; expected spokes ending on it");
  r.mean_tie_gap_mm = gap_sum / r.spokes_kept;
  return spoke_atom;
}

// ties_per_point: every surface point tied to its nearest atoms, its paper spoke counting as
// one.
void add_fill_in_ties(SpringModel& m, const TriMesh& surface, const MedialRep& medial,
                      const std::vector<int>& spoke_atom, const HybridOptions& o, HybridReport& r) {
  const int ns = m.surface_points;
  int tied = r.spokes_kept;
  if (o.ties_per_point > 0) {
    std::vector<Vec3> atom_positions;
    for (const MedialAtom& atom : medial.atoms) atom_positions.push_back(atom.position);
    const PointIndex atom_index(atom_positions);
    for (int v = 0; v < ns; ++v) {
      if (spoke_atom[v] < 0) ++tied;
      int have = spoke_atom[v] >= 0 ? 1 : 0;
      for (int a : atom_index.nearest(surface.vertices[v], o.ties_per_point + 1)) {
        if (have >= o.ties_per_point) break;
        if (a == spoke_atom[v]) continue;
        add_pair(m, ns + a, v, SpringFamily::Tie, o.ties);
        ++r.fill_in_ties;
        ++have;
      }
    }
  }
  r.tied_fraction = static_cast<double>(tied) / ns;
}

// skeleton_bending: each atom tied to the midpoint of each pair of its skeleton neighbours.
void add_skeleton_bending(SpringModel& m, const MedialRep& medial, const HybridOptions& o) {
  const int ns = m.surface_points, atoms = static_cast<int>(medial.atoms.size());
  std::vector<std::vector<int>> neighbours(atoms);
  for (const auto& e : medial.atom_edges) {
    neighbours[e[0]].push_back(e[1]);
    neighbours[e[1]].push_back(e[0]);
  }
  for (int a = 0; a < atoms; ++a)
    for (size_t p = 0; p < neighbours[a].size(); ++p)
      for (size_t q = p + 1; q < neighbours[a].size(); ++q)
        m.springs.push_back(make_spring(
            {{ns + a, 1.0}, {ns + neighbours[a][p], -0.5}, {ns + neighbours[a][q], -0.5}},
            Vec3::Zero(), SpringFamily::Skeleton, o.skeleton, m.rest_positions));
}

// Atom return springs, the ties' clusters, the springs grouped by family, the interior's
// nominal parameters and the volume term.
void finish_model(SpringModel& m, int atoms, const HybridOptions& o, HybridReport& r) {
  const int ns = m.surface_points;
  if (o.atom_return_springs)
    for (int a = ns; a < ns + atoms; ++a)
      m.springs.push_back(make_spring({{a, 1.0}}, -m.rest_positions.segment<3>(3 * a),
                                      SpringFamily::Return, o.surface.return_springs,
                                      m.rest_positions));
  if (o.oriented_ties) {
    m.clusters = atoms;
    for (Spring& sp : m.springs)
      if (sp.family == SpringFamily::Tie) sp.cluster = sp.points[0] - ns;  // atom first
  }
  // Springs grouped by family, as model.json stores them, so a model read back from its file
  // sums its forces in the same order and steps bit for bit the same.
  std::stable_sort(m.springs.begin(), m.springs.end(), [](const Spring& a, const Spring& b) {
    return static_cast<int>(a.family) < static_cast<int>(b.family);
  });
  m.families[static_cast<int>(SpringFamily::Skeleton)] = o.skeleton;
  m.families[static_cast<int>(SpringFamily::Tie)] = o.ties;
  for (int f = 0; f < kSpringFamilies; ++f) r.springs[f] = m.count(static_cast<SpringFamily>(f));
  set_volume_modulus(m, o.volume_modulus);
  r.volume_modulus_pa = m.volume_modulus;
  r.rest_volume_ml = m.rest_volume * 1e6;
}

}  // namespace

SpringModel build_hybrid_model(const TriMesh& surface, const MedialRep& medial,
                               const HybridOptions& o, HybridReport* report) {
  check_options(medial, o);
  SurfaceModelOptions so = o.surface;
  so.total_mass_kg = o.surface.total_mass_kg * (1.0 - o.interior_mass_fraction);
  SpringModel m = build_surface_model(surface, so);
  add_atoms(m, medial, o);
  HybridReport r;
  r.surface_points = m.surface_points;
  r.atoms = static_cast<int>(medial.atoms.size());
  // Skeleton edges first, then the spokes' ties, then the rest: the order the springs were
  // always made in, which the family sort keeps within each family.
  for (const auto& e : medial.atom_edges)
    add_pair(m, m.surface_points + e[0], m.surface_points + e[1], SpringFamily::Skeleton,
             o.skeleton);
  const std::vector<int> spoke_atom = link_spokes(m, surface, medial, o, r);
  add_fill_in_ties(m, surface, medial, spoke_atom, o, r);
  if (o.skeleton_bending) add_skeleton_bending(m, medial, o);
  finish_model(m, r.atoms, o, r);
  require_valid_model(m, "hybrid model");
  if (report) *report = r;
  return m;
}

}  // namespace medspring
