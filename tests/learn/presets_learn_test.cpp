// Every preset learns (docs/MODEL.md §6) to the level it reaches at CI size: a real learner
// (learn::Learner) against the simulated world (sim::GraspWorld), MAXBABBLE, snapshot_every and
// test_attempts reduced where the paper's length is long (every other value as in the paper's
// tables), 3 seeds pooled, 200 test trials each.
//
// Each bar is the level measured at this size over 20 other seeds (master seed 77, the same
// settings) less 4 standard deviations of a 3-seed mean, so a correct model fails it about once
// in 30,000 draws of seeds while a model that learns clearly less fails it: 20-seed mean (sd of
// one seed) at the final test, and the bar:
//   SE1a (1000)  0.993 (0.006) -> 0.97     SE1b (10000) 0.760 (0.044) -> 0.65
//   SE2 (6000)   0.517 (0.083) -> 0.32     SE3a (20000) 0.487 (0.029) -> 0.42
//   SE3b (20000) 0.559 (0.043) -> 0.46     SE4 (10000)  0.250 (0.028) -> 0.18
// Measured with `ilgm run` of one sweep per preset: base the preset, MAXBABBLE and
// snapshot_every the size above, test_attempts 200, replicates 20. The untrained network's test
// success (the first TestPoint) is 0.03-0.11 for every preset; full-length numbers are in
// docs/EXPERIMENTS.md.
//
// These bars cannot see the sign of the failed-approach rewards, and are not meant to: at this
// size the approach touches the object in every attempt of every preset and reach 1 fails in at
// most 5 of 1,500 attempts (BlockStats.no_contact and reach1_failures, seeds 1-3), so flipping
// either sign moves no final rate beyond the seed spread (measured: SE1a-SE4 within 0.04 of the
// correct model). The signs are tested where they act: GraspWorld.NoApproachBudgetMeansNoContact
// and the HandInside... tests (world_test.cpp), LearningRule.ReachFailureTeachesAToHOnly,
// Session.FailedReachIsOneAttemptTeachingAToHOnly and, as learning,
// HandRewardMap.LearnedHandPositionFollowsTheMapAndAvoidsUnreachableViaPoints; each of them
// fails with a flipped sign.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "ilgm/core/config.hpp"
#include "ilgm/learn/memory_sink.hpp"
#include "ilgm/learn/session.hpp"
#include "ilgm/sim/world.hpp"

namespace ilgm {
namespace {

struct Pooled {
  std::int64_t baseline_trials = 0, baseline_successes = 0;
  std::int64_t final_trials = 0, final_successes = 0;
  std::int64_t positive_rewards = 0;  ///< babbling attempts with reward > 0
};

Pooled learn_preset(const std::string& name, std::int64_t max_babble, std::int64_t test_attempts,
                    const std::vector<std::uint64_t>& seeds) {
  Config c = preset(name);
  c.MAXBABBLE = max_babble;
  c.snapshot_every = max_babble;
  c.curve_block = std::min(c.curve_block, max_babble);
  c.test_attempts = test_attempts;
  const sim::WorldModel model(c);
  Pooled p;
  for (const auto seed : seeds) {
    sim::GraspWorld world(model);
    learn::Learner learner(c, seed);
    learn::MemorySink sink;
    const auto summary = learner.run(world, sink);
    EXPECT_EQ(summary.attempts, max_babble);
    EXPECT_GE(sink.tests.size(), 2u);
    if (sink.tests.size() < 2) continue;
    EXPECT_EQ(sink.tests.front().attempt, 0);
    EXPECT_EQ(sink.tests.back().attempt, max_babble);
    p.baseline_trials += sink.tests.front().trials;
    p.baseline_successes += sink.tests.front().successes;
    p.final_trials += sink.tests.back().trials;
    p.final_successes += sink.tests.back().successes;
    p.positive_rewards += summary.successes;
  }
  return p;
}

// The pooled final rate reaches `bar`, and it is clearly above the untrained network's: more
// than 2 standard errors above the pooled baseline.
void expect_learned(const std::string& name, const Pooled& p, double bar) {
  ASSERT_GT(p.final_trials, 0);
  const double b = static_cast<double>(p.baseline_successes) / p.baseline_trials;
  const double f = static_cast<double>(p.final_successes) / p.final_trials;
  const double se = std::sqrt(b * (1 - b) / p.baseline_trials + f * (1 - f) / p.final_trials);
  EXPECT_GT(p.positive_rewards, 0) << name << ": no babbling attempt was ever rewarded";
  EXPECT_GE(f, bar) << name << ": baseline " << b << ", final " << f;
  EXPECT_GT(f - b, 2.0 * se) << name << ": baseline " << b << ", final " << f << ", se " << se;
}

TEST(PresetsLearn, SE1a) { expect_learned("SE1a", learn_preset("SE1a", 1000, 200, {1, 2, 3}), 0.97); }
TEST(PresetsLearn, SE2) { expect_learned("SE2", learn_preset("SE2", 6000, 200, {1, 2, 3}), 0.32); }
TEST(PresetsLearn, SE1b) {
  expect_learned("SE1b", learn_preset("SE1b", 10000, 200, {1, 2, 3}), 0.65);
}
TEST(PresetsLearn, SE3a) {
  expect_learned("SE3a", learn_preset("SE3a", 20000, 200, {1, 2, 3}), 0.42);
}
TEST(PresetsLearn, SE3b) {
  expect_learned("SE3b", learn_preset("SE3b", 20000, 200, {1, 2, 3}), 0.46);
}
TEST(PresetsLearn, SE4) {
  expect_learned("SE4", learn_preset("SE4", 10000, 200, {1, 2, 3}), 0.18);
}

}  // namespace
}  // namespace ilgm
