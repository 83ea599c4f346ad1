#pragma once
/// @file solver_bench.hpp
/// @brief The solver benchmark suite shared by `medspring bench` and bench/bench_solve: the
/// same icosphere surfaces, loads and step for medspring's three solvers and Bullet's soft body.

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "medspring/solve/solver.hpp"

namespace medspring::bench {

/// The bench's load: a hand pressing on the pole, kPressPeriod apart. Its share of the peak
/// push at time t (s), (1 - cos(2 pi t / T)) / 2, for every engine alike.
constexpr double kPressPeriod = 0.5;
double press_factor(double t);

/// @brief One configuration to time.
struct BenchCase {
  std::string engine = "medspring";             ///< "medspring" or "bullet"
  SolverKind solver = SolverKind::Projective;   ///< ignored for bullet
  GlobalStep global_step = GlobalStep::Direct;  ///< projective only
  int level = 3;  ///< icosphere subdivisions: 3, 4, 5, 6 give 642, 2562, 10242, 40962 vertices
  int threads = 1;
  int iterations = 10;  ///< projective / Bullet position iterations; Newton's limit for implicit
  double tolerance =
      0;             ///< projective: stop early below this fraction of the step's motion (0: never)
  double dt = 1e-3;  ///< s
  std::string model_path;  ///< a model.json to time instead of an icosphere (medspring only)
};

/// @brief What one case measured.
struct BenchRecord {
  BenchCase config;
  std::string solver_name;  ///< "symplectic", "implicit", "projective", "chebyshev" or "bullet-pbd"
  std::string model;        ///< e.g. "icosphere-642"
  int vertices = 0;
  int springs = 0;                  ///< springs (medspring) or links (Bullet)
  long steps = 0;                   ///< steps timed
  std::vector<double> batch_rates;  ///< steps per second of each batch, in the order they ran
  double steps_per_second = 0;      ///< median over repeats
  double us_per_step = 0;           ///< median over repeats
  int substeps = 1;                 ///< most substeps the stability guard needed (medspring)
  double iterations_per_step =
      0;  ///< mean solver iterations per timed step (medspring; 0 for Bullet)
  double tip_displacement_mm =
      0;                  ///< how far the loaded pole moved: the response, to compare engines
  bool unstable = false;  ///< the guard could not save a step: no rate
  std::string settings;   ///< the peer's settings, as the bench prints them (Bullet; else empty)
};

/// @brief A case set up and ready to step (the loaded icosphere in one engine).
class Stepper {
 public:
  virtual ~Stepper() = default;
  virtual void step() = 0;
  virtual int vertices() const = 0;
  virtual int springs() const = 0;
  virtual int substeps() const { return 1; }     ///< most substeps the guard has needed
  virtual long iterations() const { return 0; }  ///< solver iterations over every step so far
  virtual double pole_displacement_mm() const = 0;
  virtual std::string solver_name() const = 0;
  virtual std::string settings() const { return {}; }  ///< a peer's settings, for the record
};

/// @brief Builds the case's model and load in its engine.
std::unique_ptr<Stepper> make_stepper(const BenchCase& c);

/// @brief Times the cases: each warmed up, then `repeats` rounds in which every case runs one
/// batch of at least `seconds / repeats`, so the cases share the machine's fast and slow
/// spells (a shared machine drifts by a third from minute to minute); each case's median
/// batch gives its rate. `done(k)` is told as case k's last batch ends.
std::vector<BenchRecord> run_cases(const std::vector<BenchCase>& cases, double seconds = 1.0,
                                   int repeats = 5, const std::function<void(size_t)>& done = {});
/// @brief The median over the rounds of a's batch rate over b's (records of run_cases()): a
/// cost ratio measured under the same conditions. NaN when either is unstable.
double batch_ratio(const BenchRecord& a, const BenchRecord& b);

/// @brief The name of a case's medspring solver: the solver's, or "chebyshev" for the projective
/// solver with the Chebyshev global step.
std::string case_solver_name(const BenchCase& c);

/// @brief Whether this build has Bullet's soft body as the peer (MEDSPRING_WITH_BULLET).
constexpr bool has_bullet() {
  return MEDSPRING_WITH_BULLET;
}

/// @brief The matrix: each size x {symplectic, implicit, projective, chebyshev, bullet}, at
/// dt = 1 ms and 10 iterations, with `threads`.
std::vector<BenchCase> default_cases(const std::vector<int>& levels,
                                     const std::vector<int>& threads);

/// @brief Each model file x {symplectic, implicit, projective, chebyshev} x `threads`, at dt = 1
/// ms, pushed at its superior pole.
std::vector<BenchCase> model_cases(const std::vector<std::string>& paths,
                                   const std::vector<int>& threads);

/// @brief Accuracy of the fast solver: relative RMS distance after `steps` steps between the
/// projective solver at `iterations` and a converged reference, on the same model (isotropic
/// dampers for both) and load (the benchmark's push). The reference is implicit Euler run to
/// convergence for an icosphere (`model_path` empty), the projective solver at 200 iterations
/// for a model file (both minimise the same incremental potential; Newton with CG is slow on
/// the hybrid's stiff interior); `tolerance` is the fast solver's early stop. Returns
/// {distance_mm, distance / motion}.
std::pair<double, double> projective_error(int level, const std::string& model_path, int iterations,
                                           GlobalStep global_step = GlobalStep::Direct,
                                           double tolerance = 0, int steps = 100, double dt = 1e-3);

/// @brief Records as a JSON array (one object per record).
std::string to_json(const std::vector<BenchRecord>& records);

}  // namespace medspring::bench
