// Tuning: the paper's x1.5 / x0.5 scheme and the calibrator that converges.
#include <gtest/gtest.h>

#include "expect_input_error.hpp"
#include "medspring/mesh/icosphere.hpp"
#include "medspring/model/model_io.hpp"
#include "medspring/model/surface_model.hpp"
#include "medspring/tune/tune.hpp"
#include "test_support.hpp"

using namespace medspring;
using medspring::test::expect_input_error;

namespace {

const SpringModel& sphere() {
  static const SpringModel m = build_surface_model(make_icosphere(2, 30.0));  // 162 points
  return m;
}

// The point at the top, pushed down by 0.1 N: small enough that the cap does not snap through
// (at 0.5 N the response jumps between a dented and an undented cap, and some displacements
// are reached by no stiffness at all).
TuneTarget target(double lo, double hi) {
  TuneTarget t;
  const SpringModel& m = sphere();
  for (int i = 1; i < m.surface_points; ++i)
    if (m.rest_positions[3 * i + 2] > m.rest_positions[3 * t.point + 2]) t.point = i;
  t.force_n = Vec3(0, 0, -0.1);
  t.radius_mm = 8;
  t.min_mm = lo;
  t.max_mm = hi;
  return t;
}

}  // namespace

TEST(Tune, ScalingTouchesOnlyTheFamiliesAsked) {
  SpringModel m = sphere();
  m.springs.push_back(m.springs.front());
  m.springs.back().family = SpringFamily::Tie;  // stands in for an interior spring
  const SpringModel s = scaled_model(m, 2.0, 3.0);
  for (size_t k = 0; k < m.springs.size(); ++k) {
    const double f = m.springs[k].family == SpringFamily::Tie ? 3.0 : 2.0;
    EXPECT_DOUBLE_EQ(s.springs[k].stiffness, f * m.springs[k].stiffness);
    EXPECT_DOUBLE_EQ(s.springs[k].damping, f * m.springs[k].damping);
  }
  EXPECT_EQ(s.mass, m.mass);
}

TEST(Tune, TheCalibratorReachesANarrowTargetInAFewEvaluations) {
  const TuneTarget t = target(0.97, 1.03);
  const TuneResult r = calibrate(sphere(), t, 10);
  ASSERT_TRUE(r.converged);
  EXPECT_LE(r.iterations_to_target, 6);
  EXPECT_GE(r.best.displacement_mm, 0.97);
  EXPECT_LE(r.best.displacement_mm, 1.03);
  // The response it fitted is real: a stiffer model moves less.
  const TuneResult stiffer = calibrate(sphere(), target(0.485, 0.515), 10);
  ASSERT_TRUE(stiffer.converged);
  EXPECT_GT(stiffer.best.surface_scale, r.best.surface_scale);
}

TEST(Tune, ThePapersSchemeOscillatesBetweenCloseThresholds) {
  // x1.5 then x0.5 changes the displacement by factors of about 2/3 and 4/3: a band narrower
  // than that is stepped over, back and forth.
  const TuneResult narrow = tune_paper(sphere(), target(0.97, 1.03), {{1.0, 1.0}}, 10);
  EXPECT_FALSE(narrow.converged);
  EXPECT_TRUE(narrow.oscillates);
  EXPECT_EQ(narrow.steps.size(), 10u);
  // A wide band it does reach.
  const TuneResult wide = tune_paper(sphere(), target(0.8, 1.6), {{1.0, 1.0}, {0.25, 0.25}}, 10);
  EXPECT_TRUE(wide.converged);
  EXPECT_GE(wide.best.displacement_mm, 0.8);
  EXPECT_LE(wide.best.displacement_mm, 1.6);
  const std::string csv = tune_csv(wide.steps);
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "method,start,iteration,surface_scale,interior_scale,displacement_mm,interior_"
            "displacement_mm,within");
}

TEST(Tune, BadTargetsAreRefused) {
  TuneTarget t = target(1, 2);
  t.point = 100000;
  expect_input_error([&] { calibrate(sphere(), t); }, {"tune point", "100000"});
  t = target(3, 2);
  expect_input_error([&] { tune_paper(sphere(), t, {{1, 1}}); }, {"thresholds"});
  t = target(1, 2);
  t.force_n.setZero();
  expect_input_error([&] { calibrate(sphere(), t); }, {"force"});
}

TEST(Tune, TheCalibratorsSearchStartsWhereItIsTold) {
  // A response like a spring's, d = 12 / s: the target 3 lies at s = 4. From 1 the search
  // takes more than one trial; started there, it lands at once; a bad start is refused.
  const auto respond = [](double s) { return 12.0 / s; };
  const std::vector<ScaleTrial> from_one = calibrate_scale(respond, 2.99, 3.01);
  ASSERT_GT(from_one.size(), 1u);
  EXPECT_NEAR(from_one.back().scale, 4.0, 0.02);
  EXPECT_EQ(from_one.front().scale, 1.0);
  const std::vector<ScaleTrial> from_four = calibrate_scale(respond, 2.99, 3.01, 12, 4.0);
  ASSERT_EQ(from_four.size(), 1u);
  EXPECT_EQ(from_four.front().scale, 4.0);
  expect_input_error([&] { calibrate_scale(respond, 2.99, 3.01, 12, -1.0); }, {"starting scale"});
}

TEST(Tune, ThePapersScalingTakesTheMassesAndPointDampersAlong) {
  // c, m and k together: the atoms by the interior's scale, the surface points by the
  // surface's; the springs as the default scaling has them.
  SpringModel m = sphere();
  m.surface_points -= 2;  // the last two points stand in for atoms
  const SpringModel ours = scaled_model(m, 2.0, 3.0);
  const SpringModel paper = scaled_model(m, 2.0, 3.0, TuneScaling::Paper);
  for (size_t k = 0; k < m.springs.size(); ++k) {
    EXPECT_EQ(paper.springs[k].stiffness, ours.springs[k].stiffness);
    EXPECT_EQ(paper.springs[k].damping, ours.springs[k].damping);
  }
  EXPECT_EQ(ours.mass, m.mass);
  for (int i = 0; i < m.num_points(); ++i) {
    const double f = i < m.surface_points ? 2.0 : 3.0;
    EXPECT_DOUBLE_EQ(paper.mass[i], f * m.mass[i]);
    EXPECT_DOUBLE_EQ(paper.point_damping[i], f * m.point_damping[i]);
  }
  EXPECT_EQ(parse_tune_scaling("c-m-k", "--scaling"), TuneScaling::Paper);
  expect_input_error([&] { parse_tune_scaling("mass", "--scaling"); }, {"--scaling", "mass"});
}

TEST(Tune, BothScalingsFitTheSameStiffness) {
  // A settled displacement depends on k alone: both scalings land on about the same scale.
  const TuneTarget t = target(0.97, 1.03);
  const TuneResult ours = calibrate(sphere(), t, 10);
  const TuneResult paper = calibrate(sphere(), t, 10, TuneScaling::Paper);
  ASSERT_TRUE(ours.converged);
  ASSERT_TRUE(paper.converged);
  EXPECT_NEAR(paper.best.surface_scale / ours.best.surface_scale, 1.0, 0.05);
}

TEST(Tune, GivenScalesAreAppliedWithoutASearch) {
  // `tune --scales S --scaling paper`: the tuned model is the model scaled so, nothing
  // evaluated; a bad factor is refused naming the flag, with nothing written.
  const test::TempDir dir("medspring-tune");
  write_model((dir / "m.json").string(), sphere());
  const test::RunResult r =
      test::run_cli("-q tune --model " + (dir / "m.json").string() + " --out " +
                    (dir / "out").string() + " --scales 2 --scaling paper");
  ASSERT_EQ(r.status, 0) << r.output;
  const SpringModel tuned = read_model((dir / "out" / "tuned_model.json").string());
  const SpringModel want = scaled_model(sphere(), 2.0, 2.0, TuneScaling::Paper);
  EXPECT_EQ(tuned.mass, want.mass);
  EXPECT_EQ(tuned.point_damping, want.point_damping);
  ASSERT_EQ(tuned.springs.size(), want.springs.size());
  for (size_t k = 0; k < want.springs.size(); ++k)
    EXPECT_DOUBLE_EQ(tuned.springs[k].stiffness, want.springs[k].stiffness);
  EXPECT_EQ(test::slurp(dir / "out" / "tune.csv").find("calibrator"), std::string::npos);
  const test::RunResult bad = test::run_cli("-q tune --model " + (dir / "m.json").string() +
                                            " --out " + (dir / "bad").string() + " --scales 0,1");
  EXPECT_EQ(bad.status, 2) << bad.output;
  EXPECT_NE(bad.output.find("--scales"), std::string::npos) << bad.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "bad"));
}
