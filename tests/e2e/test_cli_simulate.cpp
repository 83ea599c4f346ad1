// `medspring build` and `simulate` on the phantom kidney: outputs, determinism, and clear
// refusals of bad model files and scenarios.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "e2e/phantom_models.hpp"
#include "medspring/core/png.hpp"
#include "medspring/image/phantom.hpp"
#include "medspring/image/volume_io.hpp"
#include "test_support.hpp"

using namespace medspring;
using medspring::test::dump;
using medspring::test::models;
using medspring::test::run_cli;
using medspring::test::run_cli_with_prefix;
using medspring::test::slurp;
using medspring::test::TempDir;
namespace fs = std::filesystem;

namespace {

nlohmann::json scenario(const nlohmann::json& actions, double duration = 0.1) {
  return {{"format", "medspring-scenario"},
          {"version", 1},
          {"duration_s", duration},
          {"actions", actions}};
}

}  // namespace

TEST(CliSimulate, BuildReportsTheModel) {
  ASSERT_TRUE(models().ok) << models().log;
  const nlohmann::json doc = nlohmann::json::parse(slurp(models().hybrid));
  EXPECT_EQ(doc["format"], "medspring-model");
  EXPECT_EQ(doc["version"], 1);
  EXPECT_GT(doc["report"]["spokes_kept"].get<int>(), 0);
  EXPECT_EQ(doc["report"]["spokes_kept"].get<int>() +
                doc["report"]["spokes_dropped_taken"].get<int>() +
                doc["report"]["spokes_dropped_missed"].get<int>(),
            doc["report"]["spokes"].get<int>());
  EXPECT_TRUE(doc["provenance"].contains("segment"));  // the image and seed behind the surface
  EXPECT_TRUE(doc["families"].contains("tie"));
  EXPECT_FALSE(nlohmann::json::parse(slurp(models().surface))["families"].contains("tie"));
  // The hybrid's volume term (soft tissue's bulk modulus by default); none on the surface alone.
  EXPECT_NEAR(doc["volume"]["modulus"].get<double>(), 5e3 / (3 * (1 - 2 * 0.45)), 1e-6);
  EXPECT_GT(doc["report"]["rest_volume_ml"].get<double>(), 0);
  EXPECT_FALSE(nlohmann::json::parse(slurp(models().surface)).contains("volume"));
}

TEST(CliSimulate, WritesTheTimeSeriesAndTheSameMetricsTwice) {
  ASSERT_TRUE(models().ok) << models().log;
  TempDir out("medspring-sim-out");
  const std::string m = models().hybrid.string();
  const auto a = run_cli("-q simulate --model " + m + " --scenario grasp --frame-every 100 --out " +
                         (out / "a").string());
  ASSERT_EQ(a.status, 0) << a.output;
  const auto b = run_cli("-q simulate --model " + m + " --scenario grasp --frame-every 100 --out " +
                         (out / "b").string());
  ASSERT_EQ(b.status, 0) << b.output;
  for (const char* f :
       {"frames.pvd", "frames/frame_00000.vtp", "metrics.csv", "summary.json", "scenario.json"})
    EXPECT_TRUE(fs::exists(out / "a" / f)) << f;
  const std::string csv = slurp(out / "a" / "metrics.csv");
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "time_s,volume_ml,volume_ratio,max_disp_mm,rms_disp_mm,inverted_triangles,self_"
            "intersections,kinetic_energy_j,"
            "tool_force_n,tool_fx_n,tool_fy_n,tool_fz_n");
  EXPECT_EQ(csv, slurp(out / "b" / "metrics.csv"));  // bit for bit
  const nlohmann::json s = nlohmann::json::parse(slurp(out / "a" / "summary.json"));
  EXPECT_NEAR(s["max_displacement_mm"].get<double>(), 15.0,
              1.0);  // the grasp pulls the grasped points 15 mm
  EXPECT_GT(s["max_tool_force_n"].get<double>(), 0);
  // The resolved scenario reruns as a file, on the other model too.
  const auto c = run_cli("-q simulate --model " + models().surface.string() + " --scenario " +
                         (out / "a" / "scenario.json").string() + " --frame-every -1 --out " +
                         (out / "c").string());
  EXPECT_EQ(c.status, 0) << c.output;
  EXPECT_FALSE(fs::exists(out / "c" / "frames.pvd"));
}

TEST(CliSimulate, BadModelFilesAreRefusedByName) {
  ASSERT_TRUE(models().ok) << models().log;
  TempDir dir("medspring-badmodel");
  const nlohmann::json good = nlohmann::json::parse(slurp(models().hybrid));
  auto expect_refused = [&](const nlohmann::json& doc, const std::string& needle) {
    const fs::path p = dir / "model.json";
    dump(p, doc);
    const auto r = run_cli("-q simulate --model " + p.string() + " --scenario grasp --out " +
                           (dir / "out").string());
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_NE(r.output.find(needle), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(dir / "out")) << "an output folder was left behind";
  };
  nlohmann::json v2 = good;
  v2["version"] = 2;
  expect_refused(v2, "version");
  nlohmann::json spoke = good;
  spoke["families"]["tie"]["springs"]["points"][0][1] = 999999;
  expect_refused(spoke, "families.tie.springs.points[0]");
  nlohmann::json negative = good;
  negative["families"]["tie"]["stiffness"] = -10;
  expect_refused(negative, "negative");
  nlohmann::json volume = good;
  volume["volume"] = {{"modulus", -1}};
  expect_refused(volume, "volume");
  volume["volume"] = "stiff";
  expect_refused(volume, "volume");
  std::ofstream(dir / "broken.json") << "{\"format\": \"medspring-model\", ";
  const auto r = run_cli("-q simulate --model " + (dir / "broken.json").string() +
                         " --scenario grasp --out " + (dir / "o").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("not valid JSON"), std::string::npos) << r.output;
  // An open surface (one triangle) is refused, naming the file, and no model is written.
  std::ofstream(dir / "open.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  const auto open = run_cli("-q build --surface " + (dir / "open.obj").string() +
                            " --surface-only --out " + (dir / "m.json").string());
  EXPECT_EQ(open.status, 2);
  EXPECT_NE(open.output.find("open.obj"), std::string::npos) << open.output;
  EXPECT_NE(open.output.find("not closed"), std::string::npos) << open.output;
  EXPECT_FALSE(fs::exists(dir / "m.json"));
  const auto missing = run_cli("-q build --surface " + (dir / "nope.ply").string() +
                               " --surface-only --out " + (dir / "m.json").string());
  EXPECT_EQ(missing.status, 2);
  EXPECT_NE(missing.output.find("nope.ply"), std::string::npos) << missing.output;
  // A negative bulk modulus is refused by its option's name, and no model is written.
  const fs::path built = models().hybrid.parent_path();
  const auto bulk = run_cli("-q build --surface " + (built / "seg" / "surface.ply").string() +
                            " --medial " + (built / "med" / "medial.json").string() +
                            " --bulk-modulus -5 --out " + (dir / "m.json").string());
  EXPECT_EQ(bulk.status, 2);
  EXPECT_NE(bulk.output.find("--bulk-modulus"), std::string::npos) << bulk.output;
  EXPECT_FALSE(fs::exists(dir / "m.json"));
}

TEST(CliSimulate, BadScenariosAreRefusedByName) {
  ASSERT_TRUE(models().ok) << models().log;
  TempDir dir("medspring-badscenario");
  const nlohmann::json top = {{"pole", "superior"}, {"radius_mm", 10}};
  auto expect_refused = [&](const nlohmann::json& doc, const std::string& needle) {
    const fs::path p = dir / "scenario.json";
    dump(p, doc);
    const auto r = run_cli("-q simulate --model " + models().hybrid.string() + " --scenario " +
                           p.string() + " --out " + (dir / "out").string());
    EXPECT_EQ(r.status, 2) << r.output;
    EXPECT_NE(r.output.find(needle), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(dir / "out"));
  };
  expect_refused(scenario({{{"type", "squeeze"}, {"region", top}}}), "unknown action \"squeeze\"");
  expect_refused(scenario({{{"type", "force"},
                            {"region", {{"center_mm", {900, 900, 900}}, {"radius_mm", 2}}},
                            {"force_n", {0, 0, -1}}}}),
                 "selects no surface point");
  expect_refused(
      scenario({{{"type", "force"}, {"region", top}, {"force_n", {0, 0, -1}}, {"start_s", -0.5}}}),
      "negative");
  expect_refused(scenario({{{"type", "release"}, {"at_s", 0.05}}}), "releases no grasp");
  expect_refused(scenario({}, -1.0), "duration_s");
  const auto preset = run_cli("-q simulate --model " + models().hybrid.string() +
                              " --scenario squash --out " + (dir / "p").string());
  EXPECT_EQ(preset.status, 2);
  EXPECT_NE(preset.output.find("neither a preset"), std::string::npos) << preset.output;
  const auto tolerance = run_cli("-q simulate --model " + models().hybrid.string() +
                                 " --scenario grasp --tolerance 1.5 --out " + (dir / "t").string());
  EXPECT_EQ(tolerance.status, 2);
  EXPECT_NE(tolerance.output.find("--tolerance"), std::string::npos) << tolerance.output;
  EXPECT_FALSE(fs::exists(dir / "t"));
}

TEST(CliSimulate, ResumedRunEndsAsTheUninterruptedOne) {
  ASSERT_TRUE(models().ok) << models().log;
  TempDir dir("medspring-resume");
  const fs::path sc = dir / "grasp.json";
  dump(sc, scenario({{{"type", "grasp"},
                      {"region", {{"pole", "left"}, {"radius_mm", 5}}},
                      {"start_s", 0.01},
                      {"path",
                       {{{"t_s", 0.01}, {"offset_mm", {0, 0, 0}}},
                        {{"t_s", 0.1}, {"offset_mm", {5, 0, 0}}}}}},
                     {{"type", "release"}, {"at_s", 0.13}}},
                    0.2));
  const std::string common = "-q simulate --model " + models().hybrid.string() + " --scenario " +
                             sc.string() + " --frame-every 20 --checkpoint-every 0.05 --out ";
  const auto whole = run_cli(common + (dir / "whole").string());
  ASSERT_EQ(whole.status, 0) << whole.output;
  const auto first = run_cli(common + (dir / "parts").string() + " --stop-at 0.11");
  ASSERT_EQ(first.status, 0) << first.output;
  EXPECT_NE(first.output.find("stopped_at_s"), std::string::npos) << first.output;
  EXPECT_FALSE(fs::exists(dir / "parts" / "summary.json"));
  const std::string checkpoint = (dir / "parts" / "checkpoint.json").string();
  const auto second = run_cli(common + (dir / "parts").string() + " --resume " + checkpoint);
  ASSERT_EQ(second.status, 0) << second.output;
  for (const char* f : {"metrics.csv", "frames.pvd", "scenario.json", "frames/frame_00003.vtp",
                        "frames/frame_00010.vtp"})
    EXPECT_EQ(slurp(dir / "whole" / f), slurp(dir / "parts" / f)) << f;
  nlohmann::json a = nlohmann::json::parse(slurp(dir / "whole" / "summary.json"));
  nlohmann::json b = nlohmann::json::parse(slurp(dir / "parts" / "summary.json"));
  for (nlohmann::json* s : {&a, &b}) {
    s->erase("steps_per_second");
    s->erase("wall_seconds");
  }
  EXPECT_EQ(a, b);
  const nlohmann::json ca = nlohmann::json::parse(slurp(dir / "whole" / "checkpoint.json"));
  const nlohmann::json cb = nlohmann::json::parse(slurp(checkpoint));
  EXPECT_EQ(ca["format"], "medspring-checkpoint");
  EXPECT_EQ(ca["simulation"], cb["simulation"]);  // positions, velocities, tools: bit for bit

  // Another model, another scenario or a broken checkpoint: refused by name, exit 2, nothing
  // written.
  const auto other_model =
      run_cli("-q simulate --model " + models().surface.string() + " --scenario " + sc.string() +
              " --out " + (dir / "x").string() + " --resume " + checkpoint);
  EXPECT_EQ(other_model.status, 2) << other_model.output;
  EXPECT_NE(other_model.output.find("another model"), std::string::npos) << other_model.output;
  const auto other_scenario =
      run_cli(common + (dir / "x").string() + " --iterations 3 --resume " + checkpoint);
  EXPECT_EQ(other_scenario.status, 2) << other_scenario.output;
  EXPECT_NE(other_scenario.output.find("another scenario"), std::string::npos)
      << other_scenario.output;
  std::ofstream(dir / "cut.json") << slurp(checkpoint).substr(0, 300);
  const auto cut =
      run_cli(common + (dir / "x").string() + " --resume " + (dir / "cut.json").string());
  EXPECT_EQ(cut.status, 2) << cut.output;
  EXPECT_NE(cut.output.find("cut.json"), std::string::npos) << cut.output;
  EXPECT_FALSE(fs::exists(dir / "x"));
}
