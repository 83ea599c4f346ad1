// Checkpoints of a scenario run: a run stopped at a checkpoint and resumed ends with the very
// same folder as the run never interrupted (state vectors, metrics rows, frames, summary
// values), for the projective and the symplectic solvers; and a checkpoint that is missing,
// truncated, corrupt, of another version, model or scenario is refused by name, writing nothing.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "expect_input_error.hpp"
#include "medspring/core/error.hpp"
#include "medspring/core/exact_json.hpp"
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

const SpringModel& ball() {
  static const SpringModel m = build_surface_model(make_icosphere(2, 30.0));
  return m;
}

using medspring::test::slurp;

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
}

// Every file under `dir` (relative path -> contents).
std::map<std::string, std::string> folder(const fs::path& dir) {
  std::map<std::string, std::string> out;
  if (!fs::exists(dir)) return out;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) out[fs::relative(e.path(), dir).string()] = slurp(e.path());
  return out;
}

// A grasp pulled out and released, a force and a probe pressing in: every kind of tool state.
Scenario grasp_and_release(SolverKind solver) {
  const nlohmann::json doc = {
      {"format", "medspring-scenario"},
      {"version", 1},
      {"name", "grasp-release"},
      {"duration_s", 0.12},
      {"solver", {{"kind", solver_name(solver)}, {"iterations", 6}, {"dt_s", 0.001}}},
      {"actions",
       {{{"type", "grasp"},
         {"region", {{"pole", "left"}, {"radius_mm", 8}}},
         {"start_s", 0.005},
         {"path",
          {{{"t_s", 0.005}, {"offset_mm", {0, 0, 0}}}, {{"t_s", 0.05}, {"offset_mm", {6, 0, 2}}}}}},
        {{"type", "release"}, {"at_s", 0.07}},
        {{"type", "force"},
         {"region", {{"pole", "superior"}, {"radius_mm", 10}}},
         {"force_n", {0, 0, -0.3}},
         {"start_s", 0.0},
         {"end_s", 0.09},
         {"ramp_s", 0.02}},
        {{"type", "probe"},
         {"radius_mm", 5},
         {"start_s", 0.0},
         {"end_s", 0.1},
         {"path",
          {{{"t_s", 0.0}, {"center_mm", {0, -36, 0}}},
           {{"t_s", 0.06}, {"center_mm", {0, -27, 0}}}}}}}}};
  return scenario_from_json(doc, "grasp-release");
}

RunOptions options() {
  RunOptions o;
  o.frame_every = 10;
  o.progress = false;
  return o;
}

// summary.json without its timings, which cannot be the same.
nlohmann::json summary_values(const fs::path& dir) {
  nlohmann::json s = nlohmann::json::parse(slurp(dir / "summary.json"));
  s.erase("steps_per_second");
  s.erase("wall_seconds");
  return s;
}

// The simulation's state in a checkpoint, decoded.
SimState state_of(const fs::path& checkpoint) {
  const nlohmann::json c = read_checkpoint(checkpoint.string());
  SimState s;
  s.x = exact::read_vector(c["simulation"]["x"], "x");
  s.v = exact::read_vector(c["simulation"]["v"], "v");
  s.time = exact::read_number(c["simulation"]["time"], "time");
  return s;
}

void expect_bitwise_equal(const Eigen::VectorXd& a, const Eigen::VectorXd& b, const char* what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  EXPECT_EQ(std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<size_t>(a.size())), 0)
      << what << " differ";
}

// Everything but the timings: the folders hold the same files with the same bytes.
void expect_same_run(const fs::path& a, const fs::path& b) {
  const auto fa = folder(a), fb = folder(b);
  ASSERT_EQ(fa.size(), fb.size());
  for (const auto& [name, text] : fa) {
    ASSERT_TRUE(fb.count(name)) << name;
    if (name == "summary.json" || name == "checkpoint.json") continue;
    EXPECT_TRUE(text == fb.at(name)) << name << " differs";  // (not printed: frames are long)
  }
  EXPECT_EQ(summary_values(a), summary_values(b));
  const SimState sa = state_of(a / "checkpoint.json"), sb = state_of(b / "checkpoint.json");
  expect_bitwise_equal(sa.x, sb.x, "positions");
  expect_bitwise_equal(sa.v, sb.v, "velocities");
  EXPECT_EQ(std::memcmp(&sa.time, &sb.time, sizeof sa.time), 0);
  // The final checkpoints agree in all but the timings too.
  nlohmann::json ca = read_checkpoint((a / "checkpoint.json").string()),
                 cb = read_checkpoint((b / "checkpoint.json").string());
  for (nlohmann::json* c : {&ca, &cb}) {
    (*c)["runner"].erase("step_seconds");
    (*c)["runner"].erase("wall_seconds");
    c->erase("checksum");
  }
  EXPECT_EQ(ca, cb);
}

class ResumedRun : public ::testing::TestWithParam<SolverKind> {};

}  // namespace

TEST_P(ResumedRun, EqualsTheUninterruptedRunBitForBit) {
  const SpringModel& m = ball();
  const Scenario s = grasp_and_release(GetParam());
  TempDir dir("checkpoint");
  RunOptions o = options();

  // The reference, with checkpoints along the way, and the same run without any.
  o.checkpoint_every = 0.025;
  const nlohmann::json whole = run_scenario(m, s, (dir / "whole").string(), o);
  RunOptions plain = options();
  run_scenario(m, s, (dir / "plain").string(), plain);
  EXPECT_EQ(slurp(dir / "whole" / "metrics.csv"), slurp(dir / "plain" / "metrics.csv"));
  EXPECT_GT(whole["max_tool_force_n"].get<double>(), 0.0);

  // Stopped while the grasp holds and the probe presses, then resumed into the same folder.
  RunOptions first = o;
  first.stop_at = 0.033;
  const nlohmann::json stopped = run_scenario(m, s, (dir / "parts").string(), first);
  ASSERT_TRUE(stopped.contains("stopped_at_s"));
  EXPECT_EQ(stopped["step"], 33);
  EXPECT_FALSE(fs::exists(dir / "parts" / "summary.json"));
  const nlohmann::json mid = read_checkpoint((dir / "parts" / "checkpoint.json").string());
  EXPECT_EQ(mid["step"], 33);
  EXPECT_TRUE(mid["simulation"]["tools"][0]["holding"].get<bool>());  // the grasp holds
  fs::copy_file(dir / "parts" / "checkpoint.json", dir / "at33.json");

  RunOptions second = o;
  second.resume = (dir / "parts" / "checkpoint.json").string();
  run_scenario(m, s, (dir / "parts").string(), second);
  expect_same_run(dir / "whole", dir / "parts");

  // Resumed into another folder: the frames before the checkpoint are taken from beside it.
  fs::create_directories(dir / "saved");
  fs::copy(dir / "parts" / "frames", dir / "saved" / "frames");
  fs::copy_file(dir / "at33.json", dir / "saved" / "checkpoint.json");
  RunOptions elsewhere = options();
  elsewhere.resume = (dir / "saved" / "checkpoint.json").string();
  elsewhere.checkpoint_every = 0.025;
  run_scenario(m, s, (dir / "moved").string(), elsewhere);
  expect_same_run(dir / "whole", dir / "moved");

  // A run killed after its checkpoint at 33 ms had written further frames: resumed from that
  // checkpoint, it rewrites them the same.
  RunOptions again = o;
  again.resume = (dir / "at33.json").string();
  again.stop_at = 0.081;  // past the release
  run_scenario(m, s, (dir / "parts").string(), again);
  again.stop_at = 0;
  again.resume = (dir / "parts" / "checkpoint.json").string();
  EXPECT_EQ(read_checkpoint(again.resume)["step"], 81);
  fs::copy_file(dir / "at33.json", dir / "parts" / "older.json");
  again.resume = (dir / "parts" / "older.json").string();
  run_scenario(m, s, (dir / "parts").string(), again);
  fs::remove(dir / "parts" / "older.json");
  expect_same_run(dir / "whole", dir / "parts");
}

INSTANTIATE_TEST_SUITE_P(Solvers, ResumedRun,
                         ::testing::Values(SolverKind::Projective, SolverKind::SymplecticEuler),
                         [](const auto& info) { return std::string(solver_name(info.param)); });

TEST(Checkpoint, ResumingAFinishedRunWritesItAgain) {
  const SpringModel& m = ball();
  Scenario s = grasp_and_release(SolverKind::Projective);
  s.duration = 0.03;
  TempDir dir("checkpoint");
  RunOptions o = options();
  o.checkpoint_every = 0.01;
  run_scenario(m, s, (dir / "a").string(), o);
  const auto before = folder(dir / "a");
  o.resume = (dir / "a" / "checkpoint.json").string();
  run_scenario(m, s, (dir / "a").string(), o);
  const auto after = folder(dir / "a");
  ASSERT_EQ(before.size(), after.size());
  for (const auto& [name, text] : before)
    if (name != "summary.json" && name != "checkpoint.json") {
      EXPECT_TRUE(text == after.at(name)) << name << " differs";
    }
}

TEST(Checkpoint, BadCheckpointsAreRefusedByNameAndWriteNothing) {
  const SpringModel& m = ball();
  const Scenario s = grasp_and_release(SolverKind::Projective);
  TempDir dir("checkpoint");
  RunOptions o = options();
  o.stop_at = 0.02;
  run_scenario(m, s, (dir / "run").string(), o);
  const fs::path good = dir / "run" / "checkpoint.json";
  const std::string text = slurp(good);
  const auto before = folder(dir / "run");

  // Each bad checkpoint, resumed into the run's folder and into a fresh one: an InputError
  // naming the checkpoint and what it expected, and neither folder changes.
  auto expect_refused = [&](const std::string& path, const Scenario& sc, const SpringModel& model,
                            const std::vector<std::string>& parts) {
    RunOptions r = options();
    r.resume = path;
    expect_input_error([&] { run_scenario(model, sc, (dir / "run").string(), r); }, parts);
    EXPECT_EQ(folder(dir / "run"), before) << "the output folder changed";
    expect_input_error([&] { run_scenario(model, sc, (dir / "fresh").string(), r); }, parts);
    EXPECT_FALSE(fs::exists(dir / "fresh")) << "a fresh output folder was left behind";
  };
  const std::string missing = (dir / "nope.json").string();
  expect_refused(missing, s, m, {missing, "no such file", "checkpoint"});

  const fs::path truncated = dir / "truncated.json";
  write_text(truncated, text.substr(0, text.size() / 2));
  expect_refused(truncated.string(), s, m, {truncated.string(), "not valid JSON"});

  // One digit of a position changed: the checksum no longer matches.
  nlohmann::json doc = nlohmann::json::parse(text);
  std::string x = doc["simulation"]["x"]["base64"];
  x[10] = x[10] == 'A' ? 'B' : 'A';
  doc["simulation"]["x"]["base64"] = x;
  const fs::path corrupt = dir / "corrupt.json";
  write_text(corrupt, doc.dump(1));
  expect_refused(corrupt.string(), s, m, {corrupt.string(), "corrupt", "checksum"});

  nlohmann::json v2 = nlohmann::json::parse(text);
  v2["version"] = 2;
  const fs::path other_version = dir / "v2.json";
  write_text(other_version, v2.dump(1));
  expect_refused(other_version.string(), s, m,
                 {other_version.string(), "version", "reads version 1"});

  const fs::path scenario_file = dir / "scenario.json";
  write_text(scenario_file, nlohmann::json{{"format", "medspring-scenario"}}.dump());
  expect_refused(scenario_file.string(), s, m,
                 {scenario_file.string(), "not a medspring checkpoint"});

  Scenario more = s;
  more.simulation.solver.iterations = 7;
  expect_refused(good.string(), more, m,
                 {good.string(), "another scenario", "iterations", "6 then, 7 now"});
  Scenario longer = s;
  longer.duration = 0.2;
  expect_refused(good.string(), longer, m, {good.string(), "another scenario", "duration_s"});

  SpringModel stiffer = m;
  stiffer.springs[0].stiffness *= 2;
  expect_refused(good.string(), s, stiffer,
                 {good.string(), "another model", "expected the model it was saved with"});

  // The frames before the checkpoint must be there.
  fs::remove(dir / "run" / "frames" / "frame_00001.vtp");
  RunOptions r = options();
  r.resume = good.string();
  expect_input_error([&] { run_scenario(m, s, (dir / "run").string(), r); },
                     {"frame_00001.vtp", "missing"});
  EXPECT_FALSE(fs::exists(dir / "run" / "summary.json"));
}

TEST(Checkpoint, ModelFileIsIdentifiedByItsHash) {
  const SpringModel& m = ball();
  Scenario s = grasp_and_release(SolverKind::Projective);
  s.duration = 0.02;
  TempDir dir("checkpoint");
  write_text(dir / "a.json", "model a");
  write_text(dir / "b.json", "model b");
  RunOptions o = options();
  o.stop_at = 0.01;
  o.model_file = (dir / "a.json").string();
  run_scenario(m, s, (dir / "run").string(), o);
  const nlohmann::json c = read_checkpoint((dir / "run" / "checkpoint.json").string());
  EXPECT_EQ(c["model"]["file"], o.model_file);
  EXPECT_EQ(c["model"]["file_hash"], exact::file_hash(dir / "a.json"));
  RunOptions r = options();
  r.resume = (dir / "run" / "checkpoint.json").string();
  r.model_file = (dir / "b.json").string();
  expect_input_error([&] { run_scenario(m, s, (dir / "run").string(), r); },
                     {"another model file", "a.json", "b.json"});
  r.model_file = o.model_file;
  run_scenario(m, s, (dir / "run").string(), r);
  EXPECT_TRUE(fs::exists(dir / "run" / "summary.json"));
}

TEST(Checkpoint, ExactNumbersReadBackBitForBit) {
  for (double v : {0.1, -0.0, 1e-310, 1.0 / 3.0, -123456.789, 5e300}) {
    const double back = exact::read_number(nlohmann::json::parse(exact::number(v).dump()), "v");
    EXPECT_EQ(std::memcmp(&v, &back, sizeof v), 0) << v;
  }
  Eigen::VectorXd a(7);
  a << 0.1, -0.0, 1e-310, 1.0 / 3.0, 2, 3, 4;
  for (int n = 0; n <= 7; ++n) {
    const Eigen::VectorXd part = a.head(n);
    const Eigen::VectorXd back =
        exact::read_vector(nlohmann::json::parse(exact::array(part).dump()), "a", n);
    ASSERT_EQ(back.size(), n);
    if (n > 0) {  // empty: no data pointer
      EXPECT_EQ(std::memcmp(part.data(), back.data(), sizeof(double) * n), 0) << n;
    }
  }
  expect_input_error([] { exact::read_number("1.5", "t"); }, {"t", "hex float"});
  expect_input_error([] { exact::read_number("0x1.8p+0junk", "t"); }, {"t", "hex float"});
  nlohmann::json cut = exact::array(a);
  cut["base64"] = cut["base64"].get<std::string>().substr(0, 20);
  expect_input_error([&] { exact::read_vector(cut, "x", 7); }, {"x", "expected 56"});
  expect_input_error([&] { exact::read_vector(exact::array(a), "x", 6); }, {"x", "expected 6"});
}
