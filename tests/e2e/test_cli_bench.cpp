// `medspring bench`: its records, and the peer's settings in its output.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "test_support.hpp"

using medspring::test::run_cli;

namespace {

bool built_with_bullet() {
  return run_cli("-q bench --sizes 642 --engines bullet --seconds 0.01 --no-accuracy").status == 0;
}

}  // namespace

TEST(CliBench, PrintsBulletsSettingsAsTheyRan) {
  if (!built_with_bullet()) GTEST_SKIP() << "built without the Bullet peer";
  const auto r = run_cli(
      "-q bench --sizes 642 --engines chebyshev,bullet --iterations 7 --seconds 0.05 "
      "--no-accuracy --json");
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json rows = nlohmann::json::parse(r.output.substr(r.output.find('[')));
  int peers = 0;
  for (const auto& row : rows) {
    EXPECT_EQ(row["iterations"], 7);
    if (row["engine"] != "bullet") {
      EXPECT_FALSE(row.contains("settings")) << row.dump();
      continue;
    }
    ++peers;
    const std::string settings = row["settings"];
    EXPECT_NE(settings.find("7 position iterations"), std::string::npos) << settings;
    EXPECT_NE(settings.find("dt 0.001 s"), std::string::npos) << settings;
  }
  EXPECT_EQ(peers, 1);
  const auto table = run_cli("-q bench --sizes 642 --engines bullet --seconds 0.05 --no-accuracy");
  EXPECT_NE(table.output.find("bullet-pbd: btDefaultSoftBodySolver"), std::string::npos)
      << table.output;
}

TEST(CliBench, TheRooflineCountsEachIterationsWorkAndPlacesItAgainstTheMachine) {
  const auto r = run_cli("-q bench --roofline --sizes 162,642 --seconds 0.05 --json");
  ASSERT_EQ(r.status, 0) << r.output;
  const nlohmann::json doc = nlohmann::json::parse(r.output.substr(r.output.find('{')));
  const auto& machine = doc["machine"];
  EXPECT_GT(machine["triad_gbs_1_thread"].get<double>(), 0.1);
  EXPECT_GT(machine["fma_gflops_avx2"].get<double>(), 0.1);
  ASSERT_EQ(doc["rows"].size(), 2u);
  for (const auto& row : doc["rows"]) {
    const double springs = row["springs"], incidences = row["incidences"];
    // Surface springs join two points (edges) or three (angular springs).
    EXPECT_GE(incidences, 2 * springs);
    EXPECT_LE(incidences, 3 * springs);
    EXPECT_LT(row["bytes_streamed"].get<double>(), row["bytes_touched"].get<double>());
    EXPECT_NEAR(row["intensity"].get<double>(),
                row["flops"].get<double>() / row["bytes_streamed"].get<double>(), 1e-9);
    EXPECT_GT(row["seconds_per_iteration"].get<double>(), 0);
    EXPECT_LE(row["bound_gflops"].get<double>(),
              row["intensity"].get<double>() * row["working_set_bandwidth_gbs"].get<double>() *
                  (1 + 1e-9));
  }
  // The work per vertex does not depend on the size: icospheres' valences are 6 but for 12.
  const auto& small = doc["rows"][0];
  const auto& large = doc["rows"][1];
  EXPECT_EQ(small["vertices"], 162);
  EXPECT_EQ(large["vertices"], 642);
  const double per_vertex_small = small["flops"].get<double>() / 162;
  const double per_vertex_large = large["flops"].get<double>() / 642;
  EXPECT_NEAR(per_vertex_large / per_vertex_small, 1.0, 0.05);
}
