#include "medspring/api/tissue.hpp"

#include <cmath>
#include <nlohmann/json.hpp>

#include "medspring/core/error.hpp"
#include "medspring/core/json_read.hpp"
#include "medspring/interact/interaction.hpp"
#include "medspring/medial/medial_io.hpp"
#include "medspring/model/model_io.hpp"
#include "medspring/model/surface_model.hpp"
#include "medspring/pipeline/job_support.hpp"
#include "medspring/segment/segment_volume.hpp"

namespace medspring {

namespace {

constexpr double kMm = 1e-3;  // m per mm

void require_finite(const Vec3& v, const std::string& what) {
  if (!v.allFinite()) throw InputError(what, "expected three finite numbers");
}

void require_positive(double v, const std::string& what, const char* unit) {
  if (!(v > 0) || !std::isfinite(v))
    throw InputError(what, std::string("expected a positive length in ") + unit);
}

}  // namespace

SimulationOptions simulation_preset(const std::string& name) {
  SimulationOptions o;
  o.dt = 1e-3;
  if (name == "realtime") {
    o.solver.kind = SolverKind::Projective;
    o.solver.iterations = 10;
    o.solver.tolerance = 5e-6;
  } else if (name == "accurate") {
    o.solver.kind = SolverKind::Projective;
    o.solver.global_step = GlobalStep::Direct;
    o.solver.iterations = 20;
  } else if (name == "implicit") {
    o.solver.kind = SolverKind::ImplicitEuler;
  } else {
    throw InputError("preset \"" + name + "\"", "expected realtime, accurate or implicit");
  }
  return o;
}

SpringModel model_from_image(const ImageF& image, const Vec3& seed_lps_mm,
                             const ImageModelOptions& options) {
  require_finite(seed_lps_mm, "seed_lps_mm");
  if (options.vertices < 0) throw InputError("vertices", "expected 0 (the balloon's own) or more");
  SegmentOptions so = default_segment_options(image.geometry);
  so.output_vertices = options.vertices;
  so.balloon.progress = false;
  const SegmentResult seg = segment_from_seed(image, seed_lps_mm, so);
  if (options.surface_only) return build_surface_model(seg.surface, options.hybrid.surface);
  const MedialRep medial = build_medial(seg.mask, &seg.surface, options.medial);
  return build_hybrid_model(seg.surface, medial, options.hybrid);
}

SpringModel model_from_files(const std::string& surface_path, const std::string& medial_path,
                             const HybridOptions& options) {
  const TriMesh surface = read_closed_surface(surface_path);
  if (medial_path.empty()) return build_surface_model(surface, options.surface);
  const MedialRep medial = medial_from_json(json::read_file(medial_path), medial_path);
  return build_hybrid_model(surface, medial, options);
}

Tissue::Tissue(SpringModel model, const SimulationOptions& options)
    : m_model(std::make_unique<SpringModel>(std::move(model))) {
  require_valid_model(*m_model, "model");
  if (m_model->surface_points <= 0) throw InputError("model", "has no surface points");
  m_sim = std::make_unique<Simulation>(*m_model, options);
}

Tissue Tissue::load(const std::string& model_path, const std::string& preset) {
  return Tissue(read_model(model_path), simulation_preset(preset));
}

Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> Tissue::positions_mm() const {
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> p(points(), 3);
  positions_mm(p.data(), static_cast<size_t>(p.size()));
  return p;
}

namespace {

template <class T>
void copy_mm(const Eigen::VectorXd& x, T* out, size_t count) {
  if (!out || count != static_cast<size_t>(x.size()))
    throw InputError("positions", "expected room for " + std::to_string(x.size()) +
                                      " numbers (3 per point), got " +
                                      std::to_string(out ? count : 0));
  for (Eigen::Index k = 0; k < x.size(); ++k) out[k] = static_cast<T>(x[k] / kMm);
}

}  // namespace

void Tissue::positions_mm(double* out, size_t count) const {
  copy_mm(m_sim->state().x, out, count);
}

void Tissue::positions_mm(float* out, size_t count) const {
  copy_mm(m_sim->state().x, out, count);
}

std::vector<int> Tissue::surface_patch(const Vec3& at_mm, double radius_mm,
                                       const char* what) const {
  require_finite(at_mm, std::string(what) + " position");
  if (!(radius_mm >= 0) || !std::isfinite(radius_mm))
    throw InputError(std::string(what) + " radius", "expected a length >= 0 in mm");
  const Eigen::VectorXd& x = m_sim->state().x;
  const int nearest = nearest_surface_point(*m_model, x, kMm * at_mm);
  return surface_points_around(*m_model, x, nearest, kMm * radius_mm);
}

int Tissue::add(Tool t) {
  m_sim->add(t.interaction);
  const int id = m_next_id++;
  m_tools.emplace(id, std::move(t));
  return id;
}

int Tissue::grasp(const Vec3& at_mm, double radius_mm) {
  Tool t;
  const std::vector<int> points = surface_patch(at_mm, radius_mm, "grasp");
  for (int p : points) t.grasped_centroid += m_sim->state().x.segment<3>(3 * p);
  t.grasped_centroid /= static_cast<double>(points.size());
  // The jaws close at the next step, on the points where they are now (Grasp's own rule).
  t.interaction = std::make_shared<Grasp>(points, Path{{0.0}, {Vec3::Zero()}}, time_s(), 1e300);
  return add(std::move(t));
}

int Tissue::push(const Vec3& at_mm, double radius_mm, const Vec3& force_n) {
  require_finite(force_n, "push force");
  Tool t;
  t.interaction = std::make_shared<RegionForce>(surface_patch(at_mm, radius_mm, "push"), force_n,
                                                time_s(), 1e300, 0.0);
  return add(std::move(t));
}

int Tissue::probe(const Vec3& center_mm, double radius_mm) {
  require_finite(center_mm, "probe centre");
  require_positive(radius_mm, "probe radius", "mm");
  Tool t;
  t.interaction =
      std::make_shared<Probe>(Path{{0.0}, {kMm * center_mm}}, kMm * radius_mm, time_s(), 1e300);
  return add(std::move(t));
}

Tissue::Tool& Tissue::tool(int id, const char* what) {
  return const_cast<Tool&>(static_cast<const Tissue*>(this)->tool(id, what));
}

const Tissue::Tool& Tissue::tool(int id, const char* what) const {
  const auto it = m_tools.find(id);
  if (it == m_tools.end()) {
    std::string ids;
    for (const auto& [k, t] : m_tools) ids += (ids.empty() ? "" : ", ") + std::to_string(k);
    throw InputError(std::string(what) + " " + std::to_string(id),
                     "is not a tool on this tissue (" +
                         (ids.empty() ? std::string("it has none") : "its tools: " + ids) + ")");
  }
  return it->second;
}

void Tissue::move_tool(int id, const Vec3& position_mm) {
  Tool& t = tool(id, "tool");
  require_finite(position_mm, "tool " + std::to_string(id) + " position");
  if (auto* g = dynamic_cast<Grasp*>(t.interaction.get())) {
    g->steer(kMm * position_mm - t.grasped_centroid);
  } else if (auto* p = dynamic_cast<Probe*>(t.interaction.get())) {
    p->steer(kMm * position_mm);
  } else {
    throw InputError("tool " + std::to_string(id),
                     "is a push, which does not move; set its force instead");
  }
}

void Tissue::set_force(int id, const Vec3& force_n) {
  Tool& t = tool(id, "tool");
  require_finite(force_n, "tool " + std::to_string(id) + " force");
  if (std::string(t.interaction->kind()) != "force")
    throw InputError("tool " + std::to_string(id), "is not a push; only a push has a force to set");
  auto replaced =
      std::make_shared<RegionForce>(t.interaction->points(), force_n, time_s(), 1e300, 0.0);
  m_sim->remove(t.interaction.get());
  m_sim->add(replaced);
  t.interaction = replaced;
}

void Tissue::remove_tool(int id) {
  Tool& t = tool(id, "tool");
  m_sim->remove(t.interaction.get());
  m_tools.erase(id);
}

Vec3 Tissue::tool_force_n(int id) const {
  return tool(id, "tool").interaction->reaction();
}

std::vector<int> Tissue::tools() const {
  std::vector<int> ids;
  for (const auto& [k, t] : m_tools) ids.push_back(k);
  return ids;
}

void Tissue::step(int steps) {
  if (steps < 0) throw InputError("steps " + std::to_string(steps), "expected 0 or more");
  if (!m_failure.empty()) throw SimulationError(m_failure + "; reset() the tissue to go on");
  for (int k = 0; k < steps; ++k) {
    try {
      m_sim->step();
    } catch (const SimulationError& e) {
      m_failure = e.what();
      throw;
    }
  }
}

void Tissue::reset() {
  m_tools.clear();
  m_sim = std::make_unique<Simulation>(*m_model, m_sim->options());
  m_failure.clear();
}

}  // namespace medspring
