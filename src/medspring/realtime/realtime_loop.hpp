#pragma once
/// @file realtime_loop.hpp
/// @brief Models stepping at a fixed rate on their own thread (a haptic loop's 1 kHz), driven
/// by a device through a virtual coupling, never waiting on anyone: tools and settings arrive
/// through a queue the loop drains between steps, positions and statistics leave through
/// triple buffers, and each tick's lateness is kept for its report.
///
/// Several models can run side by side under the same tools (the viewer's hybrid beside the
/// surface alone: they share surface point ids); the first model's force goes to the device.
/// On a VirtualClock the loop runs on the caller's thread (run_ticks), so tests of what it
/// does never depend on the machine's speed; start() runs it on the wall clock.

#include <array>
#include <atomic>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "medspring/interact/coupling.hpp"
#include "medspring/interact/simulation.hpp"
#include "medspring/realtime/clock.hpp"
#include "medspring/realtime/command_queue.hpp"
#include "medspring/realtime/device.hpp"
#include "medspring/realtime/triple_buffer.hpp"
#include "medspring/scenario/scenario.hpp"

namespace medspring {

/// @brief Settings of a RealtimeLoop.
struct RealtimeOptions {
  double rate_hz = 1000;         ///< ticks per second; each tick steps every model by simulation.dt
  SimulationOptions simulation;  ///< solver and step (dt: 1 ms, one tick at 1 kHz)
  VirtualCoupling coupling;      ///< between the device and the forceps it holds
  double grasp_radius_m =
      4e-3;  ///< the device's jaws take the surface points this close to where they close
  double grasp_reach_m =
      10e-3;  ///< and close on nothing when the tip is farther than this from the surface
  long lateness_samples = 0;  ///< ticks whose lateness is kept for lateness() (0: none)
  double spin_s =
      0;  ///< wall clock: spin this long before each tick instead of sleeping (0: sleep only)
  /// The loop thread's real-time priority (Linux SCHED_FIFO, 1 to 99; 0: an ordinary thread).
  /// Other programs then never delay a tick; setting it needs the privilege (root, or
  /// CAP_SYS_NICE), and without it the loop runs as an ordinary thread and says so.
  int priority = 0;
  size_t queue_capacity =
      1024;  ///< commands waiting at most; a command sent to a full queue is refused
};

/// @brief What the loop reports (a copy, taken at the end of a tick).
struct RealtimeStats {
  double rate_hz = 0;            ///< ticks per second over the last half second of the loop's clock
  double step_us = 0;            ///< mean time one tick's steps took over that window (us)
  double sim_time = 0;           ///< s
  long steps = 0;                ///< ticks that stepped the models
  long missed = 0;               ///< ticks that completed after their deadline, or were skipped
  std::vector<Vec3> tool_force;  ///< the tissue's force on the tools, per model (N)
  Vec3 device_force = Vec3::Zero();  ///< the force last rendered on the device (N)
  bool holding = false;              ///< whether the device's jaws hold tissue
  bool paused = false;
  SimulationOptions simulation;  ///< the solver and step the models run with now (set_solver)
  std::string error;             ///< why the loop stopped stepping (a step that failed), if it did
  std::string warning;           ///< the last command or device failure (the loop went on)
};

/// @brief Lateness of the ticks kept (completion minus deadline, s: negative is early).
struct LatenessReport {
  long ticks = 0, missed = 0;  ///< ticks kept; of them, completed after their deadline
  double p50 = 0, p99 = 0, p999 = 0, max = 0;  ///< s
  double period = 0;                           ///< s
};

class RealtimeLoop {
 public:
  /// @param models stepped side by side with the same tools
  /// @throws InputError for an invalid model, rate or setting
  RealtimeLoop(std::vector<SpringModel> models, const RealtimeOptions& options);
  ~RealtimeLoop();
  RealtimeLoop(const RealtimeLoop&) = delete;
  RealtimeLoop& operator=(const RealtimeLoop&) = delete;

  /// @brief Runs the loop on its own thread, on the wall clock, until stop().
  void start();
  /// @brief Stops the thread (after its current tick); commands still queued stay queued.
  void stop();
  bool running() const { return m_thread.joinable(); }
  /// @brief Runs `ticks` ticks on the caller's thread, on `clock` (a VirtualClock in tests),
  /// without sleeping past what the clock says. Not while started.
  void run_ticks(long ticks, Clock& clock);

  int models() const { return static_cast<int>(m_bodies.size()); }
  /// @brief Model i as loaded (before the family factors).
  const SpringModel& model(int i) const { return *m_bodies.at(i)->base; }
  /// @brief Model i's latest published positions (m, 3n) into `out`. Any thread; never blocks the
  /// loop.
  void positions(int i, Eigen::VectorXd& out) const;
  Eigen::VectorXd positions(int i) const;
  RealtimeStats stats() const;
  /// @brief The kept ticks' lateness (after stop() or run_ticks()).
  LatenessReport lateness() const;
  const RealtimeOptions& options() const { return m_options; }

  // Commands: any thread; each runs on the loop's thread before its next step. Lengths in m,
  // forces in N. Each returns false when the queue is full and the command was not sent.
  bool grasp(int point, double radius_m);  ///< forceps on the surface points near `point`
  bool steer(const Vec3& offset_m);        ///< carry the forceps (or the probe's centre) there
  bool push(int point, double radius_m, const Vec3& force_n);
  bool probe(const Vec3& center_m, double radius_m);
  bool release();                                   ///< drop every tool (and what the device holds)
  bool play(const Scenario& scenario);              ///< back to rest, then the scenario's actions
  bool reset();                                     ///< back to rest, tools dropped
  bool set_device(std::shared_ptr<Device> device);  ///< drive the forceps with it (null: none)
  /// @brief The coupling for the device's next grasp (one held keeps its own).
  /// @throws InputError for a negative stiffness or damping, or a force limit that is not positive
  bool set_coupling(const VirtualCoupling& coupling);
  /// @brief Factors on each spring family's stiffness and damping (by SpringFamily), on the
  /// models as loaded; the motion and the tools carry over.
  bool set_family_factors(const std::array<double, kSpringFamilies>& stiffness,
                          const std::array<double, kSpringFamilies>& damping);
  bool set_solver(SolverKind kind, int iterations, double dt);
  /// @brief Any other work for the loop's thread, run between steps.
  bool post(std::function<void()> command);
  void set_paused(bool paused) { m_paused = paused; }
  void step_once() { m_step_once = true; }

 private:
  struct Body {
    std::unique_ptr<SpringModel> base, scaled;
    std::unique_ptr<Simulation> sim;
    std::shared_ptr<CoupledGrasp> device_grasp;
    std::unique_ptr<TripleBuffer<Eigen::VectorXd>> published;
  };
  void tick();
  void drive_device();
  void publish();
  void rebuild(bool keep_state);
  void drop_device(const std::string& why);
  void thread_main();

  std::vector<std::unique_ptr<Body>> m_bodies;
  RealtimeOptions m_options;       // as made (options() is safe from any thread)
  SimulationOptions m_simulation;  // the loop's current solver and step (set_solver)
  VirtualCoupling m_coupling;      // the coupling of the device's next grasp (set_coupling)
  double m_period;
  std::array<double, kSpringFamilies> m_stiffness_factor{}, m_damping_factor{};
  CommandQueue<std::function<void()>> m_commands;
  std::shared_ptr<Device> m_device;
  bool m_device_has_pose = false, m_jaw_closed = false;
  Vec3 m_device_position = Vec3::Zero();
  Vec3 m_device_force = Vec3::Zero();
  RealtimeStats m_stats;  // the loop's own copy
  std::unique_ptr<TripleBuffer<RealtimeStats>> m_published_stats;
  std::vector<float> m_lateness;  // s, one per kept tick
  double m_window_start = 0, m_window_busy = 0;
  long m_window_ticks = 0;
  std::atomic<bool> m_paused{false}, m_step_once{false}, m_running{false};
  std::thread m_thread;
};

/// @brief The lateness report of `samples` (s) for ticks of `period` (s); `missed` more were
/// skipped.
LatenessReport lateness_report(std::vector<float> samples, double period, long skipped = 0);

}  // namespace medspring
