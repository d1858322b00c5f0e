// Test mode per condition: which conditions are evaluated (Config key test_conditions), the
// per-condition counts and the learned modes (learn::ConditionSet::tests, evaluate_weights,
// learned_modes).
#include <gtest/gtest.h>

#include <cmath>
#include <numeric>

#include "ilgm/core/config.hpp"
#include "ilgm/core/error.hpp"
#include "ilgm/learn/circuit.hpp"
#include "ilgm/learn/layers.hpp"
#include "ilgm/learn/session.hpp"
#include "synthetic_world.hpp"

namespace ilgm::learn {
namespace {

using testing::SyntheticWorld;

Config with_tests(const std::string& preset_name, const std::string& which) {
  Config c = preset(preset_name);
  c.test_conditions = which;
  return c;
}

TEST(TestConditions, TrainingOffgridAndBothForTilt) {
  const double step = deg_to_rad(10.0);  // SE3: 10 tilts from 0 to 90 deg
  const ConditionSet training = build_conditions(with_tests("SE3b", "training"));
  ASSERT_EQ(training.tests.size(), 10u);
  EXPECT_EQ(training.training_tests, 10);
  EXPECT_EQ(training.offgrid_tests(), 0);
  for (int u = 0; u < 10; ++u) {
    const TestCondition& t = training.tests[u];
    EXPECT_TRUE(t.on_grid);
    EXPECT_EQ(t.training_index, u);
    EXPECT_EQ(t.placement.tilt_rad, training.placements[u].tilt_rad);
    EXPECT_EQ(t.affordance_code.units, training.affordance_codes[u].units);
    EXPECT_EQ(t.grid_position[0], u);
  }

  const ConditionSet offgrid = build_conditions(with_tests("SE3b", "offgrid"));
  ASSERT_EQ(offgrid.tests.size(), 11u);  // the dual grid: -0.5, 0.5, ..., 9.5
  EXPECT_EQ(offgrid.training_tests, 0);
  for (int i = 0; i < 11; ++i) {
    const TestCondition& t = offgrid.tests[i];
    EXPECT_FALSE(t.on_grid);
    EXPECT_EQ(t.training_index, -1);
    EXPECT_DOUBLE_EQ(t.grid_position[0], i - 0.5);
    EXPECT_NEAR(t.placement.tilt_rad, (i - 0.5) * step, 1e-12);
    // the other placement values are the training ones
    EXPECT_EQ(t.placement.distance_mu, offgrid.placements[0].distance_mu);
    EXPECT_EQ(t.placement.elevation_rad, offgrid.placements[0].elevation_rad);
  }
  // A one-hot tilt code: an off-grid tilt is encoded at a neighbouring unit.
  EXPECT_EQ(offgrid.tests[0].affordance_code.units, std::vector<int>{0});   // -5 deg
  EXPECT_EQ(offgrid.tests[10].affordance_code.units, std::vector<int>{9});  // 95 deg

  const ConditionSet both = build_conditions(with_tests("SE3a", "both"));
  ASSERT_EQ(both.tests.size(), 21u);
  EXPECT_EQ(both.training_tests, 10);
  EXPECT_EQ(both.offgrid_tests(), 11);
  EXPECT_TRUE(both.tests[9].on_grid);
  EXPECT_FALSE(both.tests[10].on_grid);
  // SE3a's A sees nothing: every test condition gets the existence code.
  for (const auto& t : both.tests) EXPECT_EQ(t.affordance_code.units, std::vector<int>{0});
}

TEST(TestConditions, OffgridLocationsLieBetweenAndJustOutsideTheGrid) {
  const ConditionSet set = build_conditions(with_tests("SE4", "both"));
  ASSERT_EQ(set.training_tests, 100);   // 10 x 10 x 1
  ASSERT_EQ(set.offgrid_tests(), 121);  // 11 x 11 x 1
  const double step = deg_to_rad(10.0);  // -45..45 deg in 10 units
  int outside = 0;
  for (int i = set.training_tests; i < static_cast<int>(set.tests.size()); ++i) {
    const TestCondition& t = set.tests[i];
    EXPECT_FALSE(t.on_grid);
    EXPECT_DOUBLE_EQ(t.grid_position[0] - std::floor(t.grid_position[0]), 0.5);
    EXPECT_DOUBLE_EQ(t.grid_position[1] - std::floor(t.grid_position[1]), 0.5);
    EXPECT_EQ(t.grid_position[2], 0.0);
    EXPECT_NEAR(t.placement.azimuth_rad, deg_to_rad(-45.0) + t.grid_position[0] * step, 1e-12);
    EXPECT_NEAR(t.placement.elevation_rad, deg_to_rad(-45.0) + t.grid_position[1] * step, 1e-12);
    EXPECT_EQ(t.placement.distance_mu, set.placements[0].distance_mu);
    const bool out = t.grid_position[0] < 0 || t.grid_position[0] > 9 || t.grid_position[1] < 0 ||
                     t.grid_position[1] > 9;
    outside += out;
    // The Gaussian bump is centred between the units: four units share its peak.
    const auto& v = t.affordance_code.values;
    const double peak = *std::max_element(v.begin(), v.end());
    EXPECT_NEAR(peak, std::exp(-0.5 / 2.0), 1e-12);  // D² = 0.25 + 0.25, obj_encode_var 1
  }
  EXPECT_EQ(outside, 40);  // the ring half a step outside the 10 x 10 grid
}

TEST(TestConditions, OffgridNeedsAConditionGrid) {
  for (const char* which : {"offgrid", "both"}) {
    Config c = preset("SE1b");
    c.test_conditions = which;
    try {
      validate(c);
      ADD_FAILURE() << which << " accepted without a condition";
    } catch (const InputError& e) {
      EXPECT_EQ(e.where().key, "test_conditions");
    }
    Config t = preset("SE3b");
    t.test_conditions = which;
    t.tilt_code_len = 1;
    EXPECT_THROW(validate(t), InputError);
  }
  EXPECT_NO_THROW(validate(with_tests("SE4", "offgrid")));
}

/// Reaches succeed everywhere; a grasp succeeds when the wrist bank is below -45 deg and the
/// object is tilted by less than 45 deg (so the counts differ per condition).
SyntheticWorld tilt_world() {
  return SyntheticWorld([](const sim::Condition& c, const sim::HandPositionPlan&,
                           const std::optional<sim::WristPlan>& w, double) {
    return (c.tilt_rad < deg_to_rad(45.0) && w && w->bank_rad < deg_to_rad(-45.0)) ? 1.0 : 0.0;
  });
}

TEST(TestConditions, PerConditionCountsAddUpAndTheTrainingTotalsDoNotDependOnOffgrid) {
  const Config c_train = with_tests("SE3b", "training");
  const Config c_both = with_tests("SE3b", "both");
  const CircuitModel m_train = build_circuit_model(c_train);
  const CircuitModel m_both = build_circuit_model(c_both);
  const CircuitWeights w = initial_weights(m_train);
  CircuitBuffers b_train(m_train), b_both(m_both);
  SyntheticWorld world1 = tilt_world(), world2 = tilt_world();
  Rng r1(7), o1(8), r2(7), o2(8);
  const TestPoint train = evaluate_weights(m_train, w, world1, 95, r1, o1, b_train);
  const TestPoint both = evaluate_weights(m_both, w, world2, 95, r2, o2, b_both);

  // The training totals are bit-identical whether off-grid conditions are evaluated too.
  EXPECT_EQ(train.trials, 95);
  EXPECT_EQ(both.trials, train.trials);
  EXPECT_EQ(both.successes, train.successes);
  EXPECT_EQ(both.success_rate, train.success_rate);
  EXPECT_EQ(both.grasp_counts, train.grasp_counts);
  EXPECT_EQ(train.offgrid_trials, 0);
  EXPECT_TRUE(std::isnan(train.offgrid_success_rate));
  EXPECT_EQ(both.offgrid_trials, 95);
  ASSERT_EQ(train.conditions.size(), 10u);
  ASSERT_EQ(both.conditions.size(), 21u);
  EXPECT_EQ(train.conditions[3].successes, both.conditions[3].successes);

  // Per-condition counts add up to the set totals; trials spread evenly (95 over 10 and 11).
  std::int64_t on_trials = 0, on_successes = 0, off_trials = 0, off_successes = 0;
  for (const ConditionResult& r : both.conditions) {
    EXPECT_GE(r.trials, 8);
    EXPECT_LE(r.trials, 10);
    const std::int64_t outcomes = std::accumulate(r.outcomes.begin(), r.outcomes.end(), 0LL);
    EXPECT_EQ(outcomes, r.trials);
    EXPECT_EQ(r.outcomes[static_cast<int>(sim::Outcome::kSuccess)], r.successes);
    EXPECT_DOUBLE_EQ(r.success_rate, double(r.successes) / double(r.trials));
    (r.on_grid ? on_trials : off_trials) += r.trials;
    (r.on_grid ? on_successes : off_successes) += r.successes;
  }
  EXPECT_EQ(on_trials, both.trials);
  EXPECT_EQ(on_successes, both.successes);
  EXPECT_EQ(off_trials, both.offgrid_trials);
  EXPECT_EQ(off_successes, both.offgrid_successes);
  // The world's rule is visible per condition: nothing succeeds at 50..90 deg.
  for (int u = 5; u < 10; ++u) EXPECT_EQ(both.conditions[u].successes, 0) << u;
  int some = 0;
  for (int u = 0; u < 5; ++u) some += both.conditions[u].successes > 0;
  EXPECT_GT(some, 0);
}

TEST(LearnedModes, AreTheMostProbableUnitsAndTheMeansOfTheDistributions) {
  Config c = preset("SE3b");
  const CircuitModel m = build_circuit_model(c);
  CircuitWeights w = initial_weights(m);
  CircuitBuffers b(m);
  // Tilt unit 2 prefers H unit 7 (probability 0.5) and R unit 30 given it.
  const int a_unit = 2, h = 7, r = 30;
  SparseCode a;
  a.units = {a_unit};
  a.values = {1.0};
  w.W_AH.col(a_unit).setZero();
  w.W_AH(h, a_unit) = 1.0;
  w.W_AH(h + 1, a_unit) = 1.0;  // a tie is broken toward the lower unit
  w.W_AR.col(a_unit).setConstant(0.01);
  w.W_AR(r, a_unit) = 1.0;
  const LearnedModes modes = learned_modes(m, w, a, b);
  const sim::HandPositionPlan hp = hand_position_plan(m, h), hp1 = hand_position_plan(m, h + 1);
  EXPECT_EQ(modes.h_mode.azimuth_rad, hp.azimuth_rad);
  EXPECT_EQ(modes.h_mode.elevation_rad, hp.elevation_rad);
  EXPECT_EQ(modes.h_mode.radius_mu, hp.radius_mu);
  EXPECT_DOUBLE_EQ(modes.h_mode_p, 0.5);
  EXPECT_NEAR(modes.h_mean.radius_mu, 0.5 * (hp.radius_mu + hp1.radius_mu), 1e-9);
  const sim::WristPlan rp = wrist_plan(m, r);
  EXPECT_EQ(modes.r_mode.bank_rad, rp.bank_rad);
  EXPECT_EQ(modes.r_mode.pitch_rad, rp.pitch_rad);
  const double p_r = 1.0 / (1.0 + 0.01 * (m.R.size() - 1));  // W_HR, W_VR uniform
  EXPECT_NEAR(modes.r_mode_p, p_r, 1e-12);
  // V is uniform: its mode is the first unit, its mean the middle of 0..1.
  EXPECT_EQ(modes.v_mode, 0.0);
  EXPECT_NEAR(modes.v_mean, 0.5, 1e-12);

  // Without an R layer (SE1a) the R entries are NaN.
  const CircuitModel m1 = build_circuit_model(preset("SE1a"));
  CircuitBuffers b1(m1);
  SparseCode one;
  one.units = {0};
  one.values = {1.0};
  const LearnedModes none = learned_modes(m1, initial_weights(m1), one, b1);
  EXPECT_TRUE(std::isnan(none.r_mode.bank_rad));
  EXPECT_TRUE(std::isnan(none.r_mean.pitch_rad));
  EXPECT_TRUE(std::isnan(none.r_mode_p));
  EXPECT_FALSE(std::isnan(none.h_mode.azimuth_rad));
}

}  // namespace
}  // namespace ilgm::learn
