// learn::babble (`ilgm babble`): random babbling statistics are consistent, deterministic, and
// show the measured reason for palm_rule's default (include/ilgm/core/config.hpp).
#include "ilgm/learn/babble.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>

namespace ilgm::learn {
namespace {

std::int64_t outcome(const BabbleStats& s, sim::Outcome o) {
  return s.outcomes[static_cast<int>(o)];
}

Config se1a(const std::string& palm_rule) {
  Config c = preset("SE1a");
  c.palm_rule = palm_rule;
  return c;
}

TEST(Babble, CountsAddUpAndRepeatWithTheSeed) {
  const BabbleStats s = babble(preset("SE1b"), 400, 3);
  EXPECT_EQ(s.attempts, 400);
  EXPECT_EQ(std::accumulate(s.outcomes.begin(), s.outcomes.end(), std::int64_t{0}), 400);
  const std::int64_t successes = outcome(s, sim::Outcome::kSuccess);
  EXPECT_EQ(s.evaluated, successes + outcome(s, sim::Outcome::kUnstable));
  EXPECT_GT(s.evaluated, 0);
  EXPECT_EQ(static_cast<std::int64_t>(s.contacts_per_grasp.size()), s.evaluated);
  EXPECT_EQ(static_cast<std::int64_t>(s.slip_part.size()), s.evaluated);
  EXPECT_EQ(std::accumulate(s.grasp_types.begin(), s.grasp_types.end(), std::int64_t{0}),
            successes);
  EXPECT_GE(s.stable_without_slip, successes);  // E < threshold implies E − slip < threshold
  for (int k = 0; k < kNumContactSides; ++k) EXPECT_LE(s.side_outside_cone[k], s.side_contacts[k]);
  for (int n : s.contacts_per_grasp) EXPECT_GE(n, 2);

  const BabbleStats again = babble(preset("SE1b"), 400, 3);
  EXPECT_EQ(again.outcomes, s.outcomes);
  EXPECT_EQ(again.force_part, s.force_part);
  EXPECT_EQ(again.side_contacts, s.side_contacts);
  const BabbleStats other = babble(preset("SE1b"), 400, 4);
  EXPECT_NE(other.force_part, s.force_part);
}

// The measurement behind palm_rule = "counteract": on SE1a's sphere the fingers press the object
// away from the palm in nearly every grasp, so MODEL.md's literal rule ("push") almost never
// lets the palm join and power grasps are (nearly) absent; "counteract" lets the palm hold
// against the fingers and power grasps appear, with more successes.
TEST(Babble, OnTheSphereTheFingersPushAwayFromThePalm) {
  const BabbleStats push = babble(se1a("push"), 1500, 1);
  const BabbleStats counteract = babble(se1a("counteract"), 1500, 1);
  ASSERT_GT(push.evaluated, 500);
  ASSERT_GT(counteract.evaluated, 500);
  EXPECT_GT(push.fingers_push_away, 0.9 * double(push.evaluated));
  EXPECT_LT(push.palm_virtual, 0.02 * double(push.evaluated));
  EXPECT_GT(counteract.palm_virtual, 0.4 * double(counteract.evaluated));
  const auto power = static_cast<int>(sim::GraspType::kPower);
  EXPECT_GT(counteract.grasp_types[power], 5 * std::max<std::int64_t>(1, push.grasp_types[power]));
  EXPECT_GT(outcome(counteract, sim::Outcome::kSuccess), 2 * outcome(push, sim::Outcome::kSuccess));
}

TEST(Babble, QuantileIsTheNearestRank) {
  EXPECT_TRUE(std::isnan(quantile({}, 0.5)));
  EXPECT_EQ(quantile({3, 1, 2}, 0.5), 2);
  EXPECT_EQ(quantile({3, 1, 2, 4}, 0.0), 1);
  EXPECT_EQ(quantile({3, 1, 2, 4}, 1.0), 4);
}

}  // namespace
}  // namespace ilgm::learn
