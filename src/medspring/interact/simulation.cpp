#include "medspring/interact/simulation.hpp"

#include <algorithm>
#include <cmath>

#include "medspring/core/error.hpp"
#include "medspring/core/exact_json.hpp"
#include "medspring/core/log.hpp"
#include "medspring/model/spring_forces.hpp"

namespace medspring {

Simulation::Simulation(const SpringModel& model, const SimulationOptions& options)
    : m_model(model),
      m_options(options),
      m_solver(make_solver(model, options.solver)),
      m_state(rest_state(model)) {
  if (!(options.dt > 0) || !std::isfinite(options.dt))
    throw InputError("dt", "expected a positive time step in seconds");
  Vec3 lo, hi;
  rest_bounds(model, lo, hi);
  m_size = std::max((hi - lo).norm(), 1e-6);
  if (options.solver.kind == SolverKind::SymplecticEuler) {
    m_stable_step = stable_step_bound(model);
    if (options.dt > m_stable_step) {
      // Split each step up front rather than let it blow up first, into as few equal
      // substeps as the bound allows (not the next power of two: up to twice the work).
      const double parts = std::ceil(options.dt / m_stable_step * (1 + 1e-12));
      m_base_parts =
          static_cast<int>(std::min(parts, static_cast<double>(1 << options.max_halvings)));
      logger().warn(
          "symplectic Euler: dt = {:.3g} s exceeds this model's stable step {:.3g} s; each step "
          "runs as {} substeps "
          "(the implicit and projective solvers need none)",
          options.dt, m_stable_step, m_base_parts);
    }
  }
}

void Simulation::remove(const Interaction* tool) {
  m_tools.erase(std::remove_if(m_tools.begin(), m_tools.end(),
                               [tool](const auto& t) { return t.get() == tool; }),
                m_tools.end());
}

Vec3 Simulation::tool_force() const {
  Vec3 f = Vec3::Zero();
  for (const auto& t : m_tools) f += t->reaction();
  return f;
}

void Simulation::reset_budget() {
  m_budget = kinetic_energy(m_model, m_state.v) + elastic_energy(m_model, m_state.x);
  m_budget_valid = true;
}

Simulation::StepCheck Simulation::check_step(const Eigen::VectorXd& force,
                                             const Eigen::VectorXd& x_before) const {
  // One pass over the points: the step's checks run at haptic rates, and on small organs
  // separate passes cost as much as a solver iteration.
  StepCheck c;
  const int n = m_model.num_points();
  const double* x = m_state.x.data();
  const double* v = m_state.v.data();
  const double* rest = m_model.rest_positions.data();
  const bool forced = force.size() == m_state.x.size();
  double sum = 0, max_disp = 0, work = 0, kinetic = 0;
  for (int i = 0; i < n; ++i) {
    double v2 = 0;
    for (int k = 3 * i; k < 3 * i + 3; ++k) {
      sum += x[k] + v[k];  // NaN or infinite if any term is
      max_disp = std::max(max_disp, std::abs(x[k] - rest[k]));
      if (forced) work += force[k] * (x[k] - x_before[k]);
      v2 += v[k] * v[k];
    }
    kinetic += 0.5 * m_model.mass[i] * v2;
  }
  c.finite = std::isfinite(sum);
  c.max_displacement = max_disp;
  c.work = work;
  c.kinetic_energy = kinetic;
  return c;
}

bool Simulation::substep(double dt, StepInfo& info) {
  // Members, so that a step at haptic rates allocates nothing: assignment reuses their storage.
  SimState& before = m_before;
  before = m_state;
  const double budget_before = m_budget;
  const int n = m_model.num_points();
  StepLoads& loads = m_loads;
  loads.force.setZero(3 * n);
  loads.fixed.clear();
  loads.targets.clear();
  if (m_options.gravity != Vec3::Zero())
    for (int i = 0; i < n; ++i)
      loads.force.segment<3>(3 * i) += m_model.mass[i] * m_options.gravity;
  const double t_end = m_state.time + dt;
  for (const auto& tool : m_tools) tool->apply(m_model, m_state, t_end, loads);
  const StepInfo s = m_solver->step(m_state, loads, dt);

  // Blow-up: non-finite numbers, a point flung far beyond the organ, or kinetic energy beyond
  // all the energy the tissue has ever received (dampers only take it away; an unstable step
  // makes it up). Kinetic energy is cheap; the elastic part is >= 0 and is left out.
  bool ok = m_state.x.allFinite() && m_state.v.allFinite();
  if (ok) {
    for (const auto& tool : m_tools) tool->after_step(m_model, before, m_state, dt);
    const StepCheck c = check_step(loads.force, before.x);
    m_budget += std::abs(c.work);
    for (const auto& tool : m_tools) m_budget += std::abs(tool->work());
    m_kinetic_energy = c.kinetic_energy;
    ok = c.finite && c.max_displacement < 10 * m_size &&
         c.kinetic_energy <= m_options.blowup_factor * m_budget + 1e-12;
  }
  if (!ok) {
    m_state = before;
    m_budget = budget_before;
    return false;
  }
  info.iterations += s.iterations;
  info.linear_iterations += s.linear_iterations;
  info.factorizations += s.factorizations;
  return true;
}

StepReport Simulation::step() {
  if (!m_budget_valid) reset_budget();
  StepReport report;
  const double t0 = m_state.time;
  const double target = t0 + m_options.dt;
  // Start at the substep level that worked last time (after a quiet spell, try one coarser);
  // on failure roll back and redo the step as twice as many substeps.
  if (m_level > 0 && ++m_calm_steps >= 100) {
    --m_level;
    m_calm_steps = 0;
  }
  for (int level = m_level; level <= m_options.max_halvings; ++level) {
    const int parts = m_base_parts << level;
    const double h = m_options.dt / parts;
    bool ok = true;
    // A single substep rolls itself back; several need the step's start.
    if (parts > 1) m_step_start = m_state;
    const double budget = m_budget;
    StepInfo info;
    for (int k = 0; k < parts && ok; ++k) ok = substep(h, info);
    if (ok) {
      m_state.time = target;  // no drift from summing substeps
      report.substeps = parts;
      report.solver = info;
      if (level > m_level) {
        ++m_recovered;
        m_calm_steps = 0;
        // Warn on the first few and then every hundredth, so a long run's log stays readable.
        if (m_recovered <= 3 || m_recovered % 100 == 0)
          logger().warn(
              "t = {:.4f} s: step unstable at dt = {:.3g} s (NaN or energy blow-up); rolled back "
              "and went on with "
              "{} substeps of {:.3g} s ({} steps recovered so far)",
              t0, m_options.dt / (m_base_parts << m_level), parts, h, m_recovered);
      }
      m_level = level;
      report.kinetic_energy = m_kinetic_energy;
      return report;
    }
    if (parts > 1) m_state = m_step_start;
    m_budget = budget;
  }
  throw SimulationError(
      "simulation unstable at t = " + std::to_string(t0) + " s even with steps of " +
      std::to_string(m_options.dt / (m_base_parts << m_options.max_halvings)) +
      " s; lower the stiffness or the step, or use the implicit or projective solver");
}

nlohmann::json Simulation::save_state() const {
  nlohmann::json tools = nlohmann::json::array();
  for (const auto& t : m_tools) tools.push_back(t->save_state());
  nlohmann::json j = {{"x", exact::array(m_state.x)},        {"v", exact::array(m_state.v)},
                      {"time", exact::number(m_state.time)}, {"recovered_steps", m_recovered},
                      {"base_parts", m_base_parts},          {"level", m_level},
                      {"calm_steps", m_calm_steps},          {"budget", exact::number(m_budget)},
                      {"budget_valid", m_budget_valid},      {"tools", tools}};
  if (m_state.acceleration.size() > 0) j["acceleration"] = exact::array(m_state.acceleration);
  if (m_state.earlier_acceleration.size() > 0)
    j["earlier_acceleration"] = exact::array(m_state.earlier_acceleration);
  if (m_state.cluster_rotations.size() > 0)
    j["cluster_rotations"] = exact::array(m_state.cluster_rotations);
  return j;
}

void Simulation::restore_state(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object()) throw InputError(where, "expected the simulation's state (an object)");
  for (const char* key : {"x", "v", "time", "recovered_steps", "base_parts", "level", "calm_steps",
                          "budget", "budget_valid", "tools"})
    if (!j.contains(key)) throw InputError(where, std::string("has no \"") + key + "\"");
  const long n3 = 3L * m_model.num_points();
  SimState s;
  s.x = exact::read_vector(j["x"], where + ".x", n3);
  s.v = exact::read_vector(j["v"], where + ".v", n3);
  s.time = exact::read_number(j["time"], where + ".time");
  // The projective solver's first guess (SimState::acceleration and earlier_acceleration) and
  // its clusters' rotations: absent before its first steps.
  if (j.contains("acceleration"))
    s.acceleration = exact::read_vector(j["acceleration"], where + ".acceleration", n3);
  if (j.contains("earlier_acceleration"))
    s.earlier_acceleration =
        exact::read_vector(j["earlier_acceleration"], where + ".earlier_acceleration", n3);
  // "frame_rotations": the same, in checkpoints written before the clusters' name.
  const char* rotations = j.contains("cluster_rotations") || !j.contains("frame_rotations")
                              ? "cluster_rotations"
                              : "frame_rotations";
  if (j.contains(rotations))
    s.cluster_rotations =
        exact::read_vector(j[rotations], where + "." + rotations, 4L * m_model.clusters);
  auto whole = [&](const char* key, int lo, int hi) {
    const nlohmann::json& v = j[key];
    if (!v.is_number_integer() || v.get<long long>() < lo || v.get<long long>() > hi)
      throw InputError(where + "." + key, "expected a whole number from " + std::to_string(lo) +
                                              " to " + std::to_string(hi));
    return v.get<int>();
  };
  const int recovered = whole("recovered_steps", 0, 2147483647);
  const int base_parts = whole("base_parts", 1, 1 << 30);
  const int level = whole("level", 0, m_options.max_halvings);
  const int calm = whole("calm_steps", 0, 2147483647);
  if (base_parts != m_base_parts)
    throw InputError(where + ".base_parts",
                     "is " + std::to_string(base_parts) + " substeps; this model and step need " +
                         std::to_string(m_base_parts) + " (another model or dt)");
  const double budget = exact::read_number(j["budget"], where + ".budget");
  if (!j["budget_valid"].is_boolean())
    throw InputError(where + ".budget_valid", "expected true or false");
  const nlohmann::json& tools = j["tools"];
  if (!tools.is_array() || tools.size() != m_tools.size())
    throw InputError(where + ".tools", "expected the states of " + std::to_string(m_tools.size()) +
                                           " tools (the scenario's tools differ)");
  // Tools first, on copies of their states, so a bad one leaves everything as it was.
  std::vector<nlohmann::json> before;
  for (const auto& t : m_tools) before.push_back(t->save_state());
  try {
    for (size_t k = 0; k < m_tools.size(); ++k)
      m_tools[k]->restore_state(tools[k], where + ".tools[" + std::to_string(k) + "]");
  } catch (...) {
    for (size_t k = 0; k < m_tools.size(); ++k) m_tools[k]->restore_state(before[k], "tool");
    throw;
  }
  m_state = std::move(s);
  m_recovered = recovered;
  m_level = level;
  m_calm_steps = calm;
  m_budget = budget;
  m_budget_valid = j["budget_valid"].get<bool>();
}

Eigen::VectorXd settle_under_force(const SpringModel& model, const std::vector<int>& points,
                                   const std::vector<double>& weights, const Vec3& force,
                                   double seconds) {
  SimulationOptions o;
  o.solver.kind = SolverKind::Projective;
  // The factor, not the Chebyshev sweep: a trial may push hard enough to buckle the surface,
  // and a quasi-static answer wants each step converged, not fast.
  o.solver.global_step = GlobalStep::Direct;
  o.solver.iterations = 20;
  o.dt = 5e-3;
  Simulation sim(model, o);
  sim.add(std::make_shared<RegionForce>(points, force, 0.0, 1e300, 0.3, weights));
  const int steps = static_cast<int>(std::ceil(seconds / o.dt));
  for (int k = 0; k < steps; ++k) sim.step();
  return sim.state().x;
}

}  // namespace medspring
