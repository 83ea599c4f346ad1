#include "medspring/validate/validate.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include "medspring/core/error.hpp"
#include "medspring/core/log.hpp"
#include "medspring/core/plot.hpp"
#include "medspring/fem/fem_model.hpp"
#include "medspring/fem/statics.hpp"
#include "medspring/mesh/self_intersection.hpp"
#include "medspring/model/spring_forces.hpp"
#include "medspring/scenario/scenario.hpp"
#include "medspring/tune/tune.hpp"

namespace medspring {

SpringModel surface_only_of(const SpringModel& hybrid) {
  const int m = hybrid.surface_points;
  SpringModel s;
  s.rest_positions = hybrid.rest_positions.head(3 * m);
  s.mass = hybrid.mass.head(m);
  s.point_damping = hybrid.point_damping.head(m);
  s.damper_mode = hybrid.damper_mode;
  s.families = hybrid.families;
  s.surface_points = m;
  s.surface_faces = hybrid.surface_faces;
  for (const Spring& sp : hybrid.springs) {
    if (sp.cluster >= 0 || is_interior(sp.family)) continue;
    bool on_surface = true;
    for (int k = 0; k < sp.count; ++k) on_surface = on_surface && sp.points[k] < m;
    if (on_surface) s.springs.push_back(sp);
  }
  return s;
}

SpringModel without_return_springs(const SpringModel& model) {
  SpringModel s = model;
  s.springs.erase(
      std::remove_if(s.springs.begin(), s.springs.end(),
                     [](const Spring& sp) { return sp.family == SpringFamily::Return; }),
      s.springs.end());
  return s;
}

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// The model's surface split into finer triangles in their own planes (the shape stays the
// same), the original points first; each point's parents: the original points it
// interpolates, with weights.
struct RefinedSurface {
  std::vector<Vec3> points;
  std::vector<Face> faces;
  std::vector<std::vector<std::pair<int, double>>> parents;
};

// Splits the `marked` faces of `r` in four (red), and closes the mesh around them (green): a
// face with two or three split edges is split in four too, one with a single split edge in
// two. Each edge's midpoint is made once, its parents the average of its ends'.
void split_faces(RefinedSurface& r, std::vector<char> marked) {
  std::set<std::pair<int, int>> split;
  const auto mark = [&](const Face& f) {
    for (int k = 0; k < 3; ++k) split.insert(std::minmax(f[k], f[(k + 1) % 3]));
  };
  for (size_t i = 0; i < r.faces.size(); ++i)
    if (marked[i]) mark(r.faces[i]);
  for (bool changed = true; changed;) {
    changed = false;
    for (size_t i = 0; i < r.faces.size(); ++i) {
      if (marked[i]) continue;
      int count = 0;
      for (int k = 0; k < 3; ++k)
        count += split.count(std::minmax(r.faces[i][k], r.faces[i][(k + 1) % 3])) > 0;
      if (count >= 2) {
        marked[i] = 1;
        mark(r.faces[i]);
        changed = true;
      }
    }
  }
  std::map<std::pair<int, int>, int> midpoint;
  auto mid = [&](int a, int b) {
    const auto key = std::minmax(a, b);
    auto it = midpoint.find(key);
    if (it != midpoint.end()) return it->second;
    const int id = static_cast<int>(r.points.size());
    r.points.push_back(0.5 * (r.points[a] + r.points[b]));
    std::map<int, double> w;
    for (const auto& [p, x] : r.parents[a]) w[p] += 0.5 * x;
    for (const auto& [p, x] : r.parents[b]) w[p] += 0.5 * x;
    r.parents.emplace_back(w.begin(), w.end());
    midpoint.emplace(key, id);
    return id;
  };
  std::vector<Face> next;
  next.reserve(4 * r.faces.size());
  for (size_t i = 0; i < r.faces.size(); ++i) {
    const Face& f = r.faces[i];
    if (marked[i]) {
      const int ab = mid(f[0], f[1]), bc = mid(f[1], f[2]), ca = mid(f[2], f[0]);
      next.push_back({f[0], ab, ca});
      next.push_back({ab, f[1], bc});
      next.push_back({ca, bc, f[2]});
      next.push_back({ab, bc, ca});
      continue;
    }
    int k = 0;
    while (k < 3 && !split.count(std::minmax(f[k], f[(k + 1) % 3]))) ++k;
    if (k == 3) {
      next.push_back(f);
      continue;
    }
    const int c = mid(f[k], f[(k + 1) % 3]);  // the one split edge: halves, same winding
    next.push_back({f[k], c, f[(k + 2) % 3]});
    next.push_back({c, f[(k + 1) % 3], f[(k + 2) % 3]});
  }
  r.faces = std::move(next);
}

RefinedSurface refine_surface(const SpringModel& model, int levels) {
  RefinedSurface r;
  const int m = model.surface_points;
  for (int i = 0; i < m; ++i) {
    r.points.push_back(model.rest_positions.segment<3>(3 * i));
    r.parents.push_back({{i, 1.0}});
  }
  r.faces = model.surface_faces;
  for (int level = 0; level < levels; ++level) split_faces(r, std::vector<char>(r.faces.size(), 1));
  return r;
}

// `levels` more splits of the faces with a corner within one of the balls (centre, radius in
// m), closed red-green. Each level's balls shrink by three of its edges, so the next level's
// faces stay clear of this one's halved (green) faces, which are not split again.
void refine_near(RefinedSurface& r, std::vector<std::pair<Vec3, double>> balls, int levels) {
  for (int level = 0; level < levels && !balls.empty(); ++level) {
    std::vector<char> marked(r.faces.size(), 0);
    double edge = 0;
    int count = 0;
    for (size_t i = 0; i < r.faces.size(); ++i) {
      const Face& f = r.faces[i];
      for (int k = 0; k < 3 && !marked[i]; ++k)
        for (const auto& [c, radius] : balls)
          if ((r.points[f[k]] - c).norm() <= radius) marked[i] = 1;
      if (!marked[i]) continue;
      for (int k = 0; k < 3; ++k) edge += (r.points[f[k]] - r.points[f[(k + 1) % 3]]).norm();
      count += 3;
    }
    split_faces(r, marked);
    for (auto& b : balls) b.second -= 3 * edge / std::max(1, count);
  }
}

// Each point's share of the surface: a third of its triangles' areas.
std::vector<double> vertex_areas(const std::vector<Vec3>& points, const std::vector<Face>& faces,
                                 size_t count) {
  std::vector<double> area(count, 0.0);
  for (const Face& f : faces) {
    const double A = 0.5 * (points[f[1]] - points[f[0]]).cross(points[f[2]] - points[f[0]]).norm();
    for (int k = 0; k < 3; ++k) area[f[k]] += A / 3;
  }
  return area;
}

// The bounding box's size of a model's surface points at rest.
Vec3 surface_extent(const SpringModel& m) {
  Vec3 lo, hi;
  rest_bounds(m, lo, hi, true);
  return hi - lo;
}

// A scenario's loads at its peak, on the surface points.
struct HeldGroup {
  std::vector<int> points;
  Vec3 offset = Vec3::Zero();  // m, at the full load
  // The region as a ball (m), where it is one: the FEM's surface is refined there.
  bool ball = false;
  Vec3 center = Vec3::Zero();
  double radius = 0;
};

// `g` with the ball of region `r` (a sphere or a pole's neighbourhood) in `model`.
void set_ball(HeldGroup& g, const SpringModel& model, const Region& r, const std::string& where) {
  if (r.kind == Region::Kind::Points) return;
  g.ball = true;
  g.center = 1e-3 * region_center_mm(model, r, where);
  g.radius = 1e-3 * r.radius_mm;
}
struct SurfaceLoads {
  std::string kind;         // the first tool's: "force", "grasp" or "probe"
  Eigen::VectorXd force;    // 3 m surface forces (N) at the full load
  std::vector<int> region;  // the first force's points, with its weights (for the push)
  std::vector<double> region_weights;
  Vec3 direction = Vec3::UnitZ();  // the first tool's direction of motion or force
  double full_load = 0;            // force (N) of the first force action
  std::vector<HeldGroup> grasps;   // grasps that move
  std::vector<HeldGroup> supports;
  std::vector<StaticSphere> probes;  // start and centre at the full load (m)
};

// A force action's loads into `l`, spread over its region by mass and weight; the first
// action's also as the region and direction the push is measured by.
void add_force(SurfaceLoads& l, const SpringModel& model, const Action& a, const std::string& where,
               bool first) {
  std::vector<double> w;
  const std::vector<int> pts = select_region(model, a.region, where, &w);
  double total = 0;
  for (size_t j = 0; j < pts.size(); ++j) total += model.mass[pts[j]] * w[j];
  for (size_t j = 0; j < pts.size(); ++j)
    l.force.segment<3>(3 * pts[j]) += a.force_n * (model.mass[pts[j]] * w[j] / total);
  if (!first) return;
  l.kind = "force";
  l.region = pts;
  for (size_t j = 0; j < pts.size(); ++j) l.region_weights.push_back(model.mass[pts[j]] * w[j]);
  l.direction = a.force_n.norm() > 0 ? Vec3(a.force_n.normalized()) : Vec3::UnitZ();
  l.full_load = a.force_n.norm();
}

// A grasp at its farthest offset into `l`: a support where it does not move (then false: it
// loads nothing).
bool add_grasp(SurfaceLoads& l, const SpringModel& model, const Action& a, const std::string& where,
               bool first) {
  HeldGroup g;
  g.points = select_region(model, a.region, where);
  set_ball(g, model, a.region, where);
  for (const Vec3& p : a.path_mm)
    if (1e-3 * p.norm() > g.offset.norm()) g.offset = 1e-3 * (p - a.path_mm.front());
  if (g.offset.norm() == 0) {
    l.supports.push_back(g);
    return false;
  }
  if (first) {
    l.kind = "grasp";
    l.direction = g.offset.normalized();
  }
  l.grasps.push_back(g);
  return true;
}

// A probe from its start to its farthest point into `l`.
void add_probe(SurfaceLoads& l, const Action& a, bool first) {
  StaticSphere s;
  s.radius = 1e-3 * a.radius_mm;
  s.start = s.center = 1e-3 * a.path_mm.front();
  for (const Vec3& p : a.path_mm)
    if ((1e-3 * p - s.start).norm() > (s.center - s.start).norm()) s.center = 1e-3 * p;
  if (first) {
    l.kind = "probe";
    l.direction =
        (s.center - s.start).norm() > 0 ? Vec3((s.center - s.start).normalized()) : Vec3::UnitY();
  }
  l.probes.push_back(s);
}

SurfaceLoads resolve_loads(const SpringModel& model, const Scenario& sc) {
  SurfaceLoads l;
  l.force = Eigen::VectorXd::Zero(3 * model.surface_points);
  bool first = true;
  for (size_t k = 0; k < sc.actions.size(); ++k) {
    const Action& a = sc.actions[k];
    const std::string where = "scenario " + sc.name + ", action " + std::to_string(k);
    if (a.type == Action::Type::Release) continue;
    bool loads = true;  // a grasp that does not move only holds
    if (a.type == Action::Type::Force)
      add_force(l, model, a, where, first);
    else if (a.type == Action::Type::Grasp)
      loads = add_grasp(l, model, a, where, first);
    else
      add_probe(l, a, first);
    if (loads) first = false;
  }
  if (l.kind.empty())
    throw InputError("scenario " + sc.name,
                     "has nothing that loads the organ (a force, a moving grasp or a probe)");
  return l;
}

// The static loads of one model at fraction f of the full load, continuing from fraction f0.
// `parents`: per loaded point, the surface points it interpolates (identity for spring models);
// `force`: 3n forces at the full load.
struct ModelLoads {
  Eigen::VectorXd force;
  std::vector<int> held;
  std::vector<Vec3> offset;   // at the full load
  std::vector<char> grasped;  // per held point: a grasp (else a support)
  std::vector<int> contact;
  std::vector<Face> contact_faces;
  std::vector<Face> self_contact;  // the FEM's boundary: it may not pass through itself
};

StaticLoads loads_at(const ModelLoads& ml, const SurfaceLoads& l, const Eigen::VectorXd& rest,
                     double f0, double f) {
  StaticLoads s;
  s.force = f * ml.force;
  if (f0 > 0) s.force_start = f0 * ml.force;
  s.fixed = ml.held;
  for (size_t k = 0; k < ml.held.size(); ++k)
    s.targets.push_back(Vec3(rest.segment<3>(3 * ml.held[k])) + f * ml.offset[k]);
  for (const StaticSphere& p : l.probes)
    s.spheres.push_back(
        {p.start + f0 * (p.center - p.start), p.start + f * (p.center - p.start), p.radius});
  s.contact_points = ml.contact;
  s.contact_faces = ml.contact_faces;
  s.self_contact.faces = ml.self_contact;
  return s;
}

// The points of each held group (grasps first, then the supports): the model's own, and on a
// finer surface (`area`: its points' shares of it, `model_area`: the model's points'), the
// points past the first m whose `parents` weigh most in the group's points, as many as make
// the group's area (the model's points' shares), so a finer mesh holds the same area as the
// model, not the same points. Without `area` (a spring model) only the model's points.
void add_held(ModelLoads& ml, const std::vector<std::vector<std::pair<int, double>>>& parents,
              const SurfaceLoads& l, int m, const std::vector<double>* area = nullptr,
              const std::vector<double>* model_area = nullptr) {
  std::vector<const HeldGroup*> groups;
  for (const HeldGroup& g : l.grasps) groups.push_back(&g);
  for (const HeldGroup& g : l.supports) groups.push_back(&g);
  std::vector<char> taken(parents.size(), 0);
  for (size_t k = 0; k < groups.size(); ++k) {
    const HeldGroup* g = groups[k];
    const bool grasp = k < l.grasps.size();
    std::vector<char> in(m, 0);
    double want = 0, have = 0;
    for (int i : g->points) {
      in[i] = 1;
      if (model_area) want += (*model_area)[i];
    }
    std::vector<std::pair<double, int>> candidates;  // (weight in the group, point)
    for (size_t p = 0; p < parents.size(); ++p) {
      if (taken[p]) continue;
      double w = 0;
      for (const auto& [q, x] : parents[p]) w += in[q] ? x : 0.0;
      if (w > 0) candidates.emplace_back(static_cast<int>(p) < m ? 2.0 : w, static_cast<int>(p));
    }
    // The model's own points first, then by weight; on a tie, by index (deterministic).
    std::sort(candidates.begin(), candidates.end(), [](const auto& x, const auto& y) {
      return x.first > y.first || (x.first == y.first && x.second < y.second);
    });
    for (const auto& [w, p] : candidates) {
      const double a = area ? (*area)[p] : 0.0;
      if (p >= m && std::abs(have + a - want) >= std::abs(have - want)) break;
      have += a;
      taken[p] = 1;
      ml.held.push_back(p);
      ml.offset.push_back(g->offset);
      ml.grasped.push_back(grasp);
    }
  }
}

ModelLoads spring_loads(const SpringModel& model, const SurfaceLoads& l) {
  const int m = model.surface_points;
  ModelLoads ml;
  ml.force = Eigen::VectorXd::Zero(3 * model.num_points());
  ml.force.head(3 * m) = l.force;
  std::vector<std::vector<std::pair<int, double>>> identity(m);
  for (int i = 0; i < m; ++i) identity[i] = {{i, 1.0}};
  add_held(ml, identity, l, m);
  for (int i = 0; i < m; ++i) ml.contact.push_back(i);
  ml.contact_faces = model.surface_faces;
  return ml;
}

ModelLoads fem_loads(const TetMesh& mesh, const RefinedSurface& rs, const SpringModel& model,
                     const SurfaceLoads& l) {
  const int m = model.surface_points;
  ModelLoads ml;
  // The spring loads as a traction: each point's force over its share of the surface's area,
  // linear over the triangles; integrated consistently over the FEM's boundary triangles.
  const std::vector<double> area =
      vertex_areas(rs.points, model.surface_faces, m);  // the first m are the model's
  std::vector<Vec3> traction(rs.points.size(), Vec3::Zero());
  for (size_t p = 0; p < rs.points.size(); ++p)
    for (const auto& [q, w] : rs.parents[p])
      traction[p] += w * Vec3(l.force.segment<3>(3 * q)) / area[q];
  ml.force = Eigen::VectorXd::Zero(3 * mesh.num_nodes());
  for (const Face& f : rs.faces) {
    const double A =
        0.5 * (rs.points[f[1]] - rs.points[f[0]]).cross(rs.points[f[2]] - rs.points[f[0]]).norm();
    for (int k = 0; k < 3; ++k)
      ml.force.segment<3>(3 * f[k]) +=
          A / 12 * (2 * traction[f[k]] + traction[f[(k + 1) % 3]] + traction[f[(k + 2) % 3]]);
  }
  const std::vector<double> fine_area = vertex_areas(rs.points, rs.faces, rs.points.size());
  add_held(ml, rs.parents, l, m, &fine_area, &area);
  for (size_t p = 0; p < rs.points.size(); ++p) ml.contact.push_back(static_cast<int>(p));
  ml.contact_faces = rs.faces;
  ml.self_contact = rs.faces;
  return ml;
}

// One model's state at each fraction, and how its load measure came out.
struct Chain {
  std::vector<Eigen::VectorXd> x;
  std::vector<double> load, displacement_mm;
  int iterations = 0;
  bool converged = true;  // at every fraction
};

double push_of(const SurfaceLoads& l, const Eigen::VectorXd& x, const Eigen::VectorXd& rest) {
  double d = 0, w = 0;
  for (size_t k = 0; k < l.region.size(); ++k) {
    const int i = l.region[k];
    d += l.region_weights[k] * (x.segment<3>(3 * i) - rest.segment<3>(3 * i)).dot(l.direction);
    w += l.region_weights[k];
  }
  return d / w;
}

// `warm`: a start near the equilibrium at the first fraction (that of a slightly stiffer or
// softer model), solved from in one increment at that load rather than loaded up from rest.
constexpr int kSelfContactIterations = 3000;  // Newton iterations of a solve with self-contact

Chain solve_chain(const StaticEnergy& e, const Eigen::VectorXd& rest, const ModelLoads& ml,
                  const SurfaceLoads& l, const std::vector<double>& fractions,
                  const std::string& name, const Eigen::VectorXd* warm = nullptr) {
  Chain c;
  Eigen::VectorXd x = warm ? *warm : rest;
  double f0 = warm ? fractions.front() : 0.0;
  for (double f : fractions) {
    StaticOptions o;
    o.load_steps = f0 == 0 ? 4 : f0 == f ? 1 : 2;
    // A surface pressing on itself takes many short steps: the self-contact cuts a step short
    // where a pair closes in.
    if (!ml.self_contact.empty()) o.max_total_iterations = kSelfContactIterations;
    if (warm) {
      // A warm start that does not converge soon is not worth more: the caller loads up from rest.
      o.max_total_iterations = 30;
      o.warn = false;
    }
    const StaticResult r = solve_static(e, loads_at(ml, l, rest, f0, f), x, o, name);
    if (!r.converged && !warm)
      logger().warn("{}: not converged at {:.0f}% of the load (residual {:.1e})", name, 100 * f,
                    r.residual);
    c.converged = c.converged && r.converged;
    c.iterations += r.iterations;
    x = r.x;
    c.x.push_back(x);
    if (l.kind == "force") {
      c.load.push_back(f * l.full_load);
      c.displacement_mm.push_back(1e3 * push_of(l, x, rest));
    } else if (l.kind == "grasp") {
      Vec3 held = Vec3::Zero();
      for (size_t k = 0; k < ml.held.size(); ++k)
        if (ml.grasped[k]) held += r.reactions[k];
      c.load.push_back(-held.dot(l.direction));
      c.displacement_mm.push_back(1e3 * f * l.grasps.front().offset.norm());
    } else {
      c.load.push_back(-r.contact_force.dot(l.direction));
      c.displacement_mm.push_back(1e3 * f *
                                  (l.probes.front().center - l.probes.front().start).norm());
    }
    f0 = f;
  }
  return c;
}

// `model` with every spring but the return springs (the surroundings) `factor` times as stiff.
SpringModel organ_scaled(const SpringModel& model, double factor) {
  SpringModel s = model;
  for (int f = 0; f < kSpringFamilies; ++f)
    if (static_cast<SpringFamily>(f) != SpringFamily::Return)
      scale_family(s, static_cast<SpringFamily>(f), factor);
  return s;
}

nlohmann::json score_json(const ModelScore& s) {
  return {{"rms_error_mm", s.rms_error_mm},
          {"rms_error_rel", s.rms_error_rel},
          {"max_error_mm", s.max_error_mm},
          {"max_error_rel", s.max_error_rel},
          {"self_intersections", s.self_intersections},
          {"volume_change", s.volume_change},
          {"load", s.load},
          {"displacement_mm", s.displacement_mm}};
}

// Pairs of triangles of the surface `faces` that cross at x (its first points' positions).
int crossings(const Eigen::VectorXd& x, const std::vector<Face>& faces, size_t points) {
  TriMesh t;
  t.faces = faces;
  for (size_t i = 0; i < points; ++i) t.vertices.push_back(x.segment<3>(3 * i));
  return count_self_intersections(t);
}

// The checks on validate_against_fem's inputs; returns the calibration fraction's index.
int check_validation_inputs(const SpringModel& hybrid_in, const SpringModel& surface_in,
                            const ValidateOptions& o) {
  require_valid_model(hybrid_in, "--model");
  require_valid_model(surface_in, "--surface-only");
  if (hybrid_in.surface_points != surface_in.surface_points ||
      hybrid_in.surface_faces != surface_in.surface_faces ||
      (hybrid_in.rest_positions.head(3 * hybrid_in.surface_points) -
       surface_in.rest_positions.head(3 * surface_in.surface_points))
              .cwiseAbs()
              .maxCoeff() > 1e-9)
    throw InputError("--surface-only",
                     "must have the hybrid model's surface (the same points and triangles)");
  if (const int n =
          crossings(hybrid_in.rest_positions, hybrid_in.surface_faces, hybrid_in.surface_points);
      n > 0)
    throw InputError("--model", "its surface crosses or folds onto itself at rest (" +
                                    std::to_string(n) +
                                    " face pairs): the FEM's self-contact cannot start from it; "
                                    "build it from a surface free of them (segment opens folds)");
  if (o.fractions.empty() || !std::is_sorted(o.fractions.begin(), o.fractions.end()) ||
      o.fractions.front() <= 0 || o.fractions.back() > 1)
    throw InputError("--fractions", "expected ascending load fractions in (0, 1]");
  const auto cal = std::find_if(o.fractions.begin(), o.fractions.end(), [&](double f) {
    return std::abs(f - o.calibration_fraction) < 1e-12;
  });
  if (cal == o.fractions.end())
    throw InputError("--calibrate-at", "must be one of the load fractions");
  if (o.refine < 0 || o.refine > 3)
    throw InputError("--refine", "expected 0 to 3 subdivisions of the surface");
  if (o.refine_local < 0 || o.refine_local > 3)
    throw InputError("--refine-local", "expected 0 to 3 more subdivisions near the tools");
  if (!(o.push_fraction > 0) || !std::isfinite(o.push_fraction))
    throw InputError("--push", "expected a positive share of the organ's height");
  if (!(o.min_push_fraction >= 0) || o.min_push_fraction > o.push_fraction)
    throw InputError("--min-push", "expected a share of the height from 0 to --push's");
  return static_cast<int>(cal - o.fractions.begin());
}

// The FEM's surface: the model's refined `o.refine` times, and finer still where a tool acts on
// a small region: around each probe's path (what it touches and the dent's rim) and each grasp's
// region (its grasp and the stretch around it).
RefinedSurface fem_surface(const SpringModel& hybrid, const std::vector<SurfaceLoads>& loads,
                           const ValidateOptions& o, double& edge) {
  RefinedSurface rs = refine_surface(hybrid, o.refine);
  edge = 0;
  for (const Face& f : rs.faces) edge += (rs.points[f[0]] - rs.points[f[1]]).norm();
  edge /= std::max<size_t>(1, rs.faces.size());
  std::vector<std::pair<Vec3, double>> tool_balls;
  for (const SurfaceLoads& l : loads) {
    for (const StaticSphere& p : l.probes)
      tool_balls.push_back({p.start, (p.center - p.start).norm() + 2 * p.radius});
    for (const HeldGroup& g : l.grasps)
      if (g.ball) tool_balls.push_back({g.center, g.radius + g.offset.norm()});
  }
  refine_near(rs, tool_balls, o.refine_local);
  return rs;
}

// TetGen inside the refined surface (its mean edge `edge`), its points kept as the first nodes.
TetMesh fem_mesh(const RefinedSurface& rs, double edge, const ValidateOptions& o) {
  TetgenOptions to;
  to.max_radius_edge = o.max_radius_edge;
  to.min_dihedral_deg = o.min_dihedral_deg;
  to.split_boundary = false;  // the refined surface is the boundary, so loads map exactly
  to.max_volume = edge * edge * edge / (6 * std::sqrt(2.0));  // a regular tet of the surface's edge
  return tetrahedralize(rs.points, rs.faces, to, "the model's surface");
}

// The support under the FEM: the patch's springs per unit area, interpolated over its finer
// boundary like the loads, on every node where that is not zero.
AnchoredEnergy with_foundation(const FemModel& solid, const RefinedSurface& rs,
                               const SpringModel& hybrid, const OrganSupport& support,
                               std::vector<double>& node_stiffness) {
  const int m = hybrid.surface_points;
  std::vector<int> f_points;
  std::vector<double> f_k;
  std::vector<Vec3> f_anchor;
  const std::vector<double> coarse_area = vertex_areas(rs.points, hybrid.surface_faces, m);
  const std::vector<double> fine_area = vertex_areas(rs.points, rs.faces, rs.points.size());
  node_stiffness.assign(solid.rest_positions().size() / 3, 0.0);
  for (size_t p = 0; p < rs.points.size(); ++p) {
    double kappa = 0;
    for (const auto& [q, w] : rs.parents[p]) kappa += w * support.stiffness[q] / coarse_area[q];
    if (!(kappa > 0)) continue;
    f_points.push_back(static_cast<int>(p));
    f_k.push_back(kappa * fine_area[p]);
    f_anchor.push_back(rs.points[p]);
    node_stiffness[p] = f_k.back();
  }
  return AnchoredEnergy(solid, f_points, f_k, f_anchor);
}

// A spring model standing on the support: its springs plus the patch's.
class SupportedSprings {
 public:
  SupportedSprings(const SpringModel& model, const OrganSupport& support)
      : m_springs(model),
        m_energy(m_springs, support.points, patch_stiffness(support),
                 patch_anchors(model, support)) {}
  const StaticEnergy& energy() const { return m_energy; }

 private:
  static std::vector<double> patch_stiffness(const OrganSupport& s) {
    std::vector<double> k;
    for (int i : s.points) k.push_back(s.stiffness[i]);
    return k;
  }
  static std::vector<Vec3> patch_anchors(const SpringModel& model, const OrganSupport& s) {
    std::vector<Vec3> a;
    for (int i : s.points) a.push_back(model.rest_positions.segment<3>(3 * i));
    return a;
  }
  SpringEnergy m_springs;
  AnchoredEnergy m_energy;
};

// The FEM side of a validation, shared by the calibration and every scenario.
struct FemReference {
  const TetMesh& mesh;
  const RefinedSurface& rs;
  const FemModel& solid;
  const AnchoredEnergy& energy;
  const Eigen::VectorXd& rest;
  double volume;
};

// The summary's "fem" and "models" sections.
void describe_setup(nlohmann::json& js, const ValidateOptions& o, const Lame& lame,
                    const FemReference& fem, const TetQuality& q, double mesh_seconds,
                    const SpringModel& hybrid, const SpringModel& surface,
                    const OrganSupport& support, const std::vector<double>& fem_support) {
  js["format"] = "medspring-validation";
  js["version"] = 1;
  js["fem"] = {{"material", material_name(o.material)},
               {"young_pa", o.young_pa},
               {"poisson", o.poisson},
               {"mu_pa", lame.mu},
               {"lambda_pa", lame.lambda},
               {"refine", o.refine},
               {"refine_local", o.refine_local},
               {"nodes", fem.mesh.num_nodes()},
               {"tets", fem.mesh.num_tets()},
               {"surface_triangles", fem.rs.faces.size()},
               {"max_radius_edge", q.max_radius_edge},
               {"min_dihedral_deg", q.min_dihedral_deg},
               {"max_dihedral_deg", q.max_dihedral_deg},
               {"mesh_seconds", mesh_seconds}};
  js["models"] = {
      {"surface_points", hybrid.surface_points},
      {"hybrid_points", hybrid.num_points()},
      {"hybrid_springs", hybrid.springs.size()},
      {"surface_only_springs", surface.springs.size()},
      {"hybrid_volume_modulus_pa", hybrid.volume_modulus},
      {"surface_only_volume_modulus_pa", surface.volume_modulus},
      {"surroundings",
       "an elastic patch under all three models; the spring models' return springs left out"}};
  double fem_total = 0;
  int fem_nodes = 0;
  for (double k : fem_support) {
    fem_total += k;
    fem_nodes += k > 0;
  }
  js["support"] = {{"pole", support.pole},
                   {"points", support.points.size()},
                   {"fem_nodes", fem_nodes},
                   {"area_mm2", 1e6 * support.area},
                   {"modulus_pa", support.modulus_pa},
                   {"stiffness_n_per_m", support.total},
                   {"fem_stiffness_n_per_m", fem_total}};
}

// The largest displacement (m) of the first m points of x from rest.
double peak_of(const Eigen::VectorXd& x, const Eigen::VectorXd& rest, int m) {
  double peak = 0;
  for (int i = 0; i < m; ++i)
    peak = std::max(peak, (x.segment<3>(3 * i) - rest.segment<3>(3 * i)).norm());
  return peak;
}

// Global-force as the FEM takes it: its loads and its state at each fraction.
struct GlobalForce {
  SurfaceLoads loads;
  ModelLoads fem_loads;
  Chain fem;
};

// `gf` times `factor`.
void scale_load(SurfaceLoads& gf, double factor) {
  gf.force *= factor;
  gf.full_load *= factor;
}

// The FEM's push (m) under `gf` at its full load, solved from rest; NaN where the solve does
// not converge.
double fem_push(const SurfaceLoads& gf, const FemReference& fem, const SpringModel& hybrid,
                const char* name) {
  const Chain c =
      solve_chain(fem.energy, fem.rest, fem_loads(fem.mesh, fem.rs, hybrid, gf), gf, {1.0}, name);
  return c.converged ? 1e-3 * c.displacement_mm.back() : std::nan("");
}

// Global-force's load on the FEM for a real push of `push_fraction` of the height: from the
// small-load stiffness (aimed short), then secant steps on log force against log push (the
// response softens as the organ tips on its bed), until within kPushTolerance of the target or
// the steps run out.
void size_global_force(SurfaceLoads& gf, const FemReference& fem, const SpringModel& hybrid,
                       const ValidateOptions& o) {
  constexpr int kSecantSteps = 4;
  constexpr double kPushTolerance = 0.05;
  const double height = surface_extent(hybrid).z(), target = o.push_fraction * height;
  scale_load(gf, 1e-3 / gf.full_load);  // a 1 mN load: the linear response
  double f_prev = gf.full_load, p_prev = fem_push(gf, fem, hybrid, "FEM, sizing global-force");
  if (!std::isfinite(p_prev))
    throw InputError("scenario global-force",
                     "the FEM does not reach equilibrium even under a 1 mN load");
  if (!(p_prev > 0))
    throw InputError("scenario global-force", "does not push the FEM's loaded region inward");
  // The first step aims short of the target: the response softens, and a load past it would
  // press the surface on itself, the slowest solve there is.
  constexpr double kFirstAim = 0.5;
  scale_load(gf, kFirstAim * target / p_prev);
  double slope = 1;
  for (int step = 0; step < kSecantSteps; ++step) {
    const double p = fem_push(gf, fem, hybrid, "FEM, sizing global-force");
    logger().info("validate: global-force {:.3g} N pushes the FEM {:.1f} mm (target {:.1f} mm)",
                  gf.full_load, 1e3 * p, 1e3 * target);
    if (!std::isfinite(p)) {  // unconverged: halfway back (in log) to the last that converged
      scale_load(gf, std::sqrt(f_prev / gf.full_load));
      continue;
    }
    if (!(p > 0) || std::abs(std::log(p / target)) < kPushTolerance) break;
    const double s = std::log(p / p_prev) / std::log(gf.full_load / f_prev);
    if (std::isfinite(s) && s > 0.1) slope = s;
    f_prev = gf.full_load;
    p_prev = p;
    scale_load(gf, std::exp(std::log(target / p) / slope));
  }
}

// Global-force, sized on the FEM (size_global_force), then solved at every fraction; where the
// FEM's real push at the full load falls short of the floor, the load rises by the shortfall and
// is solved again (twice at most). The target, the floor and the real push and peak go into
// js["global_force"].
GlobalForce global_force(SurfaceLoads gf, const FemReference& fem, const SpringModel& hybrid,
                         const ValidateOptions& o, nlohmann::json& js) {
  const double height = surface_extent(hybrid).z();
  size_global_force(gf, fem, hybrid, o);
  GlobalForce g{gf, fem_loads(fem.mesh, fem.rs, hybrid, gf), {}};
  constexpr int kRaises = 2;
  constexpr double kOverFloor = 1.02;  // a raise aims just past the floor
  int raises = 0;
  for (;; ++raises) {
    g.fem =
        solve_chain(fem.energy, fem.rest, g.fem_loads, g.loads, o.fractions, "FEM, global-force");
    const double push = 1e-3 * g.fem.displacement_mm.back();
    if (push >= o.min_push_fraction * height || raises == kRaises || !(push > 0)) break;
    const double factor = kOverFloor * o.min_push_fraction * height / push;
    logger().info(
        "validate: global-force's FEM push {:.1f} mm is under the floor ({:.0f}% of the "
        "height): the load rises x{:.3g}",
        1e3 * push, 100 * o.min_push_fraction, factor);
    scale_load(g.loads, factor);
    g.fem_loads.force *= factor;
  }
  const double push_mm = g.fem.displacement_mm.back();
  const double peak_mm = 1e3 * peak_of(g.fem.x.back(), fem.rest, hybrid.surface_points);
  js["global_force"] = {{"force_n", g.loads.full_load},
                        {"height_mm", 1e3 * height},
                        {"target_push_mm", 1e3 * o.push_fraction * height},
                        {"floor_push_mm", 1e3 * o.min_push_fraction * height},
                        {"push_mm", push_mm},
                        {"peak_mm", peak_mm},
                        {"raises", raises}};
  logger().info(
      "validate: global-force is {:.3g} N: the FEM's push {:.1f} mm ({:.0f}% of the height; "
      "target {:.0f}%, floor {:.0f}%), peak {:.1f} mm",
      g.loads.full_load, push_mm, 100 * push_mm / (1e3 * height), 100 * o.push_fraction,
      100 * o.min_push_fraction, peak_mm);
  return g;
}

// RMS distance (m) over the first m points of x's field from the FEM's at the same load.
double field_rms(const Eigen::VectorXd& x, const Eigen::VectorXd& rest,
                 const Eigen::VectorXd& fem_x, const Eigen::VectorXd& fem_rest, int m) {
  double sum = 0;
  for (int i = 0; i < m; ++i)
    sum += ((x.segment<3>(3 * i) - rest.segment<3>(3 * i)) -
            (fem_x.segment<3>(3 * i) - fem_rest.segment<3>(3 * i)))
               .squaredNorm();
  return std::sqrt(sum / m);
}

// The push matched with `shaped` (the second factor applied): its trials, the model, and
// its RMS distance from the FEM's surface field at the calibration load.
struct Calibrated {
  std::vector<ScaleTrial> trials;
  SpringModel model;
  Eigen::VectorXd x;          // the last trial's state
  double field_error_mm = 0;  // infinite where the solve did not converge (a buckled surface)
};
// `give_up`: a candidate of the second factor stops at its first unconverged solve (one
// that buckles would spend every trial on Newton's iteration limit), scoring infinity.
struct Unconverged {};

// One spring model's calibration to the FEM's push under global-force: its overall stiffness
// factor, and a second factor on the family that sets how far a local load spreads.
struct ModelCalibration {
  const SpringModel& base;
  const char* key;
  const SurfaceLoads& gf;
  const ValidateOptions& o;
  double target;                              // the FEM's push (mm) at the calibration load
  const Eigen::VectorXd& fem_at_calibration;  // the FEM's state there
  const Eigen::VectorXd& fem_rest;
  const OrganSupport& support;
  ModelLoads ml = spring_loads(base, gf);
  // The hybrid's spokes tie each surface point to the skeleton; the surface-only model's
  // angular springs bend its surface.
  SpringFamily shape_family =
      base.count(SpringFamily::Tie) > 0 ? SpringFamily::Tie : SpringFamily::Angular;
  bool has_family = base.count(shape_family) > 0;
  std::map<double, Calibrated> tried = {};  // by log10 of the second factor

  Calibrated calibrate_push(const SpringModel& shaped, bool give_up, double start,
                            const Eigen::VectorXd* warm) const;
  const Calibrated& at(double lg);
  double best_shape();
  void report(nlohmann::json& calibration, double best_lg);
};

// `warm`, if given: a state at the calibration load to start from (a nearby candidate's).
Calibrated ModelCalibration::calibrate_push(const SpringModel& shaped, bool give_up, double start,
                                            const Eigen::VectorXd* warm) const {
  Calibrated c;
  Eigen::VectorXd last;
  bool converged = true;
  std::vector<ScaleTrial> done;
  // Each trial starts from the last converged state, scaled to its stiffness (a linear
  // response moves as 1 / scale), a third of the Newton steps of loading up from rest.
  Eigen::VectorXd from = warm ? *warm : Eigen::VectorXd();
  double from_scale = start;
  try {
    c.trials = calibrate_scale(
        [&](double s) {
          const SpringModel scaled = organ_scaled(shaped, s);
          const SupportedSprings supported(scaled, support);
          const StaticEnergy& energy = supported.energy();
          const std::string name = std::string(key) + ", calibrating";
          Chain ch;
          if (from.size()) {
            const Eigen::VectorXd x0 =
                scaled.rest_positions + (from_scale / s) * (from - scaled.rest_positions);
            ch = solve_chain(energy, scaled.rest_positions, ml, gf, {o.calibration_fraction}, name,
                             &x0);
          }
          if (!from.size() || !ch.converged)
            ch = solve_chain(energy, scaled.rest_positions, ml, gf, {o.calibration_fraction}, name);
          last = ch.x.back();
          converged = ch.converged;
          if (converged) {
            from = last;
            from_scale = s;
          }
          done.push_back({s, ch.displacement_mm.back()});
          if (!converged && give_up) throw Unconverged{};
          return ch.displacement_mm.back();
        },
        0.995 * target, 1.005 * target, 12, start);
  } catch (const Unconverged&) {
    c.trials = done;
  }
  c.model = organ_scaled(shaped, c.trials.back().scale);
  c.x = last;
  c.field_error_mm = converged ? 1e3 * field_rms(last, c.model.rest_positions, fem_at_calibration,
                                                 fem_rest, base.surface_points)
                               : std::numeric_limits<double>::infinity();
  return c;
}

// The calibration with the second factor 10^lg, made once.
const Calibrated& ModelCalibration::at(double lg) {
  auto it = tried.find(lg);
  if (it != tried.end()) return it->second;
  SpringModel shaped = base;
  scale_family(shaped, shape_family, std::pow(10.0, lg));
  // The push's scale and state move smoothly with the second factor: start from the
  // nearest tried.
  double start = 1, nearest = 1e300;
  const Eigen::VectorXd* warm = nullptr;
  for (const auto& [other, cal] : tried)
    if (std::abs(other - lg) < nearest && std::isfinite(cal.field_error_mm)) {
      nearest = std::abs(other - lg);
      start = cal.trials.back().scale;
      warm = &cal.x;
    }
  return tried.emplace(lg, calibrate_push(shaped, lg != 0, start, warm)).first->second;
}

// log10 of the second factor: decades down from 1 while the field gets closer (else up, to
// 100), then golden-section steps within a decade of the best. A factor whose solve does not
// converge (a surface too soft to bend buckles) ends the walk that way. 0 where the shape is
// not fitted.
double ModelCalibration::best_shape() {
  double best_lg = 0;
  if (!(o.fit_shape && has_family)) return best_lg;
  for (int step : {-1, 1}) {
    for (int d = step; d >= -6 && d <= 2 && at(d).field_error_mm < at(best_lg).field_error_mm;
         d += step)
      best_lg = d;
    if (best_lg != 0) break;
  }
  double a = std::max(-6.0, best_lg - 1), b = std::min(2.0, best_lg + 1);
  const double g = (std::sqrt(5.0) - 1) / 2;
  double c = b - g * (b - a), d = a + g * (b - a);
  for (int it = 0; it < 4; ++it) {
    if (at(c).field_error_mm < at(d).field_error_mm) {
      b = d, d = c, c = b - g * (b - a);
    } else {
      a = c, c = d, d = a + g * (b - a);
    }
  }
  for (const auto& [lg, cal] : tried)
    if (cal.field_error_mm < at(best_lg).field_error_mm) best_lg = lg;
  return best_lg;
}

// The chosen calibration into the summary's calibration section, and the log.
void ModelCalibration::report(nlohmann::json& calibration, double best_lg) {
  const Calibrated& chosen = at(best_lg);
  nlohmann::json tj = nlohmann::json::array();
  for (const ScaleTrial& t : chosen.trials)
    tj.push_back({{"scale", t.scale}, {"push_mm", t.response}});
  calibration[key] = {{"scale", chosen.trials.back().scale}, {"trials", tj}};
  if (!(o.fit_shape && has_family)) {
    logger().info(
        "validate: {} calibrated to the FEM's {:.2f} mm push: stiffness x{:.3g} ({} trials)", key,
        target, chosen.trials.back().scale, chosen.trials.size());
    return;
  }
  nlohmann::json fits = nlohmann::json::array();
  for (const auto& [lg, cal] : tried)
    fits.push_back({{"factor", std::pow(10.0, lg)},
                    {"scale", cal.trials.back().scale},
                    {"converged", std::isfinite(cal.field_error_mm)},
                    {"field_rms_error_mm", std::isfinite(cal.field_error_mm)
                                               ? nlohmann::json(cal.field_error_mm)
                                               : nlohmann::json()}});
  calibration[key]["shape"] = {{"family", family_name(shape_family)},
                               {"factor", std::pow(10.0, best_lg)},
                               {"field_rms_error_mm", chosen.field_error_mm},
                               {"fits", fits}};
  logger().info(
      "validate: {} calibrated to the FEM's {:.2f} mm push: stiffness x{:.3g}, its {} springs "
      "x{:.3g} more "
      "(field {:.2f} mm RMS from the FEM's; {} fits)",
      key, target, chosen.trials.back().scale, family_name(shape_family), std::pow(10.0, best_lg),
      chosen.field_error_mm, tried.size());
}

// Each spring model's calibration, on `support`, to the FEM's push `target` under global-force
// `gf` at the calibration fraction (the FEM's state there `fem_at_calibration`), into
// `calibration`; `converged`: both chosen calibrations' solves converged.
std::array<SpringModel, 2> calibrate_models(const SpringModel& hybrid, const SpringModel& surface,
                                            const SurfaceLoads& gf,
                                            const Eigen::VectorXd& fem_at_calibration,
                                            double target, const Eigen::VectorXd& fem_rest,
                                            const OrganSupport& support, const ValidateOptions& o,
                                            nlohmann::json& calibration, bool& converged) {
  std::array<SpringModel, 2> tuned;
  calibration = {{"scenario", "global-force"},
                 {"fraction", o.calibration_fraction},
                 {"load_n", o.calibration_fraction * gf.full_load},
                 {"fem_push_mm", target}};
  for (int k = 0; k < 2; ++k) {
    ModelCalibration cal{k == 0 ? hybrid : surface,
                         kValidatedModels[k + 1],
                         gf,
                         o,
                         target,
                         fem_at_calibration,
                         fem_rest,
                         support};
    const double best_lg = cal.best_shape();
    tuned[k] = cal.at(best_lg).model;
    cal.report(calibration, best_lg);
    const bool ok = std::isfinite(cal.at(best_lg).field_error_mm);
    calibration[kValidatedModels[k + 1]]["converged"] = ok;
    if (!ok)
      logger().warn("validate: {}'s calibration did not converge at the calibration load",
                    kValidatedModels[k + 1]);
    converged = converged && ok;
  }
  return tuned;
}

// The three models' scores at fraction j: the FEM's volume change, load and push; each tuned
// model's distance from the FEM's surface field; whether each surface crosses itself. `peak`:
// the FEM's largest surface displacement.
std::array<ModelScore, 3> score_fraction(const FemReference& fem, const Chain& cf,
                                         const std::array<SpringModel, 2>& tuned,
                                         const std::array<Chain, 2>& cs, size_t j, int m,
                                         double& peak) {
  std::array<ModelScore, 3> s;
  peak = peak_of(cf.x[j], fem.rest, m);
  s[0].volume_change = fem.solid.volume(cf.x[j]) / fem.volume - 1;
  s[0].load = cf.load[j];
  s[0].displacement_mm = cf.displacement_mm[j];
  s[0].self_intersections = crossings(cf.x[j], fem.rs.faces, fem.rs.points.size());
  for (int k = 0; k < 2; ++k) {
    const SpringModel& mk = tuned[k];
    const Eigen::VectorXd& x = cs[k].x[j];
    double sum = 0, worst = 0;
    for (int i = 0; i < m; ++i) {
      const double e = ((x.segment<3>(3 * i) - mk.rest_positions.segment<3>(3 * i)) -
                        (cf.x[j].segment<3>(3 * i) - fem.rest.segment<3>(3 * i)))
                           .norm();
      sum += e * e;
      worst = std::max(worst, e);
    }
    ModelScore& sc = s[k + 1];
    sc.rms_error_mm = 1e3 * std::sqrt(sum / m);
    sc.rms_error_rel = peak > 0 ? 1e-3 * sc.rms_error_mm / peak : 0;
    sc.max_error_mm = 1e3 * worst;
    sc.max_error_rel = peak > 0 ? worst / peak : 0;
    sc.volume_change = enclosed_volume(mk, x) / enclosed_volume(mk, mk.rest_positions) - 1;
    sc.load = cs[k].load[j];
    sc.displacement_mm = cs[k].displacement_mm[j];
    sc.self_intersections = crossings(x, mk.surface_faces, m);
  }
  return s;
}

// One scenario's summary: its scores at the full load and by fraction, the solves' iterations
// and convergence, and how it was held.
nlohmann::json scenario_json(const ScenarioValidation& sv, const SurfaceLoads& l, const Chain& cf,
                             const std::array<Chain, 2>& cs, const ModelLoads& fem_held,
                             const SpringModel& hybrid, double seconds) {
  nlohmann::json sj = {
      {"load_kind", l.kind},
      {"peak_fem_mm", sv.peak_fem_mm.back()},
      {"seconds", seconds},
      {"newton_iterations",
       {{"fem", cf.iterations}, {"hybrid", cs[0].iterations}, {"surface_only", cs[1].iterations}}},
      {"converged",
       {{"fem", cf.converged}, {"hybrid", cs[0].converged}, {"surface_only", cs[1].converged}}}};
  if (!fem_held.held.empty())
    sj["held"] = {{"model_points", spring_loads(hybrid, l).held.size()},
                  {"fem_nodes", fem_held.held.size()}};
  if (sv.grasp_area_mm2[0] > 0)
    sj["grasp_area_mm2"] = {{"fem", sv.grasp_area_mm2[0]},
                            {"hybrid", sv.grasp_area_mm2[1]},
                            {"surface_only", sv.grasp_area_mm2[2]}};
  nlohmann::json crossed;
  for (int k = 0; k < 3; ++k) {
    bool any = false;
    for (const auto& per_model : sv.scores) any = any || per_model[k].self_intersections > 0;
    crossed[kValidatedModels[k]] = any;
  }
  sj["self_intersecting"] = crossed;
  for (int k = 0; k < 3; ++k) sj[kValidatedModels[k]] = score_json(sv.scores.back()[k]);
  nlohmann::json byf = nlohmann::json::array();
  for (size_t j = 0; j < sv.fractions.size(); ++j) {
    nlohmann::json fj = {{"fraction", sv.fractions[j]}, {"peak_fem_mm", sv.peak_fem_mm[j]}};
    for (int k = 0; k < 3; ++k) fj[kValidatedModels[k]] = score_json(sv.scores[j][k]);
    byf.push_back(fj);
  }
  sj["by_fraction"] = byf;
  return sj;
}

// One scenario: the FEM's chain `cf` under `fem_held` and the two tuned models' at each
// fraction, scored against the FEM; its summary into js["scenarios"].
// The area (mm^2) each model's moving grasps hold: the spring models' points' and the FEM's
// nodes' shares of their surfaces; zeros where nothing is grasped.
std::array<double, 3> grasp_areas(const FemReference& fem, const SpringModel& hybrid,
                                  const SurfaceLoads& l, const ModelLoads& fem_held) {
  std::array<double, 3> a{};
  if (l.grasps.empty()) return a;
  const int m = hybrid.surface_points;
  const std::vector<double> coarse = vertex_areas(fem.rs.points, hybrid.surface_faces, m);
  const std::vector<double> fine = vertex_areas(fem.rs.points, fem.rs.faces, fem.rs.points.size());
  const ModelLoads springs = spring_loads(hybrid, l);
  for (size_t k = 0; k < springs.held.size(); ++k)
    if (springs.grasped[k]) a[1] += 1e6 * coarse[springs.held[k]];
  a[2] = a[1];  // the same surface
  for (size_t k = 0; k < fem_held.held.size(); ++k)
    if (fem_held.grasped[k]) a[0] += 1e6 * fine[fem_held.held[k]];
  return a;
}

// Warnings for what a scenario's figures should not be read without: an unconverged solve, a
// surface that passes through itself.
void warn_about(const ScenarioValidation& sv) {
  for (int k = 0; k < 3; ++k) {
    if (!sv.converged[k])
      logger().warn("validate: {}: the {} did not converge at every load", sv.name,
                    kValidatedModels[k]);
    int worst = 0;
    for (const auto& per_model : sv.scores)
      worst = std::max(worst, per_model[k].self_intersections);
    if (worst > 0)
      logger().warn(
          "validate: {}: the {}'s surface passes through itself ({} crossing triangle "
          "pairs at worst); scored and flagged",
          sv.name, kValidatedModels[k], worst);
  }
}

ScenarioValidation validate_scenario(const std::string& name, const SurfaceLoads& l,
                                     const FemReference& fem, const ModelLoads& fem_held,
                                     const Chain& cf, const std::array<SpringModel, 2>& tuned,
                                     const SpringModel& hybrid, const OrganSupport& support,
                                     const ValidateOptions& o, Clock::time_point t_sc,
                                     nlohmann::json& js) {
  const int m = hybrid.surface_points;
  ScenarioValidation sv;
  sv.name = name;
  sv.load_kind = l.kind;
  sv.fractions = o.fractions;
  std::array<Chain, 2> cs;
  for (int k = 0; k < 2; ++k)
    cs[k] = solve_chain(SupportedSprings(tuned[k], support).energy(), tuned[k].rest_positions,
                        spring_loads(tuned[k], l), l, o.fractions,
                        std::string(kValidatedModels[k + 1]) + ", " + name);
  sv.converged = {cf.converged, cs[0].converged, cs[1].converged};
  sv.grasp_area_mm2 = grasp_areas(fem, hybrid, l, fem_held);
  for (size_t j = 0; j < o.fractions.size(); ++j) {
    double peak = 0;
    sv.scores.push_back(score_fraction(fem, cf, tuned, cs, j, m, peak));
    sv.peak_fem_mm.push_back(1e3 * peak);
  }
  for (int k = 0; k < 2; ++k)
    for (int i = 0; i < m; ++i)
      sv.model_displacement[k].push_back(cs[k].x.back().segment<3>(3 * i) -
                                         tuned[k].rest_positions.segment<3>(3 * i));
  sv.fem_displacement.resize(fem.mesh.num_nodes());
  for (int i = 0; i < fem.mesh.num_nodes(); ++i)
    sv.fem_displacement[i] = cf.x.back().segment<3>(3 * i) - fem.rest.segment<3>(3 * i);
  js["scenarios"][name] = scenario_json(sv, l, cf, cs, fem_held, hybrid, seconds_since(t_sc));
  warn_about(sv);
  logger().info(
      "validate: {}: peak FEM displacement {:.2f} mm; RMS error hybrid {:.1f}%, surface-only "
      "{:.1f}%; volume change "
      "FEM {:+.2f}%, hybrid {:+.2f}%, surface-only {:+.2f}% ({:.1f} s)",
      name, sv.peak_fem_mm.back(), 100 * sv.scores.back()[1].rms_error_rel,
      100 * sv.scores.back()[2].rms_error_rel, 100 * sv.scores.back()[0].volume_change,
      100 * sv.scores.back()[1].volume_change, 100 * sv.scores.back()[2].volume_change,
      seconds_since(t_sc));
  return sv;
}

}  // namespace

OrganSupport organ_support(const SpringModel& model, const ValidateOptions& o) {
  if (!(o.support_radius > 0) || !std::isfinite(o.support_radius))
    throw InputError("--support-radius", "expected a positive share of the organ's largest extent");
  if (!(o.support_young_ratio > 0) || !std::isfinite(o.support_young_ratio))
    throw InputError(
        "--support-modulus",
        "expected a positive ratio of the surroundings' Young's modulus to the organ's");
  static_cast<void>(lame_from_young(o.young_pa, o.poisson, "--E/--nu"));  // checks E and nu
  OrganSupport s;
  s.pole = o.support_pole;
  Region r;
  r.kind = Region::Kind::Pole;
  r.pole = o.support_pole;
  r.radius_mm = o.support_radius * 1e3 * surface_extent(model).maxCoeff();
  s.points = select_region(model, r, "--support-pole " + o.support_pole);
  if (s.points.size() < 3)
    throw InputError("--support-radius", "the support patch holds " +
                                             std::to_string(s.points.size()) +
                                             " surface points; it needs at least three");
  const int m = model.surface_points;
  std::vector<Vec3> rest(m);
  for (int i = 0; i < m; ++i) rest[i] = model.rest_positions.segment<3>(3 * i);
  const std::vector<double> area = vertex_areas(rest, model.surface_faces, m);
  for (int i : s.points) s.area += area[i];
  // A rigid circular punch of radius a on an elastic half-space: 2 E a / (1 - nu^2).
  s.modulus_pa = o.support_young_ratio * o.young_pa;
  s.total = 2 * s.modulus_pa * std::sqrt(s.area / M_PI) / (1 - o.poisson * o.poisson);
  s.stiffness.assign(m, 0.0);
  for (int i : s.points) s.stiffness[i] = s.total * area[i] / s.area;
  return s;
}

ValidationResult validate_against_fem(const SpringModel& hybrid_in, const SpringModel& surface_in,
                                      const ValidateOptions& o) {
  const auto t0 = Clock::now();
  const int cal_index = check_validation_inputs(hybrid_in, surface_in, o);
  const Lame lame = lame_from_young(o.young_pa, o.poisson, "--E/--nu");
  // A volume term stands for the tissue's bulk modulus: it takes the FEM's, K = lambda + 2 mu / 3.
  // The models' own surroundings (return springs, the atoms' too) give way to the shared patch.
  SpringModel hybrid = without_return_springs(hybrid_in);
  SpringModel surface = without_return_springs(surface_in);
  for (SpringModel* model : {&hybrid, &surface})
    if (model->volume_modulus > 0) set_volume_modulus(*model, lame.lambda + 2 * lame.mu / 3);
  const int m = hybrid.surface_points;
  ValidationResult result;
  result.support = organ_support(hybrid, o);
  const auto resolve = [&](const std::string& name) {
    const auto& presets = preset_names();
    const Scenario sc = std::find(presets.begin(), presets.end(), name) != presets.end()
                            ? make_preset(name, hybrid_in, 0.0)
                            : load_scenario(name, hybrid_in);
    return resolve_loads(hybrid, sc);
  };
  // Every scenario resolved before the long work, so a bad one fails at once.
  std::vector<SurfaceLoads> scenario_loads;
  for (const std::string& name : o.scenarios) scenario_loads.push_back(resolve(name));
  auto t_mesh = Clock::now();
  double edge = 0;
  const RefinedSurface rs = fem_surface(hybrid, scenario_loads, o, edge);
  result.fem_mesh = fem_mesh(rs, edge, o);
  result.surface_points.assign(rs.points.begin(), rs.points.begin() + m);
  result.surface_faces = hybrid.surface_faces;
  const TetMesh& mesh = result.fem_mesh;
  logger().info(
      "validate: FEM mesh of {} nodes, {} tets (surface {} points, refined {}x, {}x more near the "
      "tools: {} triangles) in {:.1f} s",
      mesh.num_nodes(), mesh.num_tets(), m, o.refine, o.refine_local, rs.faces.size(),
      seconds_since(t_mesh));
  FemModel fem_solid(mesh, o.material, lame, "FEM mesh");
  fem_solid.set_threads(o.threads);
  const Eigen::VectorXd fem_rest = fem_solid.rest_positions();
  const AnchoredEnergy fem_energy =
      with_foundation(fem_solid, rs, hybrid, result.support, result.fem_support_stiffness);
  const FemReference fem{mesh, rs, fem_solid, fem_energy, fem_rest, fem_solid.volume(fem_rest)};
  nlohmann::json& js = result.summary;
  describe_setup(js, o, lame, fem, tet_quality(mesh), seconds_since(t_mesh), hybrid, surface,
                 result.support, result.fem_support_stiffness);

  // Calibration: each spring model's overall stiffness factor to the FEM's push at one fraction.
  const GlobalForce gf = global_force(resolve("global-force"), fem, hybrid, o, js);
  result.calibration_converged = true;
  const std::array<SpringModel, 2> tuned = calibrate_models(
      hybrid, surface, gf.loads, gf.fem.x[cal_index], gf.fem.displacement_mm[cal_index], fem_rest,
      result.support, o, js["calibration"], result.calibration_converged);

  // Each scenario: the three models at each fraction, scored against the FEM.
  for (size_t s = 0; s < o.scenarios.size(); ++s) {
    const std::string& name = o.scenarios[s];
    const auto t_sc = Clock::now();
    const bool is_gf = name == "global-force";
    const SurfaceLoads& l = is_gf ? gf.loads : scenario_loads[s];
    const ModelLoads fem_held = is_gf ? gf.fem_loads : fem_loads(mesh, rs, hybrid, l);
    const Chain cf =
        is_gf ? gf.fem
              : solve_chain(fem_energy, fem_rest, fem_held, l, o.fractions, "FEM, " + name);
    result.scenarios.push_back(
        validate_scenario(name, l, fem, fem_held, cf, tuned, hybrid, result.support, o, t_sc, js));
  }
  js["seconds"] = seconds_since(t0);
  return result;
}

std::string validation_csv(const ValidationResult& r) {
  std::ostringstream out;
  out.precision(9);
  out << "scenario,fraction,model,load,displacement_mm,rms_error_mm,rms_error_rel,max_error_mm,"
         "volume_change,peak_fem_mm,max_error_rel,self_intersections\n";
  for (const ScenarioValidation& s : r.scenarios)
    for (size_t j = 0; j < s.fractions.size(); ++j)
      for (int k = 0; k < 3; ++k) {
        const ModelScore& m = s.scores[j][k];
        out << s.name << ',' << s.fractions[j] << ',' << kValidatedModels[k] << ',' << m.load << ','
            << m.displacement_mm << ',' << m.rms_error_mm << ',' << m.rms_error_rel << ','
            << m.max_error_mm << ',' << m.volume_change << ',' << s.peak_fem_mm[j] << ','
            << m.max_error_rel << ',' << m.self_intersections << '\n';
      }
  return out.str();
}

RgbImage force_displacement_plot(const ScenarioValidation& s) {
  const std::array<std::array<std::uint8_t, 3>, 3> colors{
      {{30, 30, 30}, {40, 90, 200}, {230, 140, 20}}};
  std::vector<PlotSeries> series;
  for (int k = 0; k < 3; ++k) {
    PlotSeries p;
    p.color = colors[k];
    p.label = std::array<const char*, 3>{"FEM", "hybrid", "surface-only"}[k];
    p.points.push_back({0.0, 0.0});
    for (size_t j = 0; j < s.fractions.size(); ++j)
      p.points.push_back({s.scores[j][k].displacement_mm, s.scores[j][k].load});
    series.push_back(p);
  }
  return plot_lines(series, {s.name + ": the load against the displacement where it acts",
                             "displacement (mm)", "load (N on the tool or region)"});
}

}  // namespace medspring
