// The learner alone against synthetic reward maps (the original ILGM's own test, STYLE.md): a
// synthetic world rewards wrist plans by a map over (bank, pitch), or hand positions by a map
// over (azimuth, elevation); after a session the learned distribution must follow the map, and
// test mode must succeed far more often than the untrained network.
#include <gtest/gtest.h>

#include <cmath>

#include "ilgm/learn/memory_sink.hpp"
#include "ilgm/learn/session.hpp"
#include "reward_maps.hpp"
#include "synthetic_world.hpp"

namespace ilgm::learn {
namespace {

using testing::marginal_p_R;
using testing::normalized;
using testing::pearson;
using testing::reward_maps;
using testing::RewardMap;
using testing::SyntheticWorld;

/// One H unit, V 3 units, R 11 (bank) × 11 (pitch) × 1: only the wrist matters.
Config wrist_config(double alpha, std::int64_t attempts) {
  Config c;
  c.hand_locMER_code_len = c.hand_locPAR_code_len = c.hand_locRAD_code_len = 1;
  c.virtual_finger_code_len = 3;
  c.hand_rotBANK_code_len = 11;
  c.hand_rotPITCH_code_len = 11;
  c.hand_rotHEADING_code_len = 1;
  c.MAXROTATE = 10;
  c.MAXBABBLE = attempts;
  c.snapshot_every = attempts;
  c.curve_block = attempts;
  c.test_attempts = 200;
  c.Randomness = alpha;
  c.posture_samples = 0;
  return c;
}

/// The map's value at a wrist plan.
double map_at(const RewardMap& map, const Config& c, const sim::WristPlan& w) {
  return map.m(normalized(w.bank_rad, c.hand_rotBANK_range_deg),
               normalized(w.pitch_rad, c.hand_rotPITCH_range_deg));
}

/// Deterministic: success where the map is >= 0.5. Bernoulli: success with probability
/// 0.05 + 0.9·map, drawn from the learner's generator.
SyntheticWorld wrist_world(const RewardMap& map, const Config& c, bool bernoulli) {
  return SyntheticWorld(
      [&map, c, bernoulli](const sim::Condition&, const sim::HandPositionPlan&,
                           const std::optional<sim::WristPlan>& wrist, double) {
        const double m = map_at(map, c, *wrist);
        return bernoulli ? 0.05 + 0.9 * m : m;
      },
      {}, bernoulli);
}

Eigen::VectorXd map_over_R(const RewardMap& map, const Config& c, const CircuitModel& m) {
  Eigen::VectorXd out(m.R.size());
  for (int j = 0; j < m.R.size(); ++j) out[j] = map_at(map, c, wrist_plan(m, j));
  return out;
}

struct MapCase {
  int map;
  bool bernoulli;
};
void PrintTo(const MapCase& c, std::ostream* os) {
  *os << reward_maps()[c.map].name << (c.bernoulli ? " bernoulli" : " deterministic");
}
std::string case_name(const ::testing::TestParamInfo<MapCase>& info) {
  return reward_maps()[info.param.map].name +
         (info.param.bernoulli ? "_bernoulli" : "_deterministic");
}

class WristRewardMap : public ::testing::TestWithParam<MapCase> {};

// Pure babbling (α = 1, as in SE2 and SE4), 2000 attempts. Observed Pearson correlations between
// the learned p_R and the map over 20 seeds per case: minimum 0.756 (xor, Bernoulli), means
// 0.82–0.94, standard deviation about 0.03. The threshold 0.70 sits about 4 standard deviations
// below the lowest mean, so it does not flake, yet an unlearned (uniform: correlation undefined),
// sign-flipped (negative) or blurred-out learner fails it. p_R cannot reach 1: it is the product
// of three learned factors smeared by R's Gaussian output code. The learned p_R must also follow
// its own map better than any of the other maps.
TEST_P(WristRewardMap, LearnedWristDistributionFollowsTheMapWhileBabbling) {
  const RewardMap& map = reward_maps()[GetParam().map];
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    const Config c = wrist_config(1.0, 2000);
    SyntheticWorld world = wrist_world(map, c, GetParam().bernoulli);
    MemorySink sink;
    Learner learner(c, seed);
    learner.run(world, sink);
    const Eigen::VectorXd p_R = marginal_p_R(learner.model(), learner.weights());
    const double own = pearson(p_R, map_over_R(map, c, learner.model()));
    EXPECT_GT(own, 0.70) << map.name << " seed " << seed;
    for (const RewardMap& other : reward_maps()) {
      if (other.name == map.name) continue;
      EXPECT_GT(own, pearson(p_R, map_over_R(other, c, learner.model())))
          << map.name << " vs " << other.name << " seed " << seed;
    }
  }
}

// With α = 0.5 the learner exploits: its positive feedback concentrates p_R on part of the
// rewarded region, so the correlation with the whole map drops (observed 0.19–0.73) while the
// mass of p_R on rewarded units (map >= 0.5) rises: observed minimum 0.92 over 20 seeds per case
// (uniform share: 0.08–0.50). Threshold 0.85.
TEST_P(WristRewardMap, ExploitingLearnerPutsItsMassOnRewardedWrists) {
  const RewardMap& map = reward_maps()[GetParam().map];
  for (std::uint64_t seed : {4u, 5u}) {
    const Config c = wrist_config(0.5, 2000);
    SyntheticWorld world = wrist_world(map, c, GetParam().bernoulli);
    MemorySink sink;
    Learner learner(c, seed);
    learner.run(world, sink);
    const Eigen::VectorXd p_R = marginal_p_R(learner.model(), learner.weights());
    const Eigen::VectorXd m = map_over_R(map, c, learner.model());
    double mass = 0.0;
    for (int j = 0; j < m.size(); ++j) mass += m[j] >= 0.5 ? p_R[j] : 0.0;
    EXPECT_GT(mass, 0.85) << map.name << " seed " << seed;
  }
}

INSTANTIATE_TEST_SUITE_P(Maps, WristRewardMap,
                         ::testing::Values(MapCase{0, false}, MapCase{0, true}, MapCase{1, false},
                                           MapCase{1, true}, MapCase{2, false}, MapCase{2, true},
                                           MapCase{3, false}, MapCase{3, true}),
                         case_name);

TEST(WristRewardMapSession, TestSuccessRisesClearlyAboveTheUntrainedBaseline) {
  // The untrained network's test point (attempt 0) picks uniformly, so for a deterministic map
  // its success rate estimates the fraction of rewarded R units; after learning the test rate
  // must be far above it (observed: baseline 0.17, final >= 0.985 over 20 seeds).
  const RewardMap& disk = reward_maps()[0];
  const Config c = wrist_config(0.5, 2000);
  for (std::uint64_t seed : {7u, 8u}) {
    SyntheticWorld world = wrist_world(disk, c, false);
    MemorySink sink;
    Learner learner(c, seed);
    learner.run(world, sink);
    const Eigen::VectorXd m = map_over_R(disk, c, learner.model());
    const double fraction = (m.array() >= 0.5).cast<double>().mean();
    const TestPoint& baseline = sink.tests.front();
    const TestPoint& trained = sink.tests.back();
    ASSERT_EQ(baseline.attempt, 0);
    ASSERT_EQ(trained.attempt, c.MAXBABBLE);
    const double sd = std::sqrt(fraction * (1 - fraction) / double(baseline.trials));
    EXPECT_NEAR(baseline.success_rate, fraction, 4 * sd);
    EXPECT_GT(trained.success_rate, baseline.success_rate + 0.5);
    // The babbling curve rises too (α = 0.5: half the picks still exploit what was learned).
    EXPECT_GT(sink.blocks.back().success_rate, fraction + 0.2);
  }
}

// ---- the H layer ---------------------------------------------------------------------------

/// SE1a-like: no R, H 7 (azimuth −30..90) × 7 (elevation −60..60). Reach 1 fails beyond 60°
/// azimuth (two columns of H); grasps succeed inside a disk of normalized (azimuth, elevation).
struct HandMapWorld {
  Config c;
  static bool reachable(const sim::HandPositionPlan& p) { return p.azimuth_rad < deg_to_rad(60.0); }
  double map(const sim::HandPositionPlan& p) const {
    const double x = normalized(p.azimuth_rad, c.hand_locMER_range_deg);
    const double y = normalized(p.elevation_rad, c.hand_locPAR_range_deg);
    return (x - 0.35) * (x - 0.35) + (y - 0.5) * (y - 0.5) < 0.3 * 0.3 ? 1.0 : 0.0;
  }
  SyntheticWorld world(bool bernoulli) const {
    return SyntheticWorld(
        [this, bernoulli](const sim::Condition&, const sim::HandPositionPlan& p,
                          const std::optional<sim::WristPlan>&,
                          double) { return bernoulli ? 0.05 + 0.9 * map(p) : map(p); },
        [](const sim::Condition&, const sim::HandPositionPlan& p) { return reachable(p); },
        bernoulli);
  }
};

// Observed over 20 seeds (α = 1 and 0.85, deterministic and Bernoulli): correlation of p_H with
// the reachable part of the map 0.91–0.99, and p_H's mass on unreachable units exactly 0 (the
// reach-failure reward 10·rs_neg drives their weights negative). Thresholds: 0.85 and 0.01
// (their uniform share is 14/49).
TEST(HandRewardMap, LearnedHandPositionFollowsTheMapAndAvoidsUnreachableViaPoints) {
  for (bool bernoulli : {false, true}) {
    for (std::uint64_t seed : {1u, 2u}) {
      HandMapWorld hw;
      hw.c = preset("SE1a");
      hw.c.hand_locMER_code_len = hw.c.hand_locPAR_code_len = 7;
      hw.c.hand_locRAD_code_len = 1;
      hw.c.virtual_finger_code_len = 3;
      hw.c.MAXBABBLE = hw.c.snapshot_every = hw.c.curve_block = 1000;
      hw.c.test_attempts = 200;
      hw.c.Randomness = 0.85;
      SyntheticWorld world = hw.world(bernoulli);
      MemorySink sink;
      Learner learner(hw.c, seed);
      learner.run(world, sink);
      const CircuitModel& m = learner.model();
      CircuitBuffers b(m);
      hand_position_distribution(m, learner.weights(), m.conditions.affordance_codes[0], b);
      Eigen::VectorXd target(m.H.size());
      double unreachable_mass = 0.0;
      for (int h = 0; h < m.H.size(); ++h) {
        const auto plan = hand_position_plan(m, h);
        target[h] = HandMapWorld::reachable(plan) ? hw.map(plan) : 0.0;
        if (!HandMapWorld::reachable(plan)) unreachable_mass += b.p_H[h];
      }
      EXPECT_GT(pearson(b.p_H, target), 0.85) << "seed " << seed << " bernoulli " << bernoulli;
      EXPECT_LT(unreachable_mass, 0.01);
      EXPECT_GT(sink.tests.back().success_rate, sink.tests.front().success_rate + 0.4);
    }
  }
}

}  // namespace
}  // namespace ilgm::learn
