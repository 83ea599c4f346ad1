// `medspring render` and `view` through the CLI: the PNGs they write show what they should,
// the real viewer runs a scripted grasp under Xvfb, and bad requests are refused. Kept apart
// from the other CLI tests because they load Mesa, whose driver leaves a few bytes behind at
// unload, which the sanitizer build's leak check would otherwise count against us.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdlib>

#include "e2e/phantom_models.hpp"
#include "medspring/core/png.hpp"
#include "test_support.hpp"

using namespace medspring;
using medspring::test::dump;
using medspring::test::models;
using medspring::test::run_cli;
using medspring::test::run_cli_with_prefix;
using medspring::test::slurp;
using medspring::test::TempDir;
namespace fs = std::filesystem;

TEST(CliRender, WritesTheModelFigureAndScenarioFrames) {
  ASSERT_TRUE(models().ok) << models().log;
  TempDir out("medspring-render");
  const auto fig6 = run_cli("-q render --model " + models().hybrid.string() +
                            " --width 160 --height 200 --out " + (out / "model.png").string());
  ASSERT_EQ(fig6.status, 0) << fig6.output;
  const std::string png = slurp(out / "model.png");
  ASSERT_GT(png.size(), 1000u);
  EXPECT_EQ(png.substr(1, 3), "PNG");
  // The surface-only model: the default hybrid's stiff interior shoves the whole organ instead.
  const auto fig7 = run_cli("-q render --model " + models().surface.string() +
                            " --scenario probe --time 0,0.5 --width 160 "
                            "--height 200 --out " +
                            (out / "probe.png").string());
  ASSERT_EQ(fig7.status, 0) << fig7.output;
  // What the files show: the organ covers a plausible share of each panel, and the pressed
  // frame differs from the rest frame in a patch (where the probe went in), not all over.
  const RgbImage frames = decode_png(slurp(out / "probe.png"), "probe.png");
  ASSERT_EQ(frames.width, 2 * 160 + 4);
  ASSERT_EQ(frames.height, 200);
  int organ = 0;
  std::vector<std::array<int, 2>> changed;
  for (int y = 0; y < 200; ++y)
    for (int x = 0; x < 160; ++x) {
      const std::uint8_t *p = frames.at(x, y), *q = frames.at(x + 164, y);
      organ += !(p[0] == p[1] && p[1] == p[2]);  // the background is grey, the tissue is not
      if (std::abs(p[0] - q[0]) + std::abs(p[1] - q[1]) + std::abs(p[2] - q[2]) > 60)
        changed.push_back({x, y});
    }
  EXPECT_GT(organ, 0.1 * 160 * 200);
  EXPECT_LT(organ, 0.8 * 160 * 200);
  ASSERT_GT(changed.size(), 30u);
  double cx = 0, cy = 0;
  for (const auto& c : changed) {
    cx += c[0];
    cy += c[1];
  }
  cx /= changed.size();
  cy /= changed.size();
  size_t near_patch = 0;
  for (const auto& c : changed) near_patch += std::hypot(c[0] - cx, c[1] - cy) < 40;
  EXPECT_GT(near_patch, 0.8 * changed.size()) << "the change is not local";
}

TEST(CliRender, BadRequestsAreRefusedAndWriteNothing) {
  ASSERT_TRUE(models().ok) << models().log;
  TempDir out("medspring-render");
  const fs::path png = out / "f.png";
  struct Case {
    std::string args, fragment;
  };
  dump(out / "broken.json", {{"format", "medspring-model"}, {"version", 7}});
  for (const Case& c : std::vector<Case>{
           {"", "either --model"},
           {"--model " + (out / "broken.json").string(), "version"},
           {"--model /no/such/model.json", "/no/such/model.json"},
           {"--balloon " + out.path().string(), "no snapshots"},
           {"--model " + models().hybrid.string() + " --scenario probe --times 0,99",
            "outside the scenario"},
           {"--model " + models().hybrid.string() + " --scenario probe --times 0,x", "--times"},
           {"--model " + models().hybrid.string() + " --view sideways", "sideways"}}) {
    const auto r = run_cli("-q render " + c.args + " --out " + png.string());
    EXPECT_EQ(r.status, 2) << c.args << ": " << r.output;
    EXPECT_NE(r.output.find(c.fragment), std::string::npos) << c.args << ": " << r.output;
    EXPECT_FALSE(fs::exists(png)) << c.args;
  }
}

namespace {

// Pixels that differ by more than `tolerance` (summed over RGB) between two images, within
// columns [x0, x1); their bounding box into `box` (x0, y0, x1, y1).
int changed_pixels(const RgbImage& a, const RgbImage& b, int x0, int x1, std::array<int, 4>& box,
                   int tolerance = 60) {
  int n = 0;
  box = {1 << 30, 1 << 30, -1, -1};
  for (int y = 0; y < a.height; ++y)
    for (int x = x0; x < x1; ++x) {
      const std::uint8_t *p = a.at(x, y), *q = b.at(x, y);
      if (std::abs(p[0] - q[0]) + std::abs(p[1] - q[1]) + std::abs(p[2] - q[2]) <= tolerance)
        continue;
      ++n;
      box = {std::min(box[0], x), std::min(box[1], y), std::max(box[2], x), std::max(box[3], y)};
    }
  return n;
}

}  // namespace

// The script says "nip", the grasp's older name, which stays accepted.
TEST(CliView, AScriptedGraspUnderXvfbPullsTheTissueWhereItActsAndReleaseLetsItBack) {
  if (!fs::exists("/usr/bin/xvfb-run"))
    GTEST_SKIP() << "xvfb-run is not installed (scripts/install-deps.sh installs xvfb)";
  ASSERT_TRUE(models().ok) << models().log;
  TempDir out("medspring-view");
  const std::string d = out.path().string();
  std::ofstream(out / "script.txt")
      << "wait 0.5\nscreenshot " << d
      << "/rest.png\nnip anterior\nwait 0.2\ndrag 12,0,0\nwait 1.2\n"
      << "screenshot " << d << "/grasp.png\nrelease\nwait 3\nscreenshot " << d
      << "/released.png\nquit\n";
  const auto r = run_cli_with_prefix("xvfb-run -a -s \"-screen 0 960x540x24\"",
                                     "-q view " + models().hybrid.string() + " --compare " +
                                         models().surface.string() +
                                         " --width 960 --height 540 --script " + d + "/script.txt");
  ASSERT_EQ(r.status, 0) << r.output;
  // It reports what it measured (the figures themselves are for the benchmark notes, not a test).
  EXPECT_NE(r.output.find("\"sim_rate_hz\""), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("\"frames_per_second\""), std::string::npos) << r.output;
  const RgbImage rest = decode_png(slurp(out / "rest.png"), "rest.png"),
                 grasp = decode_png(slurp(out / "grasp.png"), "grasp.png"),
                 back = decode_png(slurp(out / "released.png"), "released.png");
  ASSERT_EQ(rest.width, 960);
  // The right view (the surface alone; the panel covers part of the left one): the grasp moves a
  // patch of it, not the whole organ, and after the release it is back.
  std::array<int, 4> box;
  const int pulled = changed_pixels(rest, grasp, 480, 960, box);
  EXPECT_GT(pulled, 500);
  // Where the tool is: its red marker in the grasp screenshot.
  double tx = 0, ty = 0;
  int red = 0;
  for (int y = 0; y < grasp.height; ++y)
    for (int x = 480; x < 960; ++x) {
      const std::uint8_t* p = grasp.at(x, y);
      if (p[0] > 200 && p[1] < 60 && p[2] < 60) {
        tx += x;
        ty += y;
        ++red;
      }
    }
  ASSERT_GT(red, 10) << "no tool marker in the view";
  tx /= red;
  ty /= red;
  // Most of the change is within a jaw's reach of the tool; little is far away (the organ
  // shifts a little as a whole, so its outline moves too).
  int near_tool = 0, far = 0;
  for (int y = 0; y < rest.height; ++y)
    for (int x = 480; x < 960; ++x) {
      const std::uint8_t *p = rest.at(x, y), *q = grasp.at(x, y);
      if (std::abs(p[0] - q[0]) + std::abs(p[1] - q[1]) + std::abs(p[2] - q[2]) <= 60) continue;
      const double r = std::hypot(x - tx, y - ty);
      near_tool += r < 120;
      far += r > 200;
    }
  EXPECT_GT(near_tool, 0.7 * pulled) << "the change is not where the tool acted";
  EXPECT_LT(far, 0.1 * pulled) << "the change spreads far from the tool";
  EXPECT_LT(changed_pixels(rest, back, 480, 960, box), pulled / 5);
}

TEST(CliView, WithoutADisplayItSaysSoAndPointsToRender) {
  ASSERT_TRUE(models().ok) << models().log;
  const auto r = run_cli_with_prefix("env -u DISPLAY -u WAYLAND_DISPLAY",
                                     "-q view " + models().hybrid.string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("display"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("medspring render"), std::string::npos) << r.output;
}

TEST(CliView, ABadModelOrScriptIsRefusedBeforeAnyWindowOpens) {
  ASSERT_TRUE(models().ok) << models().log;
  TempDir out("medspring-view");
  dump(out / "broken.json", {{"format", "medspring-model"}, {"version", 9}});
  std::ofstream(out / "bad.txt") << "wait 0.1\nwiggle 3\n";
  struct Case {
    std::string args, fragment;
  };
  for (const Case& c : std::vector<Case>{
           {(out / "broken.json").string(), "version"},
           {"/no/such/model.json", "/no/such/model.json"},
           {models().hybrid.string() + " --script " + (out / "bad.txt").string(), "bad.txt:2"},
           {models().hybrid.string() + " --compare " + models().hybrid.string() + " --rate-hz 1",
            "--rate-hz"}}) {
    const auto r = run_cli_with_prefix("env -u DISPLAY", "-q view " + c.args);
    EXPECT_EQ(r.status, 2) << c.args << ": " << r.output;
    EXPECT_NE(r.output.find(c.fragment), std::string::npos) << c.args << ": " << r.output;
  }
}
