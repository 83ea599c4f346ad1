#pragma once
/// @file simulation.hpp
/// @brief A model, a solver and the tools acting on it, stepped at a fixed rate, with an
/// instability guard: a step that produces NaN or an energy blow-up is rolled back and
/// redone in two halves (recursively), with a warning, so the run goes on.

#include <memory>
#include <stdexcept>
#include <vector>

#include "medspring/interact/interaction.hpp"

namespace medspring {

/// @brief Settings of a Simulation.
struct SimulationOptions {
  SolverOptions solver;         ///< integrator and its iterations
  double dt = 1e-3;             ///< fixed step (s)
  Vec3 gravity = Vec3::Zero();  ///< m/s^2 (LPS: +z is superior)
  int max_halvings = 6;         ///< the guard halves a step at most this many times beyond the
                                ///< substeps the stable step asks for (which are at most 2^this)
  double blowup_factor =
      2.0;  ///< kinetic energy may not exceed this times the energy put in so far
};

/// @brief Raised when a step fails even at the smallest substep.
class SimulationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// @brief What one call of Simulation::step() did.
struct StepReport {
  int substeps = 1;  ///< 1 unless the guard had to split the step
  StepInfo solver;   ///< summed over substeps
  double kinetic_energy = 0;
};

/// @brief A running simulation.
class Simulation {
 public:
  /// @throws InputError for an invalid model or dt <= 0
  Simulation(const SpringModel& model, const SimulationOptions& options);
  /// @brief Adds a tool; it acts from its own start time.
  void add(std::shared_ptr<Interaction> tool) { m_tools.push_back(std::move(tool)); }
  /// @brief Removes all tools (the forceps let go, the probe lifts).
  void clear_tools() { m_tools.clear(); }
  /// @brief Removes one tool (nothing happens when it is not there).
  void remove(const Interaction* tool);
  /// @brief Advances by one fixed step.
  /// @throws SimulationError when even the smallest substep is unstable
  StepReport step();
  const SimState& state() const { return m_state; }
  /// @brief Mutable state (for setting initial conditions); the energy budget is re-measured.
  SimState& state() {
    m_budget_valid = false;
    return m_state;
  }
  const SpringModel& model() const { return m_model; }
  const SimulationOptions& options() const { return m_options; }
  const std::vector<std::shared_ptr<Interaction>>& tools() const { return m_tools; }
  /// @brief Sum of the active tools' reaction forces in the last step (N).
  Vec3 tool_force() const;
  /// @brief Largest stable symplectic Euler step for this model (s).
  double stable_step() const { return m_stable_step; }
  /// @brief Steps that the guard split so far.
  int recovered_steps() const { return m_recovered; }
  /// @brief Energy the tissue has received so far (J): its energy at the start plus all work
  /// done on it. Dampers only take energy away, so a stable run stays below this.
  double energy_budget() const { return m_budget; }
  /// @brief Everything a later step depends on, doubles exact (for checkpoints): the state
  /// (x, v, time, the last two steps' accelerations and the clusters' rotations), the guard's
  /// counters and substep level, the energy budget, and each tool's save_state() in order. A
  /// Simulation made with the same model, options and tools that restore_state()s it steps on bit
  /// for bit as this one would. (The solvers carry nothing from one step to the next but caches
  /// that are functions of dt and the fixed points.)
  nlohmann::json save_state() const;
  /// @brief Restores what save_state() gave.
  /// @throws InputError(where, ...) when it does not fit this model or these tools (nothing changes
  /// then)
  void restore_state(const nlohmann::json& j, const std::string& where);

 private:
  bool substep(double dt, StepInfo& info);  // false: unstable, state restored
  void reset_budget();
  const SpringModel& m_model;
  SimulationOptions m_options;
  std::unique_ptr<Solver> m_solver;
  std::vector<std::shared_ptr<Interaction>> m_tools;
  SimState m_state;
  SimState m_before, m_step_start;  // a substep's and a step's starting states, for rolling back
  double m_kinetic_energy = 0;      // after the last substep (J)
  // A substep's end, checked for blow-up: all finite, the largest displacement from rest (m),
  // the loads' work over the substep (J) and the kinetic energy (J).
  struct StepCheck {
    bool finite = false;
    double max_displacement = 0, work = 0, kinetic_energy = 0;
  };
  StepCheck check_step(const Eigen::VectorXd& force, const Eigen::VectorXd& x_before) const;
  StepLoads m_loads;  // a substep's loads
  double m_size = 1;  // model's bounding-box diagonal (m)
  double m_stable_step = 0;
  int m_recovered = 0;
  int m_base_parts = 1;  // substeps the stable step bound asks for up front
  int m_level = 0;       // halvings that worked last (m_base_parts * 2^level substeps)
  int m_calm_steps = 0;  // steps since the level last went up
  double m_budget = 0;
  bool m_budget_valid = false;
};

/// @brief Where `model` settles under a constant force on `points` (spread by mass times
/// `weights`, empty: even): projective steps of 5 ms with 20 iterations for `seconds`, the
/// force ramped over the first 0.3 s. For sizing loads and tuning stiffness, where only the
/// settled shape matters.
Eigen::VectorXd settle_under_force(const SpringModel& model, const std::vector<int>& points,
                                   const std::vector<double>& weights, const Vec3& force,
                                   double seconds = 1.5);

}  // namespace medspring
