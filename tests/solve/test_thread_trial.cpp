// The solver's choice of thread count (SolverOptions::threads 0) from timing its own steps.
#include <gtest/gtest.h>

#include "medspring/solve/thread_trial.hpp"

using namespace medspring;

namespace {
// Runs the trial to its decision with steps of `one` s on one thread and `many` s on more;
// returns the counts it asked for, step by step.
std::vector<int> run_trial(ThreadTrial& trial, double one, double many) {
  std::vector<int> asked;
  for (int k = 0; k < 100 && !trial.decided(); ++k) {
    asked.push_back(trial.threads());
    trial.record(trial.threads() == 1 ? one : many);
  }
  return asked;
}
}  // namespace

TEST(ThreadTrial, OneCandidateDecidesAtOnce) {
  ThreadTrial trial(1);
  EXPECT_TRUE(trial.decided());
  EXPECT_EQ(trial.threads(), 1);
  ThreadTrial none(0);
  EXPECT_TRUE(none.decided());
  EXPECT_EQ(none.threads(), 1);
}

TEST(ThreadTrial, AlternatesBlocksEachAfterAWarmStepAndKeepsTheFaster) {
  ThreadTrial trial(4);
  const std::vector<int> asked = run_trial(trial, 2e-3, 1e-3);
  const int b = ThreadTrial::kBlock;
  ASSERT_EQ(asked.size(), 4u * (1 + b));  // two blocks of each count, each after a warm step
  for (int k = 0; k < 4 * (1 + b); ++k) EXPECT_EQ(asked[k], (k / (1 + b)) % 2 == 0 ? 1 : 4) << k;
  EXPECT_TRUE(trial.decided());
  EXPECT_EQ(trial.threads(), 4);
  EXPECT_DOUBLE_EQ(trial.median_one(), 2e-3);
  EXPECT_DOUBLE_EQ(trial.median_candidate(), 1e-3);
}

TEST(ThreadTrial, KeepsOneThreadWhereMoreAreSlowerOrNoClearlyFaster) {
  ThreadTrial slower(2);
  run_trial(slower, 1e-3, 1.2e-3);
  EXPECT_EQ(slower.threads(), 1);
  ThreadTrial tie(2);  // within the margin
  run_trial(tie, 1e-3, 0.5 * (1 + ThreadTrial::kMargin) * 1e-3);
  EXPECT_EQ(tie.threads(), 1);
}

TEST(ThreadTrial, TheMedianIgnoresAStallOnOneThread) {
  // One step of each one-thread block stalls (a VM's pause); the medians still see the faster
  // count.
  ThreadTrial trial(2);
  int k = 0;
  while (!trial.decided()) {
    const bool one = trial.threads() == 1;
    trial.record(one && k++ % ThreadTrial::kBlock == 1 ? 0.5 : one ? 2e-3 : 1e-3);
  }
  EXPECT_EQ(trial.threads(), 2);
}

TEST(ThreadTrial, AStepFarSlowerOnMoreThreadsEndsTheTrialOnOne) {
  // Busy cores: the first step on more threads takes far longer than one thread's; the trial
  // stops there rather than run its remaining steps on them.
  ThreadTrial trial(2);
  const std::vector<int> asked = run_trial(trial, 1e-3, 1e-3 * (ThreadTrial::kGiveUp + 0.5));
  // warm, a block on one, then a warm step and one timed step on two
  EXPECT_EQ(asked.size(), 3u + ThreadTrial::kBlock);
  EXPECT_EQ(asked.back(), 2);
  EXPECT_EQ(trial.threads(), 1);
}
