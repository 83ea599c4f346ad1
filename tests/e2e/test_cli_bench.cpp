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
