// The soak run: random forces, grasps and probe presses, each released and settled. The tissue
// must come back to rest every time, the state stay finite and memory flat.
#include <gtest/gtest.h>

#include "medspring/mesh/icosphere.hpp"
#include "medspring/model/surface_model.hpp"
#include "medspring/scenario/soak.hpp"

using namespace medspring;

TEST(Soak, RandomInteractionsLeaveNoDriftNoNaNAndFlatMemory) {
  const SpringModel m = build_surface_model(make_icosphere(2, 30.0));
  SoakOptions o;
  o.steps = 24000;  // ten interactions of 0.3 s, each settled for 2 s
  o.max_force_n = 1.0;
  long last_progress = 0;
  const SoakReport r = run_soak(m, o, [&](long done, const SoakEpisode*) { last_progress = done; });
  EXPECT_EQ(r.steps, o.steps);
  EXPECT_EQ(last_progress, o.steps);
  ASSERT_GE(r.episodes.size(), 9u);
  EXPECT_TRUE(r.finite);
  EXPECT_EQ(r.recovered_steps, 0);
  bool kinds[3] = {false, false, false};
  for (const SoakEpisode& e : r.episodes) {
    EXPECT_GT(e.peak_displacement_mm, 0.5)
        << e.kind << " at step " << e.end_step << " hardly moved the tissue";
    EXPECT_LT(e.settled_rms_mm, 0.1) << e.kind << " at step " << e.end_step << ": not back to rest";
    kinds[0] |= e.kind == std::string("force");
    kinds[1] |= e.kind == std::string("grasp");
    kinds[2] |= e.kind == std::string("probe");
  }
  EXPECT_TRUE(kinds[0] && kinds[1] && kinds[2]);
  // Memory flat: the tools of each interaction are gone once it ends. Under ASan the quarantine
  // holds freed blocks, so resident memory grows by design; there LeakSanitizer checks instead.
  EXPECT_GT(r.rss_first_mb, 0);
#if !defined(__SANITIZE_ADDRESS__)
  EXPECT_LT(r.rss_last_mb - r.rss_first_mb, 2.0);
#endif
}

TEST(Soak, TheSameSeedGivesTheSameRun) {
  const SpringModel m = build_surface_model(make_icosphere(1, 30.0));
  SoakOptions o;
  o.steps = 5000;
  const SoakReport a = run_soak(m, o), b = run_soak(m, o);
  ASSERT_EQ(a.episodes.size(), b.episodes.size());
  for (size_t k = 0; k < a.episodes.size(); ++k) {
    EXPECT_EQ(a.episodes[k].settled_rms_mm, b.episodes[k].settled_rms_mm);
    EXPECT_EQ(std::string(a.episodes[k].kind), b.episodes[k].kind);
  }
  o.seed = 2;
  const SoakReport c = run_soak(m, o);
  bool differs = false;
  for (size_t k = 0; k < std::min(a.episodes.size(), c.episodes.size()); ++k)
    differs |= a.episodes[k].settled_rms_mm != c.episodes[k].settled_rms_mm;
  EXPECT_TRUE(differs);
}
