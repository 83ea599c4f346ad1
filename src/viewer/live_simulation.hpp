#pragma once
/// @file live_simulation.hpp
/// @brief Models stepping on their own thread at a fixed rate (the haptic loop's 1 kHz), never
/// waiting for a renderer: tools and settings arrive as commands run between steps, and each
/// step's positions are published for whoever draws them.

#include <array>
#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "interact/simulation.hpp"
#include "scenario/scenario.hpp"

namespace medspring {

/// @brief What the loop reports.
struct LiveStats {
  double rate_hz = 0;       ///< steps of every model per wall second, over the last half second
  double step_us = 0;       ///< wall time of one step of all models (mean over the last half second)
  double sim_time = 0;      ///< s
  std::vector<Vec3> tool_force;    ///< reaction on the tool, per model (N)
  bool paused = false;
  std::string error;        ///< why the loop stopped stepping, if it did
  long steps = 0;
};

class LiveSimulation {
 public:
  /// @param models stepped side by side with the same tools (they share surface point ids)
  LiveSimulation(std::vector<SpringModel> models, const SimulationOptions& options, double rate_hz);
  ~LiveSimulation();

  int models() const { return static_cast<int>(m_bodies.size()); }
  const SpringModel& model(int i) const { return *m_bodies[i]->base; }
  /// @brief The latest positions (m, 3n) of model i.
  Eigen::VectorXd positions(int i) const;
  LiveStats stats() const;
  SimulationOptions options() const;

  // Commands, run on the simulation thread before its next step.
  void nip(int point, double radius_m);       ///< grasp the surface points near `point`
  void steer(const Vec3& offset_m);           ///< carry the grasp (or the probe) there
  void push(int point, double radius_m, const Vec3& force_n);
  void probe(const Vec3& center_m, double radius_m);
  void release();                             ///< drop every tool
  void play(const Scenario& scenario);        ///< reset, then run the scenario's actions
  void reset();                               ///< back to rest, tools dropped
  void set_paused(bool paused);
  void step_once();
  /// @brief Factors on each spring family's stiffness and damping (by SpringFamily), on the
  /// models as loaded; each spring keeps its share of its family's values.
  void set_family_factors(const std::array<double, kSpringFamilies>& stiffness, const std::array<double, kSpringFamilies>& damping);
  void set_solver(SolverKind kind, int iterations, double dt);

 private:
  struct Body {
    std::unique_ptr<SpringModel> base, scaled;
    std::unique_ptr<Simulation> sim;
  };
  void post(std::function<void()> command);
  void rebuild(bool keep_state);
  void loop();

  std::vector<std::unique_ptr<Body>> m_bodies;
  SimulationOptions m_options;
  std::array<double, kSpringFamilies> m_stiffness_factor{}, m_damping_factor{};
  double m_period_s;
  mutable std::mutex m_mutex;  // guards the fields below
  std::vector<std::function<void()>> m_commands;
  std::vector<Eigen::VectorXd> m_published;
  LiveStats m_stats;
  bool m_paused = false, m_step_once = false;
  std::atomic<bool> m_running{true};
  std::thread m_thread;
};

}  // namespace medspring
