// Every preset learns (MODEL.md §6): a real learner (learn::Learner) against the simulated world
// (sim::GraspWorld), at CI size (MAXBABBLE, snapshot_every and test_attempts reduced, every other
// value as in the paper's tables), over several seeds: the final test success (α = 0, learning
// off) is clearly above the test success of the untrained network at attempt 0, the random
// baseline the learner reports as its first TestPoint.
//
// Full-length numbers (5 seeds, docs/EXPERIMENTS.md, with palm_rule "counteract"): test success
// at attempt 0 -> at the end
//   SE1a (1000)   8.0% -> 86.0%      SE1b (10000)  5.0% -> 67.8%    SE2 (45000)  3.2% -> 55.0%
//   SE3a (20000)  4.6% -> 43.1%      SE3b (20000)  3.3% -> 37.0%    SE4 (10000)  5.9% -> 19.0%
// CI size here: SE1a 1000, SE1b 10000, SE3a/SE3b 20000 and SE4 10000 (the paper's), SE2 6000,
// 3 seeds, 200 test trials. (Under MODEL.md's literal palm rule, palm_rule "push", SE4 did not
// learn: 1.3% -> 2.2%; see docs/EXPERIMENTS.md section 3.)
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

// Clearly above: the pooled final rate is at least twice the pooled baseline and at least
// 2 percentage points above it, and the difference is more than 2 standard errors.
void expect_learned(const std::string& name, const Pooled& p) {
  ASSERT_GT(p.final_trials, 0);
  const double b = static_cast<double>(p.baseline_successes) / p.baseline_trials;
  const double f = static_cast<double>(p.final_successes) / p.final_trials;
  const double se = std::sqrt(b * (1 - b) / p.baseline_trials + f * (1 - f) / p.final_trials);
  EXPECT_GT(p.positive_rewards, 0) << name << ": no babbling attempt was ever rewarded";
  EXPECT_GE(f, 2.0 * b) << name << ": baseline " << b << ", final " << f;
  EXPECT_GE(f - b, 0.02) << name << ": baseline " << b << ", final " << f;
  EXPECT_GT(f - b, 2.0 * se) << name << ": baseline " << b << ", final " << f << ", se " << se;
}

TEST(PresetsLearn, SE1a) { expect_learned("SE1a", learn_preset("SE1a", 1000, 200, {1, 2, 3})); }
TEST(PresetsLearn, SE2) { expect_learned("SE2", learn_preset("SE2", 6000, 200, {1, 2, 3})); }
TEST(PresetsLearn, SE1b) { expect_learned("SE1b", learn_preset("SE1b", 10000, 200, {1, 2, 3})); }
TEST(PresetsLearn, SE3a) { expect_learned("SE3a", learn_preset("SE3a", 20000, 200, {1, 2, 3})); }
TEST(PresetsLearn, SE3b) { expect_learned("SE3b", learn_preset("SE3b", 20000, 200, {1, 2, 3})); }
TEST(PresetsLearn, SE4) {
  expect_learned("SE4", learn_preset("SE4", 10000, 200, {1, 2, 3}));
}

}  // namespace
}  // namespace ilgm
