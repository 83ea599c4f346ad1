// The parameter sweep of the robustness issue: every solver over stiffness 1 to 10^6 N/m,
// steps of 0.1 ms to 1/30 s and loads of one and ten times a preset-sized push, on a surface
// and on a surface with a centre tied to it by springs 100x stiffer (the hybrid's spokes). The
// implicit solvers (implicit Euler, projective with the auto and direct global steps) must finish
// every cell with finite positions and without the guard stepping in; symplectic Euler (and the
// Chebyshev step forced where it warns) either runs or is stopped by the guard with a message
// that says so. Never NaN in the state. Prints the table of cells.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "medspring/interact/simulation.hpp"
#include "medspring/mesh/icosphere.hpp"
#include "medspring/model/surface_model.hpp"
#include "model/stiff_interior.hpp"

using namespace medspring;

namespace {

struct Config {
  const char* name;
  SolverKind kind;
  GlobalStep global;
  bool must_run;  // implicit: must finish without the guard
};

enum class Outcome { Ran, Recovered, Stopped, Failed };

struct Cell {
  Outcome outcome = Outcome::Failed;
  std::string detail;
};

Cell run_cell(const SpringModel& base, const Config& c, double stiffness, double dt, double load) {
  SpringModel m = base;
  for (Spring& s : m.springs)
    s.stiffness = s.family == SpringFamily::Tie ? 100 * stiffness : stiffness;
  SimulationOptions o;
  o.solver.kind = c.kind;
  o.solver.global_step = c.global;
  o.dt = dt;
  Cell cell;
  try {
    Simulation sim(m, o);
    // A push sized like the preset's: about a centimetre against the model's own stiffness
    // (the return springs hold it), times `load`.
    const auto pts = surface_points_near(m, Vec3(0, 0, 0.03), 0.012);
    sim.add(
        std::make_shared<RegionForce>(pts, Vec3(0, 0, -load * stiffness * 0.01), 0.0, 1e9, 0.02));
    const int steps = std::max(30, static_cast<int>(std::lround(0.1 / dt)));
    for (int k = 0; k < steps; ++k) {
      sim.step();
      if (!sim.state().x.allFinite() || !sim.state().v.allFinite()) {
        cell.detail = "non-finite state at step " + std::to_string(k);
        return cell;
      }
    }
    cell.outcome = sim.recovered_steps() > 0 ? Outcome::Recovered : Outcome::Ran;
    cell.detail = std::to_string(sim.recovered_steps()) + " recovered";
  } catch (const SimulationError& e) {
    const std::string what = e.what();
    cell.outcome = what.find("unstable") != std::string::npos ? Outcome::Stopped : Outcome::Failed;
    cell.detail = what;
  } catch (const std::exception& e) {
    cell.detail = std::string("unexpected: ") + e.what();
  }
  return cell;
}

}  // namespace

TEST(Stress, EverySolverOverStiffnessStepAndLoad) {
  const std::vector<Config> configs = {
      {"symplectic", SolverKind::SymplecticEuler, GlobalStep::Auto, false},
      {"implicit", SolverKind::ImplicitEuler, GlobalStep::Auto, true},
      {"projective", SolverKind::Projective, GlobalStep::Auto, true},
      {"direct", SolverKind::Projective, GlobalStep::Direct, true},
      {"chebyshev", SolverKind::Projective, GlobalStep::Chebyshev, false},
  };
  const std::vector<double> stiffnesses = {1, 10, 1e2, 1e3, 1e4, 1e5, 1e6};
  const std::vector<double> steps = {1e-4, 1e-3, 1.0 / 60.0, 1.0 / 30.0};
  const std::vector<double> loads = {1, 10};
  int tried = 0, passed = 0;
  for (bool interior : {false, true}) {
    const SpringModel base =
        interior ? test::stiff_interior_model() : build_surface_model(make_icosphere(2, 30.0));
    for (const Config& c : configs) {
      int ran = 0, recovered = 0, stopped = 0, failed = 0;
      for (double k : stiffnesses)
        for (double dt : steps)
          for (double load : loads) {
            const Cell cell = run_cell(base, c, k, dt, load);
            ++tried;
            const bool ok =
                cell.outcome == Outcome::Ran || (!c.must_run && cell.outcome != Outcome::Failed);
            passed += ok;
            ran += cell.outcome == Outcome::Ran;
            recovered += cell.outcome == Outcome::Recovered;
            stopped += cell.outcome == Outcome::Stopped;
            failed += cell.outcome == Outcome::Failed;
            EXPECT_TRUE(ok) << (interior ? "interior " : "surface ") << c.name << " k " << k
                            << " N/m, dt " << dt << " s, load x" << load << ": " << cell.detail;
          }
      std::printf(
          "stress: %-8s %-10s ran %3d, guard recovered %3d, guard stopped %3d, failed %3d\n",
          interior ? "interior" : "surface", c.name, ran, recovered, stopped, failed);
    }
  }
  std::printf("stress: %d cells tried, %d passed\n", tried, passed);
}
