#include "solver_bench.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>

#if MEDSPRING_WITH_BULLET
#include "bullet_peer.hpp"
#endif
#include <filesystem>

#include "medspring/core/error.hpp"
#include "medspring/interact/simulation.hpp"
#include "medspring/mesh/icosphere.hpp"
#include "medspring/model/model_io.hpp"
#include "medspring/model/surface_model.hpp"

namespace medspring::bench {

namespace {

constexpr double kRadiusMm = 30.0;    // a kidney-sized sphere
const Vec3 kPushedPole(0, 0, 0.03);   // m
const Vec3 kPush(0, 0, -0.5);         // N at its peak, spread over the pole's neighbourhood
constexpr double kPushRadius = 0.01;  // m

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// A hand pressing on the pole twice a second (press_factor() of kPush), so the surface keeps
// moving: a push that is held lets it settle, and a settled surface stops the early-stopping
// solvers after one iteration, which no haptic loop under a moving tool sees.
class PressingForce final : public Interaction {
 public:
  explicit PressingForce(std::vector<int> points) { m_points = std::move(points); }
  void apply(const SpringModel& m, const SimState&, double t_end, StepLoads& loads) override {
    const double f = press_factor(t_end);
    double total = 0;
    for (int i : m_points) total += m.mass[i];
    for (int i : m_points) loads.force.segment<3>(3 * i) += f * kPush * (m.mass[i] / total);
    m_reaction = -f * kPush;
  }
  bool active(double) const override { return true; }
  const char* kind() const override { return "force"; }
};

}  // namespace

double press_factor(double t) {
  return 0.5 * (1 - std::cos(2 * M_PI * t / kPressPeriod));
}

namespace {

class MedspringStepper final : public Stepper {
 public:
  explicit MedspringStepper(const BenchCase& c)
      : m_model(c.model_path.empty() ? build_surface_model(make_icosphere(c.level, kRadiusMm))
                                     : read_model(c.model_path)) {
    SimulationOptions o;
    o.solver.kind = c.solver;
    o.solver.global_step = c.global_step;
    o.solver.iterations = c.iterations;
    o.solver.tolerance = c.tolerance;
    o.solver.threads = c.threads;
    o.dt = c.dt;
    m_sim = std::make_unique<Simulation>(m_model, o);
    // An icosphere is pushed at its pole; a model at its superior (+z) pole.
    Vec3 pole = kPushedPole;
    if (!c.model_path.empty()) {
      pole = m_model.rest_positions.segment<3>(3 * extreme_surface_point(m_model, Vec3::UnitZ()));
    }
    const auto pts = surface_points_near(m_model, pole, kPushRadius);
    m_pole = pts.front();
    m_sim->add(std::make_shared<PressingForce>(pts));
    m_name = case_solver_name(c);
  }
  void step() override {
    const StepReport r = m_sim->step();
    m_substeps = std::max(m_substeps, r.substeps);
    m_iterations += r.solver.iterations;
  }
  long iterations() const override { return m_iterations; }
  int vertices() const override { return m_model.num_points(); }
  int springs() const override { return static_cast<int>(m_model.springs.size()); }
  int substeps() const override { return m_substeps; }
  double pole_displacement_mm() const override {
    return 1e3 *
           (m_sim->state().x.segment<3>(3 * m_pole) - m_model.rest_positions.segment<3>(3 * m_pole))
               .norm();
  }
  std::string solver_name() const override { return m_name; }

 private:
  SpringModel m_model;
  std::unique_ptr<Simulation> m_sim;
  int m_pole = 0, m_substeps = 1;
  long m_iterations = 0;
  std::string m_name;
};

#if MEDSPRING_WITH_BULLET
class BulletStepper final : public Stepper {
 public:
  explicit BulletStepper(const BenchCase& c)
      : m_mesh(make_icosphere(c.level, kRadiusMm)), m_body(m_mesh, c.iterations, c.dt) {
    m_body.set_push(kPushedPole * 1e3, kPushRadius * 1e3, kPush);
  }
  void step() override { m_body.step(); }
  int vertices() const override { return m_mesh.num_vertices(); }
  int springs() const override { return m_body.links(); }
  double pole_displacement_mm() const override { return m_body.pole_displacement_mm(); }
  std::string solver_name() const override { return "bullet-pbd"; }

 private:
  TriMesh m_mesh;
  BulletSoftBody m_body;
};
#endif

}  // namespace

std::string case_solver_name(const BenchCase& c) {
  if (c.solver == SolverKind::Projective && c.global_step == GlobalStep::Chebyshev)
    return "chebyshev";
  return solver_name(c.solver);
}

std::unique_ptr<Stepper> make_stepper(const BenchCase& c) {
#if MEDSPRING_WITH_BULLET
  if (c.engine == "bullet") return std::make_unique<BulletStepper>(c);
#else
  if (c.engine == "bullet")
    throw InputError(
        "--engines bullet",
        "this medspring was built without its Bullet peer (MEDSPRING_WITH_BULLET=OFF)");
#endif
  return std::make_unique<MedspringStepper>(c);
}

std::vector<BenchRecord> run_cases(const std::vector<BenchCase>& cases, double seconds, int repeats,
                                   const std::function<void(size_t)>& done) {
  using clock = std::chrono::steady_clock;
  std::vector<std::unique_ptr<Stepper>> steppers;
  std::vector<BenchRecord> records(cases.size());
  std::vector<long> warm_iterations(cases.size(), 0);
  for (size_t k = 0; k < cases.size(); ++k) {
    const BenchCase& c = cases[k];
    steppers.push_back(make_stepper(c));
    BenchRecord& r = records[k];
    r.config = c;
    r.vertices = steppers[k]->vertices();
    r.springs = steppers[k]->springs();
    r.model = c.model_path.empty() ? "icosphere-" + std::to_string(r.vertices)
                                   : std::filesystem::path(c.model_path).stem().string();
    r.solver_name = steppers[k]->solver_name();
    try {
      for (int i = 0; i < 20; ++i) steppers[k]->step();  // warm up: caches, the load's first rise
    } catch (const SimulationError&) {
      r.unstable = true;  // a setting the guard cannot save (e.g. too few iterations): no rate
    }
    warm_iterations[k] = steppers[k]->iterations();
  }
  for (int rep = 0; rep < repeats; ++rep)
    for (size_t k = 0; k < cases.size(); ++k) {
      BenchRecord& r = records[k];
      if (!r.unstable) {
        try {
          long steps = 0;
          const auto t0 = clock::now();
          double elapsed = 0;
          while (elapsed < seconds / repeats || steps < 3) {
            steppers[k]->step();
            ++steps;
            elapsed = std::chrono::duration<double>(clock::now() - t0).count();
          }
          r.steps += steps;
          r.batch_rates.push_back(steps / elapsed);
        } catch (const SimulationError&) {
          r.unstable = true;
          r.batch_rates.clear();
        }
      }
      if (rep + 1 == repeats && done) done(k);
    }
  for (size_t k = 0; k < cases.size(); ++k) {
    BenchRecord& r = records[k];
    if (r.unstable) continue;
    r.steps_per_second = median(r.batch_rates);
    r.us_per_step = 1e6 / r.steps_per_second;
    r.substeps = steppers[k]->substeps();
    r.iterations_per_step =
        static_cast<double>(steppers[k]->iterations() - warm_iterations[k]) / std::max(1L, r.steps);
    r.tip_displacement_mm = steppers[k]->pole_displacement_mm();
  }
  return records;
}

double batch_ratio(const BenchRecord& a, const BenchRecord& b) {
  if (a.unstable || b.unstable || a.batch_rates.size() != b.batch_rates.size() ||
      a.batch_rates.empty())
    return std::nan("");
  std::vector<double> ratios;
  for (size_t k = 0; k < a.batch_rates.size(); ++k)
    ratios.push_back(a.batch_rates[k] / b.batch_rates[k]);
  return median(ratios);
}

namespace {

// `base` with each of medspring's three solvers, the projective one with both global steps.
void add_solvers(std::vector<BenchCase>& out, const BenchCase& base) {
  for (SolverKind s :
       {SolverKind::SymplecticEuler, SolverKind::ImplicitEuler, SolverKind::Projective}) {
    BenchCase c = base;
    c.solver = s;
    out.push_back(c);
  }
  BenchCase c = base;
  c.solver = SolverKind::Projective;
  c.global_step = GlobalStep::Chebyshev;
  out.push_back(c);
}

}  // namespace

std::vector<BenchCase> default_cases(const std::vector<int>& levels,
                                     const std::vector<int>& threads) {
  std::vector<BenchCase> out;
  for (int level : levels)
    for (int t : threads) {
      BenchCase c;
      c.level = level;
      c.threads = t;
      add_solvers(out, c);
      if (t == 1 && has_bullet()) {  // Bullet's soft body solver is single-threaded
        BenchCase b;
        b.engine = "bullet";
        b.level = level;
        out.push_back(b);
      }
    }
  return out;
}

std::vector<BenchCase> model_cases(const std::vector<std::string>& paths,
                                   const std::vector<int>& threads) {
  std::vector<BenchCase> out;
  for (const std::string& p : paths)
    for (int t : threads) {
      BenchCase c;
      c.threads = t;
      c.model_path = p;
      add_solvers(out, c);
    }
  return out;
}

std::pair<double, double> projective_error(int level, const std::string& model_path, int iterations,
                                           GlobalStep global_step, double tolerance, int steps,
                                           double dt) {
  SpringModel model = model_path.empty() ? build_surface_model(make_icosphere(level, kRadiusMm))
                                         : read_model(model_path);
  model.damper_mode = DamperMode::Isotropic;
  const Vec3 pole =
      model_path.empty()
          ? kPushedPole
          : Vec3(model.rest_positions.segment<3>(3 * extreme_surface_point(model, Vec3::UnitZ())));
  auto run = [&](SolverKind kind, int its, GlobalStep global = GlobalStep::Direct, double tol = 0) {
    SimulationOptions o;
    o.solver.kind = kind;
    o.solver.global_step = global;
    o.solver.iterations = its;
    o.solver.tolerance = tol;
    o.solver.newton_tolerance = 1e-10;
    o.solver.cg_tolerance = 1e-10;
    o.solver.cg_iterations = 5000;
    o.dt = dt;
    Simulation sim(model, o);
    sim.add(std::make_shared<PressingForce>(surface_points_near(model, pole, kPushRadius)));
    for (int k = 0; k < steps; ++k) sim.step();
    return Eigen::VectorXd(sim.state().x);
  };
  const Eigen::VectorXd reference =
      model_path.empty() ? run(SolverKind::ImplicitEuler, 50) : run(SolverKind::Projective, 200);
  const Eigen::VectorXd fast = run(SolverKind::Projective, iterations, global_step, tolerance);
  const int n = model.num_points();
  const double rms = (fast - reference).norm() / std::sqrt(static_cast<double>(n));
  const double motion =
      (reference - model.rest_positions).norm() / std::sqrt(static_cast<double>(n));
  return {1e3 * rms, rms / std::max(motion, 1e-15)};
}

std::string to_json(const std::vector<BenchRecord>& records) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& r : records)
    a.push_back({{"engine", r.config.engine},
                 {"solver", r.solver_name},
                 {"model", r.model},
                 {"vertices", r.vertices},
                 {"springs", r.springs},
                 {"dt", r.config.dt},
                 {"iterations", r.config.iterations},
                 {"tolerance", r.config.tolerance},
                 {"iterations_per_step", r.iterations_per_step},
                 {"threads", r.config.threads},
                 {"unstable", r.unstable},
                 {"steps", r.steps},
                 {"steps_per_second", r.steps_per_second},
                 {"us_per_step", r.us_per_step},
                 {"substeps", r.substeps},
                 {"pole_displacement_mm", r.tip_displacement_mm},
                 {"batch_rates", r.batch_rates}});
  return a.dump(2);
}

}  // namespace medspring::bench
