#include "viewer/live_simulation.hpp"

#include <chrono>

#include "core/log.hpp"
#include "interact/interaction.hpp"

namespace medspring {

using Clock = std::chrono::steady_clock;

LiveSimulation::LiveSimulation(std::vector<SpringModel> models, const SimulationOptions& options, double rate_hz)
    : m_options(options), m_period_s(1.0 / rate_hz) {
  m_stiffness_factor.fill(1.0);
  m_damping_factor.fill(1.0);
  for (SpringModel& m : models) {
    auto b = std::make_unique<Body>();
    b->base = std::make_unique<SpringModel>(std::move(m));
    b->scaled = std::make_unique<SpringModel>(*b->base);
    b->sim = std::make_unique<Simulation>(*b->scaled, m_options);
    m_published.push_back(b->sim->state().x);
    m_bodies.push_back(std::move(b));
  }
  m_thread = std::thread([this] { loop(); });
}

LiveSimulation::~LiveSimulation() {
  m_running = false;
  if (m_thread.joinable()) m_thread.join();
}

Eigen::VectorXd LiveSimulation::positions(int i) const {
  std::lock_guard<std::mutex> lock(m_mutex);
  return m_published[i];
}

LiveStats LiveSimulation::stats() const {
  std::lock_guard<std::mutex> lock(m_mutex);
  return m_stats;
}

SimulationOptions LiveSimulation::options() const {
  std::lock_guard<std::mutex> lock(m_mutex);
  return m_options;
}

void LiveSimulation::post(std::function<void()> command) {
  std::lock_guard<std::mutex> lock(m_mutex);
  m_commands.push_back(std::move(command));
}

void LiveSimulation::nip(int point, double radius_m) {
  post([this, point, radius_m] {
    for (auto& b : m_bodies) {
      b->sim->clear_tools();
      auto grasp = std::make_shared<Grasp>(surface_points_near(*b->scaled, b->scaled->rest_positions.segment<3>(3 * point), radius_m),
                                           Path{{0.0}, {Vec3::Zero()}}, b->sim->state().time, 1e300);
      b->sim->add(grasp);
    }
  });
}

void LiveSimulation::steer(const Vec3& offset_m) {
  post([this, offset_m] {
    for (auto& b : m_bodies)
      for (const auto& t : b->sim->tools()) {
        if (auto* g = dynamic_cast<Grasp*>(t.get())) g->steer(offset_m);
        if (auto* p = dynamic_cast<Probe*>(t.get())) p->steer(offset_m);
      }
  });
}

void LiveSimulation::push(int point, double radius_m, const Vec3& force_n) {
  post([this, point, radius_m, force_n] {
    for (auto& b : m_bodies) {
      b->sim->clear_tools();
      auto f = std::make_shared<RegionForce>(surface_points_near(*b->scaled, b->scaled->rest_positions.segment<3>(3 * point), radius_m),
                                             force_n, b->sim->state().time, 1e300, 0.05);
      b->sim->add(f);
    }
  });
}

void LiveSimulation::probe(const Vec3& center_m, double radius_m) {
  post([this, center_m, radius_m] {
    for (auto& b : m_bodies) {
      b->sim->clear_tools();
      auto p = std::make_shared<Probe>(Path{{0.0}, {center_m}}, radius_m, b->sim->state().time, 1e300);
      b->sim->add(p);
    }
  });
}

void LiveSimulation::release() {
  post([this] {
    for (auto& b : m_bodies) b->sim->clear_tools();
  });
}

void LiveSimulation::play(const Scenario& scenario) {
  post([this, scenario] {
    rebuild(false);
    for (auto& b : m_bodies) add_actions(*b->sim, *b->scaled, scenario);
  });
}

void LiveSimulation::reset() {
  post([this] { rebuild(false); });
}

void LiveSimulation::set_paused(bool paused) {
  std::lock_guard<std::mutex> lock(m_mutex);
  m_paused = paused;
  m_stats.paused = paused;
}

void LiveSimulation::step_once() {
  std::lock_guard<std::mutex> lock(m_mutex);
  m_step_once = true;
}

void LiveSimulation::set_family_factors(const std::array<double, kSpringFamilies>& stiffness,
                                        const std::array<double, kSpringFamilies>& damping) {
  post([this, stiffness, damping] {
    m_stiffness_factor = stiffness;
    m_damping_factor = damping;
    rebuild(true);
  });
}

void LiveSimulation::set_solver(SolverKind kind, int iterations, double dt) {
  post([this, kind, iterations, dt] {
    {
      std::lock_guard<std::mutex> lock(m_mutex);
      m_options.solver.kind = kind;
      m_options.solver.iterations = iterations;
      m_options.dt = dt;
    }
    rebuild(true);
  });
}

void LiveSimulation::rebuild(bool keep_state) {
  // New parameters mean a new solver (its factor); the motion carries over, and so do the tools.
  for (auto& b : m_bodies) {
    const SimState state = b->sim->state();
    auto scaled = std::make_unique<SpringModel>(*b->base);
    for (int f = 0; f < kSpringFamilies; ++f) {
      const FamilyParameters& p = b->base->families[f];
      if (p.stiffness > 0 || p.damping > 0)
        set_family_parameters(*scaled, static_cast<SpringFamily>(f), {p.stiffness * m_stiffness_factor[f], p.damping * m_damping_factor[f]});
    }
    auto sim = std::make_unique<Simulation>(*scaled, m_options);
    if (keep_state) {
      sim->state() = state;
      for (const auto& t : b->sim->tools()) sim->add(t);  // a scenario's actions as well as the hand's
    }
    b->sim = std::move(sim);
    b->scaled = std::move(scaled);
  }
}

void LiveSimulation::loop() {
  auto next = Clock::now();
  auto window_start = next;
  long window_steps = 0;
  double window_busy = 0;
  const auto period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(m_period_s));
  while (m_running) {
    std::vector<std::function<void()>> commands;
    bool step = false;
    {
      std::lock_guard<std::mutex> lock(m_mutex);
      commands.swap(m_commands);
      step = (!m_paused || m_step_once) && m_stats.error.empty();
      m_step_once = false;
    }
    for (auto& c : commands) {
      try {
        c();
      } catch (const std::exception& e) {
        logger().warn("view: {}", e.what());
      }
    }
    if (step) {
      const auto t0 = Clock::now();
      std::string error;
      try {
        for (auto& b : m_bodies) b->sim->step();
      } catch (const std::exception& e) {
        error = e.what();
      }
      const auto t1 = Clock::now();
      window_busy += std::chrono::duration<double>(t1 - t0).count();
      ++window_steps;
      std::lock_guard<std::mutex> lock(m_mutex);
      for (size_t i = 0; i < m_bodies.size(); ++i) m_published[i] = m_bodies[i]->sim->state().x;
      m_stats.sim_time = m_bodies[0]->sim->state().time;
      m_stats.tool_force.resize(m_bodies.size());
      for (size_t i = 0; i < m_bodies.size(); ++i) m_stats.tool_force[i] = m_bodies[i]->sim->tool_force();
      ++m_stats.steps;
      if (!error.empty()) m_stats.error = error;
    }
    const auto now = Clock::now();
    const double window = std::chrono::duration<double>(now - window_start).count();
    if (window >= 0.5) {
      std::lock_guard<std::mutex> lock(m_mutex);
      m_stats.rate_hz = window_steps / window;
      m_stats.step_us = window_steps > 0 ? 1e6 * window_busy / window_steps : 0;
      window_start = now;
      window_steps = 0;
      window_busy = 0;
    }
    // A fixed rate: sleep to the next tick; after falling behind, start counting afresh
    // rather than rushing to catch up.
    next += period;
    if (now > next + 50 * period) next = now;
    std::this_thread::sleep_until(next);
  }
}

}  // namespace medspring
