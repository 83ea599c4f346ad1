#include "medspring/realtime/realtime_loop.hpp"

#include <pthread.h>
#include <sched.h>

#include <algorithm>
#include <cmath>
#include <cstring>

#include "medspring/core/error.hpp"
#include "medspring/core/log.hpp"

namespace medspring {

namespace {

// The loop re-anchors its schedule, and counts the ticks it skips as missed, once it is this
// many periods behind: catching up in a burst would only make every later tick late too.
constexpr double kBehindPeriods = 50;
// Statistics are averaged over windows of this many seconds of the loop's clock.
constexpr double kStatsWindow = 0.5;

}  // namespace

RealtimeLoop::RealtimeLoop(std::vector<SpringModel> models, const RealtimeOptions& options)
    : m_options(options),
      m_simulation(options.simulation),
      m_coupling(options.coupling),
      m_period(1.0 / options.rate_hz),
      m_commands(options.queue_capacity) {
  if (!(options.rate_hz > 0) || !std::isfinite(options.rate_hz))
    throw InputError("rate_hz", "expected a positive rate in Hz");
  if (models.empty()) throw InputError("models", "expected at least one model");
  if (!(options.grasp_radius_m >= 0) || !(options.grasp_reach_m >= 0))
    throw InputError("grasp_radius_m", "expected non-negative grasp radius and reach in m");
  if (options.lateness_samples < 0) throw InputError("lateness_samples", "expected 0 or more");
  if (options.priority < 0 || options.priority > 99)
    throw InputError("priority " + std::to_string(options.priority),
                     "expected 0 (none) or 1 to 99 (SCHED_FIFO)");
  m_stiffness_factor.fill(1.0);
  m_damping_factor.fill(1.0);
  for (SpringModel& m : models) {
    auto b = std::make_unique<Body>();
    b->base = std::make_unique<SpringModel>(std::move(m));
    b->scaled = std::make_unique<SpringModel>(*b->base);
    b->sim = std::make_unique<Simulation>(*b->scaled, m_simulation);
    b->published = std::make_unique<TripleBuffer<Eigen::VectorXd>>(b->sim->state().x);
    m_bodies.push_back(std::move(b));
  }
  for (size_t i = 1; i < m_bodies.size(); ++i)
    if (m_bodies[i]->base->surface_points != m_bodies[0]->base->surface_points)
      throw InputError(
          "models", "expected models that share their surface points (model " + std::to_string(i) +
                        " has " + std::to_string(m_bodies[i]->base->surface_points) +
                        ", the first " + std::to_string(m_bodies[0]->base->surface_points) + ")");
  m_stats.tool_force.assign(m_bodies.size(), Vec3::Zero());
  m_published_stats = std::make_unique<TripleBuffer<RealtimeStats>>(m_stats);
  m_lateness.reserve(static_cast<size_t>(options.lateness_samples));
}

RealtimeLoop::~RealtimeLoop() {
  stop();
}

void RealtimeLoop::start() {
  if (m_thread.joinable()) return;
  m_running = true;
  m_thread = std::thread([this] { thread_main(); });
}

void RealtimeLoop::stop() {
  m_running = false;
  if (m_thread.joinable()) m_thread.join();
}

void RealtimeLoop::thread_main() {
  if (m_options.priority > 0) {
    sched_param p{};
    p.sched_priority = m_options.priority;
    if (const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &p); rc != 0) {
      m_stats.warning = std::string("no real-time priority (") + std::strerror(rc) +
                        "); the loop runs as an ordinary thread";
      logger().warn("real-time loop: {}", m_stats.warning);
    }
  }
  WallClock clock(m_options.spin_s);
  const double t0 = clock.now();
  m_window_start = t0;
  long k = 0;
  while (m_running.load(std::memory_order_relaxed)) {
    const double release = t0 + static_cast<double>(k) * m_period;
    clock.sleep_until(release);
    const double begin = clock.now();
    tick();
    const double done = clock.now();
    m_window_busy += done - begin;
    ++m_window_ticks;
    const double late = done - (release + m_period);
    if (late > 0) ++m_stats.missed;
    if (m_lateness.size() < m_lateness.capacity()) m_lateness.push_back(static_cast<float>(late));
    ++k;
    if (late > kBehindPeriods * m_period) {
      const long behind = static_cast<long>(std::floor((done - t0) / m_period)) - k;
      if (behind > 0) {
        k += behind;
        m_stats.missed += behind;
      }
    }
    if (done - m_window_start >= kStatsWindow) {
      m_stats.rate_hz = m_window_ticks / (done - m_window_start);
      m_stats.step_us = 1e6 * m_window_busy / std::max<long>(1, m_window_ticks);
      m_window_start = done;
      m_window_ticks = 0;
      m_window_busy = 0;
    }
    m_published_stats->back() = m_stats;
    m_published_stats->publish();
  }
}

void RealtimeLoop::run_ticks(long ticks, Clock& clock) {
  if (m_thread.joinable())
    throw InputError("run_ticks", "the loop runs on its own thread; stop() it first");
  const double t0 = clock.now();
  for (long k = 0; k < ticks; ++k) {
    const double release = t0 + static_cast<double>(k) * m_period;
    clock.sleep_until(release);
    tick();
    const double late = clock.now() - (release + m_period);
    if (late > 0) ++m_stats.missed;
    if (m_lateness.size() < m_lateness.capacity()) m_lateness.push_back(static_cast<float>(late));
    m_stats.rate_hz = 1.0 / m_period;
    m_published_stats->back() = m_stats;
    m_published_stats->publish();
  }
  // The ticks' end on the clock: a later run_ticks starts from there.
  clock.sleep_until(t0 + static_cast<double>(ticks) * m_period);
}

void RealtimeLoop::tick() {
  std::function<void()> command;
  while (m_commands.pop(command)) {
    try {
      command();
    } catch (const std::exception& e) {
      m_stats.warning = e.what();
      logger().warn("real-time loop: a command failed: {}", e.what());
    }
  }
  bool step = !m_paused.load(std::memory_order_relaxed);
  if (!step) step = m_step_once.exchange(false);
  m_stats.paused = m_paused.load(std::memory_order_relaxed);
  if (!step || !m_stats.error.empty()) return;
  drive_device();
  try {
    for (auto& b : m_bodies) b->sim->step();
  } catch (const std::exception& e) {
    m_stats.error = e.what();
    logger().error("real-time loop: stopped stepping: {}", e.what());
  }
  m_device_force =
      m_bodies[0]->device_grasp ? m_bodies[0]->device_grasp->force_on_device() : Vec3::Zero();
  if (m_device) {
    try {
      m_device->render(m_device_force);
    } catch (const std::exception& e) {
      drop_device(std::string("the device's render() failed: ") + e.what());
    } catch (...) {
      drop_device("the device's render() failed");
    }
  }
  ++m_stats.steps;
  publish();
}

void RealtimeLoop::publish() {
  for (size_t i = 0; i < m_bodies.size(); ++i) {
    Body& b = *m_bodies[i];
    b.published->back() = b.sim->state().x;
    b.published->publish();
    m_stats.tool_force[i] = b.sim->tool_force();
  }
  m_stats.sim_time = m_bodies[0]->sim->state().time;
  m_stats.simulation = m_simulation;
  m_stats.device_force = m_device_force;
  m_stats.holding = m_bodies[0]->device_grasp != nullptr;
}

void RealtimeLoop::drop_device(const std::string& why) {
  m_stats.warning = why;
  logger().warn("real-time loop: {}; the device is dropped and its forceps let go", why);
  for (auto& b : m_bodies)
    if (b->device_grasp) {
      b->sim->remove(b->device_grasp.get());
      b->device_grasp.reset();
    }
  m_device.reset();
  m_device_has_pose = false;
  m_device_force.setZero();
}

void RealtimeLoop::drive_device() {
  if (!m_device) return;
  Body& first = *m_bodies[0];
  const double dt = first.sim->options().dt;
  DevicePose pose;
  try {
    pose = m_device->poll(first.sim->state().time);
  } catch (const std::exception& e) {
    drop_device(std::string("the device's poll() failed: ") + e.what());
    return;
  } catch (...) {
    drop_device("the device's poll() failed");
    return;
  }
  if (!pose.position.allFinite() || !std::isfinite(pose.jaw)) {
    drop_device("the device gave a position or jaw that is not a finite number at t = " +
                std::to_string(first.sim->state().time) + " s");
    return;
  }
  const Vec3 velocity =
      m_device_has_pose ? Vec3((pose.position - m_device_position) / dt) : Vec3::Zero();
  const bool was_closed = m_device_has_pose && m_jaw_closed;
  m_device_position = pose.position;
  m_device_has_pose = true;
  m_jaw_closed = pose.jaw >= 0.5;
  if (m_jaw_closed && !was_closed) {
    // The jaws close: on the surface near the tip, or on nothing when it is out of reach.
    double distance = 0;
    const int p =
        nearest_surface_point(*first.scaled, first.sim->state().x, pose.position, &distance);
    if (distance <= m_options.grasp_reach_m) {
      const std::vector<int> points =
          surface_points_around(*first.scaled, first.sim->state().x, p, m_options.grasp_radius_m);
      for (auto& b : m_bodies) {
        b->device_grasp = std::make_shared<CoupledGrasp>(*b->scaled, points, m_coupling, dt);
        b->sim->add(b->device_grasp);
      }
    }
  } else if (!m_jaw_closed && was_closed) {
    for (auto& b : m_bodies)
      if (b->device_grasp) {
        b->sim->remove(b->device_grasp.get());
        b->device_grasp.reset();
      }
  }
  for (auto& b : m_bodies)
    if (b->device_grasp) b->device_grasp->set_device(b->sim->state(), pose.position, velocity);
}

void RealtimeLoop::positions(int i, Eigen::VectorXd& out) const {
  if (i < 0 || i >= models())
    throw InputError("model " + std::to_string(i), "expected 0 to " + std::to_string(models() - 1));
  m_bodies[i]->published->read(out);
}

Eigen::VectorXd RealtimeLoop::positions(int i) const {
  Eigen::VectorXd x;
  positions(i, x);
  return x;
}

RealtimeStats RealtimeLoop::stats() const {
  RealtimeStats s;
  m_published_stats->read(s);
  return s;
}

LatenessReport RealtimeLoop::lateness() const {
  return lateness_report(m_lateness, m_period);
}

LatenessReport lateness_report(std::vector<float> samples, double period, long skipped) {
  LatenessReport r;
  r.period = period;
  r.ticks = static_cast<long>(samples.size());
  r.missed = skipped + static_cast<long>(std::count_if(samples.begin(), samples.end(),
                                                       [](float s) { return s > 0; }));
  if (samples.empty()) return r;
  std::sort(samples.begin(), samples.end());
  const auto at = [&](double q) {
    return static_cast<double>(samples[static_cast<size_t>(std::floor(q * (samples.size() - 1)))]);
  };
  r.p50 = at(0.5);
  r.p99 = at(0.99);
  r.p999 = at(0.999);
  r.max = samples.back();
  return r;
}

bool RealtimeLoop::post(std::function<void()> command) {
  return m_commands.push(std::move(command));
}

bool RealtimeLoop::grasp(int point, double radius_m) {
  return post([this, point, radius_m] {
    if (point < 0 || point >= m_bodies[0]->base->surface_points)
      throw InputError("grasp point " + std::to_string(point), "is not a surface point");
    for (auto& b : m_bodies) {
      b->sim->clear_tools();
      b->device_grasp.reset();
      b->sim->add(std::make_shared<Grasp>(
          surface_points_near(*b->scaled, b->scaled->rest_positions.segment<3>(3 * point),
                              radius_m),
          Path{{0.0}, {Vec3::Zero()}}, b->sim->state().time, 1e300));
    }
  });
}

bool RealtimeLoop::steer(const Vec3& offset_m) {
  return post([this, offset_m] {
    for (auto& b : m_bodies)
      for (const auto& t : b->sim->tools()) {
        if (auto* g = dynamic_cast<Grasp*>(t.get())) g->steer(offset_m);
        if (auto* p = dynamic_cast<Probe*>(t.get())) p->steer(offset_m);
      }
  });
}

bool RealtimeLoop::push(int point, double radius_m, const Vec3& force_n) {
  return post([this, point, radius_m, force_n] {
    if (point < 0 || point >= m_bodies[0]->base->surface_points)
      throw InputError("push point " + std::to_string(point), "is not a surface point");
    for (auto& b : m_bodies) {
      b->sim->clear_tools();
      b->device_grasp.reset();
      b->sim->add(std::make_shared<RegionForce>(
          surface_points_near(*b->scaled, b->scaled->rest_positions.segment<3>(3 * point),
                              radius_m),
          force_n, b->sim->state().time, 1e300, 0.05));
    }
  });
}

bool RealtimeLoop::probe(const Vec3& center_m, double radius_m) {
  return post([this, center_m, radius_m] {
    for (auto& b : m_bodies) {
      b->sim->clear_tools();
      b->device_grasp.reset();
      b->sim->add(
          std::make_shared<Probe>(Path{{0.0}, {center_m}}, radius_m, b->sim->state().time, 1e300));
    }
  });
}

bool RealtimeLoop::release() {
  return post([this] {
    for (auto& b : m_bodies) {
      b->sim->clear_tools();
      b->device_grasp.reset();
    }
  });
}

bool RealtimeLoop::play(const Scenario& scenario) {
  return post([this, scenario] {
    rebuild(false);
    for (auto& b : m_bodies) add_actions(*b->sim, *b->scaled, scenario);
  });
}

bool RealtimeLoop::reset() {
  return post([this] { rebuild(false); });
}

bool RealtimeLoop::set_device(std::shared_ptr<Device> device) {
  return post([this, device] {
    for (auto& b : m_bodies)
      if (b->device_grasp) {
        b->sim->remove(b->device_grasp.get());
        b->device_grasp.reset();
      }
    m_device = device;
    m_device_has_pose = false;
    m_device_force.setZero();
  });
}

bool RealtimeLoop::set_coupling(const VirtualCoupling& coupling) {
  if (!(coupling.stiffness >= 0) || !(coupling.damping >= 0) || !(coupling.max_force > 0) ||
      !std::isfinite(coupling.stiffness + coupling.damping + coupling.max_force))
    throw InputError(
        "coupling",
        "expected stiffness >= 0 N/m, damping >= 0 N s/m and a positive force limit in N");
  return post([this, coupling] { m_coupling = coupling; });
}

bool RealtimeLoop::set_family_factors(const std::array<double, kSpringFamilies>& stiffness,
                                      const std::array<double, kSpringFamilies>& damping) {
  return post([this, stiffness, damping] {
    m_stiffness_factor = stiffness;
    m_damping_factor = damping;
    rebuild(true);
  });
}

bool RealtimeLoop::set_solver(SolverKind kind, int iterations, double dt) {
  return post([this, kind, iterations, dt] {
    if (!(dt > 0) || !std::isfinite(dt))
      throw InputError("dt", "expected a positive step in seconds");
    if (iterations < 1) throw InputError("iterations", "expected 1 or more");
    m_simulation.solver.kind = kind;
    m_simulation.solver.iterations = iterations;
    m_simulation.dt = dt;
    rebuild(true);
  });
}

void RealtimeLoop::rebuild(bool keep_state) {
  // New parameters mean a new solver (its factor); the motion carries over, and so do the
  // tools. Back to rest also clears a failed step's error.
  for (auto& b : m_bodies) {
    const SimState state = b->sim->state();
    auto scaled = std::make_unique<SpringModel>(*b->base);
    for (int f = 0; f < kSpringFamilies; ++f) {
      const FamilyParameters& p = b->base->families[f];
      if (p.stiffness > 0 || p.damping > 0)
        set_family_parameters(
            *scaled, static_cast<SpringFamily>(f),
            {p.stiffness * m_stiffness_factor[f], p.damping * m_damping_factor[f]});
    }
    auto sim = std::make_unique<Simulation>(*scaled, m_simulation);
    if (keep_state) {
      sim->state() = state;
      for (const auto& t : b->sim->tools()) sim->add(t);
    } else {
      b->device_grasp.reset();
    }
    b->sim = std::move(sim);
    b->scaled = std::move(scaled);
  }
  if (!keep_state) m_stats.error.clear();
  publish();
}

}  // namespace medspring
