// Scenarios: the JSON timeline read and written back, its errors naming the field, regions
// resolved on a model, the presets sized for the model, shape measures, and a run's outputs
// (whole, deterministic, or none at all on error).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>

#include "expect_input_error.hpp"
#include "medspring/core/error.hpp"
#include "medspring/mesh/icosphere.hpp"
#include "medspring/model/surface_model.hpp"
#include "medspring/scenario/run.hpp"
#include "medspring/scenario/scenario.hpp"
#include "test_support.hpp"

using namespace medspring;
using medspring::test::expect_input_error;
using medspring::test::TempDir;
namespace fs = std::filesystem;

namespace {

const SpringModel& sphere(int level) {
  // Built once per level: presets and runs reuse them.
  static std::map<int, SpringModel> models;
  auto it = models.find(level);
  if (it == models.end())
    it = models.emplace(level, build_surface_model(make_icosphere(level, 30.0))).first;
  return it->second;
}

// A scenario using every kind of action.
nlohmann::json all_actions_doc() {
  return nlohmann::json::parse(R"({
    "format": "medspring-scenario", "version": 1, "name": "all-four", "duration_s": 2.0,
    "solver": {"kind": "implicit", "iterations": 7, "tolerance": 2e-4, "dt_s": 0.002, "threads": 2},
    "gravity": [0, 0, -9.81],
    "actions": [
      {"type": "force", "region": {"pole": "superior", "radius_mm": 8}, "force_n": [0, 0, -0.5],
       "start_s": 0.1, "end_s": 1.0, "ramp_s": 0.2},
      {"type": "grasp", "region": {"center_mm": [30, 0, 0], "radius_mm": 5, "falloff": "none"}, "start_s": 0.2,
       "path": [{"t_s": 0.2, "offset_mm": [0, 0, 0]}, {"t_s": 0.7, "offset_mm": [10, 0, 0]}]},
      {"type": "grasp", "region": {"points": [3, 1, 3]}, "start_s": 0.3, "release_s": 1.2,
       "path": [{"t_s": 0.3, "offset_mm": [0, 0, 5]}]},
      {"type": "release", "at_s": 1.5},
      {"type": "release", "at_s": 1.6, "of": 1},
      {"type": "probe", "radius_mm": 4, "start_s": 0, "end_s": 1.8,
       "path": [{"t_s": 0, "center_mm": [0, -40, 0]}, {"t_s": 1, "center_mm": [0, -25, 0]}]},
      {"type": "force", "region": {"center_mm": [0, 0, -30], "radius_mm": 6}, "force_n": [1, 2, 3]}
    ]})");
}

// A one-action scenario document around `action`.
nlohmann::json one_action(const nlohmann::json& action) {
  return {
      {"format", "medspring-scenario"}, {"version", 1}, {"duration_s", 1.0}, {"actions", {action}}};
}

nlohmann::json grasp_at_top(double start = 0.0) {
  return {{"type", "grasp"},
          {"region", {{"pole", "superior"}, {"radius_mm", 6}}},
          {"start_s", start},
          {"path",
           {{{"t_s", start}, {"offset_mm", {0, 0, 0}}},
            {{"t_s", start + 0.1}, {"offset_mm", {0, 0, 4}}}}}};
}

void expect_same_scenario(const Scenario& a, const Scenario& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.duration, b.duration);
  EXPECT_EQ(a.simulation.solver.kind, b.simulation.solver.kind);
  EXPECT_EQ(a.simulation.solver.iterations, b.simulation.solver.iterations);
  EXPECT_EQ(a.simulation.solver.tolerance, b.simulation.solver.tolerance);
  EXPECT_EQ(a.simulation.solver.threads, b.simulation.solver.threads);
  EXPECT_EQ(a.simulation.dt, b.simulation.dt);
  EXPECT_EQ(a.simulation.gravity, b.simulation.gravity);
  ASSERT_EQ(a.actions.size(), b.actions.size());
  for (size_t k = 0; k < a.actions.size(); ++k) {
    const Action &x = a.actions[k], &y = b.actions[k];
    SCOPED_TRACE("action " + std::to_string(k));
    EXPECT_EQ(x.type, y.type);
    EXPECT_EQ(x.start, y.start);
    EXPECT_EQ(x.end, y.end);
    EXPECT_EQ(x.ramp, y.ramp);
    EXPECT_EQ(x.force_n, y.force_n);
    EXPECT_EQ(x.of, y.of);
    EXPECT_EQ(x.path_t, y.path_t);
    EXPECT_EQ(x.path_mm, y.path_mm);
    if (x.type == Action::Type::Probe) {
      EXPECT_EQ(x.radius_mm, y.radius_mm);
    }
    if (x.type == Action::Type::Force || x.type == Action::Type::Grasp) {
      EXPECT_EQ(x.region.kind, y.region.kind);
      EXPECT_EQ(x.region.points, y.region.points);
      if (x.region.kind != Region::Kind::Points) {
        EXPECT_EQ(x.region.radius_mm, y.region.radius_mm);
        EXPECT_EQ(x.region.falloff, y.region.falloff);
        EXPECT_EQ(x.region.pole, y.region.pole);
        EXPECT_EQ(x.region.center_mm, y.region.center_mm);
      }
    }
  }
}

using medspring::test::slurp;

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

// Every file under `dir`, relative to it.
std::vector<std::string> files_under(const fs::path& dir) {
  std::vector<std::string> out;
  if (!fs::exists(dir)) return out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) out.push_back(fs::relative(e.path(), dir).string());
  std::sort(out.begin(), out.end());
  return out;
}

// A short grasp on the top, every output on.
Scenario short_grasp() {
  Scenario s = scenario_from_json(one_action(grasp_at_top()), "short");
  s.duration = 0.1;
  return s;
}

}  // namespace

TEST(Scenario, ReadsEveryActionType) {
  const Scenario s = scenario_from_json(all_actions_doc(), "all.json");
  EXPECT_EQ(s.name, "all-four");
  EXPECT_EQ(s.duration, 2.0);
  EXPECT_EQ(s.simulation.solver.kind, SolverKind::ImplicitEuler);
  EXPECT_EQ(s.simulation.solver.iterations, 7);
  EXPECT_EQ(s.simulation.solver.tolerance, 2e-4);
  EXPECT_EQ(s.simulation.solver.threads, 2);
  EXPECT_EQ(s.simulation.dt, 0.002);
  EXPECT_EQ(s.simulation.gravity, Vec3(0, 0, -9.81));
  ASSERT_EQ(s.actions.size(), 7u);

  const Action& force = s.actions[0];
  EXPECT_EQ(force.type, Action::Type::Force);
  EXPECT_EQ(force.region.kind, Region::Kind::Pole);
  EXPECT_EQ(force.region.pole, "superior");
  EXPECT_EQ(force.region.radius_mm, 8.0);
  EXPECT_EQ(force.region.falloff, Region::Falloff::Smooth);  // the default
  EXPECT_EQ(force.force_n, Vec3(0, 0, -0.5));
  EXPECT_EQ(force.start, 0.1);
  EXPECT_EQ(force.end, 1.0);
  EXPECT_EQ(force.ramp, 0.2);

  const Action& grasp = s.actions[1];
  EXPECT_EQ(grasp.type, Action::Type::Grasp);
  EXPECT_EQ(grasp.region.kind, Region::Kind::Sphere);
  EXPECT_EQ(grasp.region.center_mm, Vec3(30, 0, 0));
  EXPECT_EQ(grasp.region.falloff, Region::Falloff::None);
  EXPECT_EQ(grasp.start, 0.2);
  EXPECT_GT(grasp.end, 1e299);  // no release_s: held until a release says otherwise
  EXPECT_EQ(grasp.path_t, (std::vector<double>{0.2, 0.7}));
  EXPECT_EQ(grasp.path_mm, (std::vector<Vec3>{Vec3::Zero(), Vec3(10, 0, 0)}));

  const Action& grasp2 = s.actions[2];
  EXPECT_EQ(grasp2.region.kind, Region::Kind::Points);
  EXPECT_EQ(grasp2.region.points, (std::vector<int>{3, 1, 3}));
  EXPECT_EQ(grasp2.end, 1.2);

  // A release without "of" ends the last grasp before it; with "of", the one named.
  EXPECT_EQ(s.actions[3].type, Action::Type::Release);
  EXPECT_EQ(s.actions[3].start, 1.5);
  EXPECT_EQ(s.actions[3].of, 2);
  EXPECT_EQ(s.actions[4].of, 1);

  const Action& probe = s.actions[5];
  EXPECT_EQ(probe.type, Action::Type::Probe);
  EXPECT_EQ(probe.radius_mm, 4.0);
  EXPECT_EQ(probe.end, 1.8);
  EXPECT_EQ(probe.path_mm.back(), Vec3(0, -25, 0));

  // Defaults: a force from 0 with no ramp, never ending.
  EXPECT_EQ(s.actions[6].start, 0.0);
  EXPECT_EQ(s.actions[6].ramp, 0.0);
  EXPECT_GT(s.actions[6].end, 1e299);
}

TEST(Scenario, JsonRoundTrip) {
  const Scenario s = scenario_from_json(all_actions_doc(), "all.json");
  const nlohmann::json doc = scenario_to_json(s);
  const Scenario back = scenario_from_json(doc, "again.json");
  expect_same_scenario(s, back);
  EXPECT_EQ(scenario_to_json(back), doc);  // and the document is stable
}

TEST(Scenario, NameDefaultsToTheFileStem) {
  nlohmann::json doc = all_actions_doc();
  doc.erase("name");
  EXPECT_EQ(scenario_from_json(doc, "runs/pull-left.json").name, "pull-left");
}

TEST(Scenario, UnknownActionIsRefused) {
  expect_input_error(
      [] {
        scenario_from_json(one_action({{"type", "squeeze"}}), "s.json");
      },
      {"s.json", "actions[0].type", "squeeze"});
  expect_input_error(
      [] {
        scenario_from_json(one_action({{"at_s", 1}}), "s.json");
      },
      {"actions[0]", "type"});
}

TEST(Scenario, NegativeTimesAreRefused) {
  nlohmann::json a = grasp_at_top();
  a["start_s"] = -0.5;
  expect_input_error([&] { scenario_from_json(one_action(a), "s.json"); }, {"actions[0].start_s"});
  a = grasp_at_top();
  a["path"][1]["t_s"] = -1;
  expect_input_error([&] { scenario_from_json(one_action(a), "s.json"); }, {"actions[0].path[1]"});
  nlohmann::json f = {{"type", "force"},
                      {"region", {{"pole", "superior"}}},
                      {"force_n", {0, 0, -1}},
                      {"ramp_s", -0.1}};
  expect_input_error([&] { scenario_from_json(one_action(f), "s.json"); }, {"actions[0].ramp_s"});
}

TEST(Scenario, TimesOutOfOrderAreRefused) {
  nlohmann::json a = grasp_at_top(0.5);
  a["path"][1]["t_s"] = 0.2;  // before the keyframe before it
  expect_input_error([&] { scenario_from_json(one_action(a), "s.json"); },
                     {"actions[0].path[1].t_s"});
  nlohmann::json f = {{"type", "force"},
                      {"region", {{"pole", "superior"}}},
                      {"force_n", {0, 0, -1}},
                      {"start_s", 1.0},
                      {"end_s", 0.5}};
  expect_input_error([&] { scenario_from_json(one_action(f), "s.json"); },
                     {"actions[0]", "ends before it starts"});
}

TEST(Scenario, ReleaseOfNoGraspIsRefused) {
  expect_input_error(
      [] {
        scenario_from_json(one_action({{"type", "release"}, {"at_s", 1}}), "s.json");
      },
      {"actions[0]", "grasp"});
  // "of" must name an earlier grasp, not a force or itself.
  nlohmann::json doc =
      one_action({{"type", "force"}, {"region", {{"pole", "superior"}}}, {"force_n", {0, 0, -1}}});
  doc["actions"].push_back({{"type", "release"}, {"at_s", 1}, {"of", 0}});
  expect_input_error([&] { scenario_from_json(doc, "s.json"); }, {"actions[1]"});
  doc = one_action(grasp_at_top());
  doc["actions"].push_back({{"type", "release"}, {"at_s", 1}, {"of", 1}});
  expect_input_error([&] { scenario_from_json(doc, "s.json"); }, {"actions[1]"});
  doc = one_action(grasp_at_top());
  doc["actions"].push_back({{"type", "release"}});
  expect_input_error([&] { scenario_from_json(doc, "s.json"); }, {"actions[1]", "at_s"});
}

TEST(Scenario, DurationMustBePositive) {
  for (double d : {0.0, -1.0}) {
    nlohmann::json doc = one_action(grasp_at_top());
    doc["duration_s"] = d;
    expect_input_error([&] { scenario_from_json(doc, "s.json"); }, {"s.json", "duration_s"});
  }
  nlohmann::json doc = one_action(grasp_at_top());
  doc.erase("duration_s");
  expect_input_error([&] { scenario_from_json(doc, "s.json"); }, {"duration_s"});
}

TEST(Scenario, WrongFormatOrVersionIsRefused) {
  nlohmann::json doc = one_action(grasp_at_top());
  doc["version"] = 2;
  expect_input_error([&] { scenario_from_json(doc, "s.json"); }, {"s.json", "version"});
  doc = one_action(grasp_at_top());
  doc["format"] = "medspring-model";
  expect_input_error([&] { scenario_from_json(doc, "s.json"); }, {"s.json", "format"});
}

TEST(Scenario, TopLevelFieldsOfTheWrongTypeAreInputErrors) {
  // A number where a string belongs is malformed input, not a JSON library error.
  nlohmann::json doc = one_action(grasp_at_top());
  doc["format"] = 7;
  expect_input_error([&] { scenario_from_json(doc, "s.json"); }, {"s.json"});
  doc = one_action(grasp_at_top());
  doc["name"] = 7;
  expect_input_error([&] { scenario_from_json(doc, "s.json"); }, {"s.json", "name"});
}

TEST(Scenario, BadSolverSettingsAreRefused) {
  nlohmann::json doc = one_action(grasp_at_top());
  doc["solver"] = {{"kind", "runge-kutta"}};
  expect_input_error([&] { scenario_from_json(doc, "s.json"); }, {"solver.kind", "runge-kutta"});
  doc["solver"] = {{"iterations", 0}};
  expect_input_error([&] { scenario_from_json(doc, "s.json"); }, {"solver.iterations"});
  doc["solver"] = {{"dt_s", 0}};
  expect_input_error([&] { scenario_from_json(doc, "s.json"); }, {"solver.dt_s"});
  for (const nlohmann::json& bad :
       {nlohmann::json(-1e-4), nlohmann::json(1.0), nlohmann::json("tight")}) {
    doc["solver"] = {{"tolerance", bad}};
    expect_input_error([&] { scenario_from_json(doc, "s.json"); }, {"solver.tolerance"});
  }
  doc["solver"] = {{"threads", -1}};
  expect_input_error([&] { scenario_from_json(doc, "s.json"); }, {"solver.threads"});
  doc["solver"] = {{"threads", 0}};  // the solver chooses
  EXPECT_EQ(scenario_from_json(doc, "s.json").simulation.solver.threads, 0);
}

TEST(Scenario, BadRegionsAreRefusedWhenRead) {
  nlohmann::json a = grasp_at_top();
  a["region"] = {{"pole", "upward"}};
  expect_input_error([&] { scenario_from_json(one_action(a), "s.json"); },
                     {"actions[0].region.pole", "upward"});
  a["region"] = {{"radius_mm", 3}};
  expect_input_error([&] { scenario_from_json(one_action(a), "s.json"); }, {"actions[0].region"});
  a["region"] = {{"center_mm", {0, 0, 30}}, {"radius_mm", -2}};
  expect_input_error([&] { scenario_from_json(one_action(a), "s.json"); },
                     {"actions[0].region.radius_mm"});
  a["region"] = {{"center_mm", {0, 0, 30}}, {"falloff", "linear"}};
  expect_input_error([&] { scenario_from_json(one_action(a), "s.json"); },
                     {"actions[0].region.falloff"});
  nlohmann::json p = {
      {"type", "probe"}, {"radius_mm", 0}, {"path", {{{"t_s", 0}, {"center_mm", {0, 0, 40}}}}}};
  expect_input_error([&] { scenario_from_json(one_action(p), "s.json"); },
                     {"actions[0].radius_mm"});
}

TEST(Scenario, RegionThatSelectsNothingIsRefused) {
  const SpringModel& m = sphere(2);
  Region far;
  far.center_mm = Vec3(500, 0, 0);
  far.radius_mm = 1;
  expect_input_error([&] { select_region(m, far, "my region"); }, {"my region", "selects no"});
  // The same region in a scenario fails when its actions are added to a simulation.
  nlohmann::json a = grasp_at_top();
  a["region"] = {{"center_mm", {500, 0, 0}}, {"radius_mm", 1}};
  const Scenario s = scenario_from_json(one_action(a), "far");
  Simulation sim(m, s.simulation);
  expect_input_error([&] { add_actions(sim, m, s); }, {"actions[0].region"});
}

TEST(Scenario, PointRegionsMustNameSurfacePoints) {
  const SpringModel& m = sphere(2);
  Region r;
  r.kind = Region::Kind::Points;
  expect_input_error([&] { select_region(m, r, "pts"); }, {"pts"});
  r.points = {0, m.surface_points};
  expect_input_error([&] { select_region(m, r, "pts"); },
                     {"pts", std::to_string(m.surface_points)});
  r.points = {-1};
  expect_input_error([&] { select_region(m, r, "pts"); }, {"pts", "-1"});
  // Read from a document: an empty list is read, and refused against the model.
  nlohmann::json a = grasp_at_top();
  a["region"] = {{"points", nlohmann::json::array()}};
  const Scenario s = scenario_from_json(one_action(a), "empty");
  Simulation sim(m, s.simulation);
  expect_input_error([&] { add_actions(sim, m, s); }, {"actions[0].region"});
}

TEST(Scenario, SelectRegionFindsThePointsAndTheirFalloff) {
  const SpringModel& m = sphere(2);
  Region r;
  r.kind = Region::Kind::Points;
  r.points = {7, 3, 7};
  std::vector<double> w;
  EXPECT_EQ(select_region(m, r, "pts", &w), (std::vector<int>{3, 7}));  // sorted, once each
  EXPECT_EQ(w, (std::vector<double>{1.0, 1.0}));
  // The superior pole: points within the radius of the top, weighted 1 at the top and less out.
  r = {};
  r.kind = Region::Kind::Pole;
  r.pole = "superior";
  r.radius_mm = 10;
  const std::vector<int> top = select_region(m, r, "top", &w);
  ASSERT_EQ(w.size(), top.size());
  EXPECT_GT(top.size(), 3u);
  double w_max = 0;
  for (size_t k = 0; k < top.size(); ++k) {
    const Vec3 p = 1e3 * m.rest_positions.segment<3>(3 * top[k]);
    EXPECT_LE((p - Vec3(0, 0, 30)).norm(), 10 + 1e-9);
    EXPECT_GT(w[k], 0.0);
    EXPECT_LE(w[k], 1.0);
    w_max = std::max(w_max, w[k]);
  }
  EXPECT_NEAR(w_max, 1.0, 1e-9);
  // Plateau: full weight out to half the radius, then falling, never above 1.
  r.falloff = Region::Falloff::Plateau;
  const std::vector<int> top_plateau = select_region(m, r, "top", &w);
  ASSERT_EQ(top_plateau, top);
  int inner = 0, outer_below = 0;
  for (size_t k = 0; k < top.size(); ++k) {
    const double d = (1e3 * m.rest_positions.segment<3>(3 * top[k]) - Vec3(0, 0, 30)).norm();
    if (d <= 5) {
      EXPECT_EQ(w[k], 1.0);
      ++inner;
    } else {
      EXPECT_LE(w[k], 1.0);
      outer_below += w[k] < 1.0;
    }
  }
  EXPECT_GT(inner, 0);
  EXPECT_GT(outer_below, 0);
  r.falloff = Region::Falloff::None;
  select_region(m, r, "top", &w);
  for (double x : w) EXPECT_EQ(x, 1.0);
}

TEST(Scenario, PresetsFitTheModel) {
  const SpringModel& m = sphere(3);
  ASSERT_EQ(preset_names(),
            (std::vector<std::string>{"global-force", "grasp", "release", "probe"}));
  for (const std::string& name : preset_names()) {
    SCOPED_TRACE(name);
    const Scenario s = make_preset(name, m);
    EXPECT_EQ(s.name, name);
    EXPECT_FALSE(s.actions.empty());
    EXPECT_GT(s.duration, 0);
    // Its regions select points on this model, and it survives a trip through JSON.
    Simulation sim(m, s.simulation);
    EXPECT_NO_THROW(add_actions(sim, m, s));
    EXPECT_FALSE(sim.tools().empty());
    expect_same_scenario(s, scenario_from_json(scenario_to_json(s), name));
    for (const Action& a : s.actions) {
      if (a.end < 1e299 && a.type != Action::Type::Release) {
        EXPECT_LE(a.end, s.duration);
      }
    }
  }
  const Scenario release = make_preset("release", m);
  ASSERT_EQ(release.actions.size(), 2u);
  EXPECT_EQ(release.actions[0].type, Action::Type::Grasp);
  EXPECT_EQ(release.actions[1].type, Action::Type::Release);
  EXPECT_EQ(release.actions[1].of, 0);
  EXPECT_LT(release.actions[1].start, release.duration);
  EXPECT_EQ(make_preset("probe", m).actions[0].type, Action::Type::Probe);
  expect_input_error([&] { make_preset("squash", m); }, {"squash"});
}

TEST(Scenario, GlobalForcePushesTheTopDownByAboutAThird) {
  const SpringModel& m = sphere(3);
  const Scenario s = make_preset("global-force", m);
  ASSERT_EQ(s.actions.size(), 1u);
  const Action& a = s.actions[0];
  ASSERT_EQ(a.type, Action::Type::Force);
  // Straight down (inferior, -z in LPS), on the superior pole.
  EXPECT_LT(a.force_n.z(), 0);
  EXPECT_NEAR(a.force_n.x(), 0, 1e-12);
  EXPECT_NEAR(a.force_n.y(), 0, 1e-12);
  EXPECT_EQ(a.region.pole, "superior");
  // Run it until the force lets go: the top, weighted as the force is, goes down by a good
  // part of the 60 mm height (the preset aims at a third).
  std::vector<double> w;
  const std::vector<int> pts = select_region(m, a.region, "top", &w);
  Simulation sim(m, s.simulation);
  add_actions(sim, m, s);
  const int steps = static_cast<int>(std::lround(a.end / s.simulation.dt)) - 1;
  for (int k = 0; k < steps; ++k) sim.step();
  double push = 0, wsum = 0;
  for (size_t k = 0; k < pts.size(); ++k) {
    push -= w[k] * (sim.state().x[3 * pts[k] + 2] - m.rest_positions[3 * pts[k] + 2]);
    wsum += w[k];
  }
  const double fraction = push / wsum / 0.060;
  EXPECT_GT(fraction, 0.15);
  EXPECT_LT(fraction, 0.6);
  // A smaller target asks for a smaller force.
  const Scenario gentle = make_preset("global-force", m, 0.1);
  EXPECT_LT(std::abs(gentle.actions[0].force_n.z()), std::abs(a.force_n.z()));
}

TEST(Scenario, LoadScenarioTakesPresetsAndFiles) {
  const SpringModel& m = sphere(2);
  EXPECT_EQ(load_scenario("grasp", m).name, "grasp");
  TempDir dir("scenario");
  const fs::path file = dir / "mine.json";
  std::ofstream(file) << all_actions_doc().dump(1);
  expect_same_scenario(load_scenario(file.string(), m), scenario_from_json(all_actions_doc(), "x"));
  expect_input_error([&] { load_scenario((dir / "nothing.json").string(), m); }, {"nothing.json"});
  std::ofstream(dir / "bad.json") << "{ not json";
  expect_input_error([&] { load_scenario((dir / "bad.json").string(), m); }, {"bad.json"});
}

// The older names: presets "nip" and "poke", the action "nip" (the paper's word).
TEST(Scenario, TheOlderNamesStillRead) {
  const SpringModel& m = sphere(2);
  expect_same_scenario(load_scenario("nip", m), load_scenario("grasp", m));
  expect_same_scenario(load_scenario("poke", m), load_scenario("probe", m));
  EXPECT_EQ(load_scenario("poke", m).name, "probe");
  nlohmann::json doc = all_actions_doc();
  doc["actions"][1]["type"] = "nip";
  expect_same_scenario(scenario_from_json(doc, "old.json"),
                       scenario_from_json(all_actions_doc(), "x"));
}

TEST(MeasureShape, RestStateIsUndeformed) {
  const SpringModel& m = sphere(3);
  const ShapeMetrics s = measure_shape(m, m.rest_positions);
  EXPECT_DOUBLE_EQ(s.volume_ratio, 1.0);
  EXPECT_EQ(s.max_disp_mm, 0.0);
  EXPECT_EQ(s.rms_disp_mm, 0.0);
  EXPECT_EQ(s.inverted_triangles, 0);
  EXPECT_EQ(s.self_intersections, 0);
  // The inscribed icosphere holds a little less than the 30 mm sphere's 113.1 ml.
  const double sphere_ml = 4.0 / 3.0 * M_PI * 30.0 * 30.0 * 30.0 / 1000.0;
  EXPECT_LT(s.volume_ml, sphere_ml);
  EXPECT_GT(s.volume_ml, 0.98 * sphere_ml);
}

TEST(MeasureShape, ShrinkingScalesVolumeAndDisplacement) {
  const SpringModel& m = sphere(3);
  const ShapeMetrics s = measure_shape(m, 0.9 * m.rest_positions);  // the centre is the origin
  EXPECT_NEAR(s.volume_ratio, 0.729, 1e-9);
  EXPECT_NEAR(s.max_disp_mm, 3.0, 1e-9);  // 10% of 30 mm, every point
  EXPECT_NEAR(s.rms_disp_mm, 3.0, 1e-9);
  EXPECT_EQ(s.inverted_triangles, 0);
  EXPECT_EQ(s.self_intersections, 0);
}

TEST(MeasureShape, MirroredSurfaceHasInvertedTriangles) {
  const SpringModel& m = sphere(2);
  Eigen::VectorXd x = m.rest_positions;
  for (int i = 0; i < m.num_points(); ++i) x[3 * i] = -x[3 * i];
  const ShapeMetrics s = measure_shape(m, x);
  EXPECT_GT(s.inverted_triangles, 0);
  EXPECT_NEAR(s.volume_ratio, -1.0, 1e-9);  // turned inside out
}

TEST(MeasureShape, PointPushedThroughCountsCrossings) {
  // The top vertex pushed through the bottom: its triangles pierce the far side.
  const SpringModel& m = sphere(2);
  int top = 0;
  for (int i = 1; i < m.surface_points; ++i)
    if (m.rest_positions[3 * i + 2] > m.rest_positions[3 * top + 2]) top = i;
  Eigen::VectorXd x = m.rest_positions;
  x.segment<3>(3 * top) = Vec3(0.001, 0.001, -0.036);
  const ShapeMetrics s = measure_shape(m, x);
  EXPECT_GT(s.self_intersections, 0);
  EXPECT_GT(s.inverted_triangles, 0);
  EXPECT_NEAR(s.max_disp_mm,
              (Vec3(1, 1, -36) - 1e3 * Vec3(m.rest_positions.segment<3>(3 * top))).norm(), 1e-9);
}

TEST(RunScenario, WritesEveryOutput) {
  const SpringModel& m = sphere(2);
  const Scenario s = short_grasp();  // 0.1 s at 1 ms: 100 steps
  TempDir dir("run");
  const fs::path out = dir / "out";
  RunOptions o;
  o.frame_every = 10;
  o.progress = false;
  const nlohmann::json summary = run_scenario(m, s, out.string(), o);

  EXPECT_TRUE(fs::is_regular_file(out / "frames.pvd"));
  EXPECT_TRUE(fs::is_regular_file(out / "frames/frame_00000.vtp"));
  EXPECT_TRUE(fs::is_regular_file(out / "frames/frame_00010.vtp"));  // 0, 10, ..., 100
  EXPECT_FALSE(fs::exists(out / "frames/frame_00011.vtp"));
  EXPECT_TRUE(fs::is_regular_file(out / "summary.json"));
  EXPECT_TRUE(fs::is_regular_file(out / "scenario.json"));
  // Nothing half-written or temporary is left.
  for (const std::string& f : files_under(out))
    EXPECT_EQ(f.find("partial"), std::string::npos) << f;

  const std::string pvd = slurp(out / "frames.pvd");
  size_t datasets = 0;
  for (size_t p = pvd.find("<DataSet"); p != std::string::npos; p = pvd.find("<DataSet", p + 1))
    ++datasets;
  EXPECT_EQ(datasets, 11u);

  // metrics.csv: a header, then the rest state and a row every 10 ms.
  const std::vector<std::string> rows = lines_of(slurp(out / "metrics.csv"));
  ASSERT_EQ(rows.size(), 1u + 11u);
  for (const char* col : {"time_s", "volume_ratio", "inverted_triangles", "tool_force_n"})
    EXPECT_NE(rows[0].find(col), std::string::npos) << col;
  EXPECT_EQ(rows[1].substr(0, 2), "0,");
  // The grasp pulled on the tissue, and it was felt by the end.
  EXPECT_GT(summary["max_tool_force_n"].get<double>(), 0.0);
  EXPECT_GT(summary["max_displacement_mm"].get<double>(), 1.0);
  EXPECT_EQ(summary["steps"], 100);
  EXPECT_EQ(summary["frames"], 11);
  EXPECT_EQ(summary["max_inverted_triangles"], 0);

  // summary.json is the returned summary; scenario.json reads back as the scenario run.
  EXPECT_EQ(nlohmann::json::parse(slurp(out / "summary.json"))["steps"], 100);
  expect_same_scenario(
      s, scenario_from_json(nlohmann::json::parse(slurp(out / "scenario.json")), "scenario.json"));
}

TEST(RunScenario, IsDeterministic) {
  const SpringModel& m = sphere(2);
  const Scenario s = short_grasp();
  TempDir dir("run");
  RunOptions o;
  o.frame_every = -1;  // no frames: only the numbers
  o.progress = false;
  run_scenario(m, s, (dir / "a").string(), o);
  run_scenario(m, s, (dir / "b").string(), o);
  const std::string a = slurp(dir / "a" / "metrics.csv"), b = slurp(dir / "b" / "metrics.csv");
  EXPECT_FALSE(a.empty());
  EXPECT_EQ(a, b);
  EXPECT_FALSE(fs::exists(dir / "a" / "frames.pvd"));
}

TEST(RunScenario, ScenarioThatDoesNotFitWritesNothing) {
  const SpringModel& m = sphere(2);
  nlohmann::json a = grasp_at_top();
  a["region"] = {{"center_mm", {500, 0, 0}}, {"radius_mm", 1}};
  const Scenario s = scenario_from_json(one_action(a), "far");
  TempDir dir("run");
  RunOptions o;
  o.progress = false;
  const fs::path fresh = dir / "new";
  expect_input_error([&] { run_scenario(m, s, fresh.string(), o); }, {"actions[0].region"});
  EXPECT_TRUE(files_under(fresh).empty());
  // Into an existing empty folder: it stays empty.
  const fs::path existing = dir / "existing";
  fs::create_directories(existing);
  expect_input_error([&] { run_scenario(m, s, existing.string(), o); }, {"actions[0].region"});
  EXPECT_TRUE(fs::is_empty(existing));
}

TEST(RunScenario, UnstableRunWritesNothing) {
  // A step that cannot be made stable (here a force of NaN newtons, which no JSON file can
  // hold but a program can) ends the run with SimulationError and no outputs: not even the
  // folders staged for them.
  const SpringModel& m = sphere(2);
  Scenario s = short_grasp();
  s.actions[0].type = Action::Type::Force;
  s.actions[0].force_n = Vec3(0, 0, std::nan(""));
  TempDir dir("run");
  const fs::path out = dir / "out";
  RunOptions o;
  o.frame_every = 1;
  o.progress = false;
  EXPECT_THROW(run_scenario(m, s, out.string(), o), SimulationError);
  EXPECT_TRUE(files_under(out).empty());
  EXPECT_FALSE(fs::exists(out)) << "left behind: "
                                << (fs::exists(out / "frames") ? "frames/" : "the folder");
}

// Whole numbers past an int were read with get<int>(), which wraps: 4294967297 iterations ran
// as 1, and point 4294967296 selected point 0 without a word.
TEST(Scenario, WholeNumbersPastAnIntAreRefusedNotWrapped) {
  nlohmann::json doc = one_action(grasp_at_top());
  doc["solver"] = {{"iterations", 4294967297LL}};
  expect_input_error([&] { scenario_from_json(doc, "s.json"); }, {"solver.iterations"});
  doc["solver"] = {{"threads", 18446744073709551615ULL}};
  expect_input_error([&] { scenario_from_json(doc, "s.json"); }, {"solver.threads"});
  nlohmann::json a = grasp_at_top();
  a["region"] = {{"points", {1, 4294967296LL}}};
  expect_input_error([&] { scenario_from_json(one_action(a), "s.json"); },
                     {"actions[0].region.points"});
  nlohmann::json doc2 = one_action(grasp_at_top());
  doc2["actions"].push_back({{"type", "release"}, {"at_s", 1.0}, {"of", 4294967296LL}});
  expect_input_error([&] { scenario_from_json(doc2, "s.json"); }, {"actions[1].of"});
}
