// Tests of the learning session and test mode (MODEL.md §5.5) against synthetic worlds: what is
// reported and when, the attempt/approach/condition bookkeeping, determinism, faults and stop.
#include "ilgm/learn/session.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <set>
#include <sstream>
#include <vector>

#include "ilgm/core/error.hpp"
#include "ilgm/learn/memory_sink.hpp"
#include "synthetic_world.hpp"

namespace ilgm::learn {
namespace {

using testing::SyntheticWorld;

/// Default layers (H 7x7x1, R 9x9x1, V 10), a short session.
Config small_config() {
  Config c;
  c.MAXBABBLE = 650;
  c.MAXROTATE = 3;
  c.MAXREACH = 1;
  c.snapshot_every = 200;
  c.curve_block = 100;
  c.test_attempts = 20;
  c.Randomness = 0.5;
  c.posture_samples = 0;
  return c;
}

/// Grasps succeed when the bank is in the lower (more pronated/supinated) half of its range.
SyntheticWorld bank_world(bool bernoulli = false) {
  return SyntheticWorld(
      [](const sim::Condition&, const sim::HandPositionPlan&,
         const std::optional<sim::WristPlan>& wrist,
         double) { return wrist && wrist->bank_rad < deg_to_rad(-85.0) ? 0.9 : 0.1; },
      {}, bernoulli);
}

bool same_weights(const CircuitWeights& a, const CircuitWeights& b) {
  return a.W_AH == b.W_AH && a.W_AV == b.W_AV && a.W_AR == b.W_AR && a.W_HR == b.W_HR &&
         a.W_VR == b.W_VR;
}
bool same_weights(const WeightSnapshot& a, const CircuitWeights& b) {
  return a.W_AH == b.W_AH && a.W_AV == b.W_AV && a.W_AR == b.W_AR && a.W_HR == b.W_HR &&
         a.W_VR == b.W_VR;
}

TEST(Session, ReportsBlocksSnapshotsAndTestsAtTheRightAttempts) {
  const Config c = small_config();
  SyntheticWorld world = bank_world();
  MemorySink sink;
  Learner learner(c, 1);
  const CircuitWeights initial = learner.weights();
  const SessionSummary summary = learner.run(world, sink);
  EXPECT_FALSE(summary.stopped);
  EXPECT_EQ(summary.attempts, 650);

  ASSERT_EQ(sink.blocks.size(), 7u);  // 6 full blocks of 100, then 50
  std::int64_t attempts = 0, successes = 0;
  for (std::size_t i = 0; i < sink.blocks.size(); ++i) {
    const BlockStats& b = sink.blocks[i];
    EXPECT_EQ(b.block, std::int64_t(i));
    EXPECT_EQ(b.first_attempt, attempts);
    EXPECT_EQ(b.attempts, i < 6 ? 100 : 50);
    EXPECT_DOUBLE_EQ(b.success_rate, double(b.successes) / double(b.attempts));
    EXPECT_EQ(b.grasp_counts[0], b.successes);  // the synthetic world's successes are "power"
    attempts += b.attempts;
    successes += b.successes;
  }
  EXPECT_EQ(attempts, 650);
  EXPECT_EQ(successes, summary.successes);

  const std::vector<std::int64_t> moments{0, 200, 400, 600, 650};
  ASSERT_EQ(sink.snapshots.size(), moments.size());
  ASSERT_EQ(sink.tests.size(), moments.size());
  EXPECT_EQ(summary.snapshots, std::int64_t(moments.size()));
  EXPECT_EQ(snapshot_count(c), std::int64_t(moments.size()));  // the count the runner orders by
  for (std::size_t i = 0; i < moments.size(); ++i) {
    EXPECT_EQ(sink.snapshots[i].attempt, moments[i]);
    EXPECT_EQ(sink.tests[i].attempt, moments[i]);
    EXPECT_EQ(sink.tests[i].trials, c.test_attempts);
  }
  EXPECT_TRUE(same_weights(sink.snapshots.front(), initial));  // attempt 0: untrained
  EXPECT_TRUE(same_weights(sink.snapshots.back(), learner.weights()));
  EXPECT_FALSE(same_weights(sink.snapshots[1], initial));
  EXPECT_TRUE(sink.attempts.empty());  // record_attempts off
  EXPECT_TRUE(sink.postures.empty());  // posture_samples 0

  const std::string table = format_curves(sink);
  std::istringstream lines(table);
  std::string line;
  int n_lines = 0;
  while (std::getline(lines, line)) ++n_lines;
  EXPECT_EQ(n_lines, 2 + 7 + 2 + 5);  // two titles and headers, 7 blocks, 5 test points
}

TEST(Session, ApproachesReachOnceThenMaxRotateWristTrials) {
  // Every reach succeeds: the learner reaches once per approach of MAXROTATE = 3 attempts,
  // each test trial reaches once, and after a test in the middle of an approach the learner
  // reaches the same via point again (snapshots at 200 and 400 fall inside an approach, 600 and
  // 650 do not).
  const Config c = small_config();
  SyntheticWorld world = bank_world();
  MemorySink sink;
  Learner(c, 2).run(world, sink);
  const std::int64_t learning_reaches = (650 + 2) / 3, test_reaches = 5 * 20, re_reaches = 2;
  EXPECT_EQ(world.reach_calls, learning_reaches + test_reaches + re_reaches);
  EXPECT_EQ(world.grasp_calls, 650 + test_reaches);
  EXPECT_EQ(world.grasps_without_via_point, 0);
}

TEST(Session, FailedReachIsOneAttemptTeachingAToHOnly) {
  Config c = small_config();
  c.record_attempts = true;
  SyntheticWorld failing([](auto&&...) { return 1.0; },
                         [](const sim::Condition&, const sim::HandPositionPlan&) { return false; });
  MemorySink sink;
  Learner learner(c, 3);
  const CircuitWeights initial = learner.weights();
  learner.run(failing, sink);
  EXPECT_EQ(failing.grasp_calls, 0);
  EXPECT_EQ(failing.reach_calls, 650 + 5 * 20);  // one reach per attempt, one per test trial
  ASSERT_EQ(sink.attempts.size(), 650u);
  const double rs = c.reach_fail_factor * c.negReinforcement;
  for (const auto& r : sink.attempts) {
    EXPECT_EQ(r.outcome, sim::Outcome::kReach1Failed);
    EXPECT_EQ(r.reward, rs);
    EXPECT_TRUE(std::isnan(r.E));
    EXPECT_GE(r.h_unit, 0);
    EXPECT_EQ(r.v_unit, -1);
    EXPECT_EQ(r.r_unit, -1);
  }
  for (const auto& b : sink.blocks) {
    EXPECT_EQ(b.reach1_failures, b.attempts);
    EXPECT_DOUBLE_EQ(b.mean_reward, rs);
    EXPECT_TRUE(std::isnan(b.mean_E));
  }
  const CircuitWeights& w = learner.weights();
  EXPECT_NE(w.W_AH, initial.W_AH);
  EXPECT_EQ(w.W_AV, initial.W_AV);
  EXPECT_EQ(w.W_AR, initial.W_AR);
  EXPECT_EQ(w.W_HR, initial.W_HR);
  EXPECT_EQ(w.W_VR, initial.W_VR);
  // Identity: the total change of W_AH is η_AH·rs per attempt, on the picked rows.
  const double total_change = (w.W_AH - initial.W_AH).sum();
  EXPECT_NEAR(total_change, 650 * learner.model().eta.AH * rs, 1e-9);
}

TEST(Session, AttemptRecordsFollowTheSession) {
  Config c = small_config();
  c.record_attempts = true;
  SyntheticWorld world = bank_world();
  MemorySink sink;
  const SessionSummary summary = Learner(c, 4).run(world, sink);
  ASSERT_EQ(sink.attempts.size(), 650u);
  std::int64_t successes = 0;
  const CircuitModel m = build_circuit_model(c);
  for (std::size_t i = 0; i < sink.attempts.size(); ++i) {
    const AttemptRecord& r = sink.attempts[i];
    EXPECT_EQ(r.attempt, std::int64_t(i));
    ASSERT_GE(r.r_unit, 0);
    ASSERT_LT(r.r_unit, m.R.size());
    EXPECT_GE(r.v_unit, 0);
    EXPECT_LT(r.v_unit, m.V.size());
    const bool success = wrist_plan(m, r.r_unit).bank_rad < deg_to_rad(-85.0);
    EXPECT_EQ(r.outcome == sim::Outcome::kSuccess, success);
    EXPECT_DOUBLE_EQ(r.reward, success ? 1.25 : -0.1);
    successes += success;
    if (i % 3 != 0) {  // one H per approach
      EXPECT_EQ(r.h_unit, sink.attempts[i - 1].h_unit);
    }
  }
  EXPECT_EQ(successes, summary.successes);
}

TEST(Session, ConditionChangesEveryMaxReachApproaches) {
  for (bool sees : {false, true}) {
    Config c = preset(sees ? "SE3b" : "SE3a");
    c.hand_rotBANK_code_len = 4;
    c.hand_rotPITCH_code_len = 3;
    c.MAXBABBLE = 2000;
    c.MAXROTATE = 2;
    c.MAXREACH = 4;
    c.snapshot_every = 2000;
    c.curve_block = 500;
    c.test_attempts = 10;
    c.record_attempts = true;
    SyntheticWorld world = bank_world();
    MemorySink sink;
    Learner learner(c, 5);
    EXPECT_EQ(learner.model().A_size(), sees ? 10 : 1);
    learner.run(world, sink);
    ASSERT_EQ(sink.attempts.size(), 2000u);
    std::set<int> seen;
    for (std::size_t i = 0; i < sink.attempts.size(); ++i) {
      seen.insert(sink.attempts[i].condition);
      // Groups of MAXREACH · MAXROTATE = 8 attempts share one condition.
      if (i % 8 != 0) {
        EXPECT_EQ(sink.attempts[i].condition, sink.attempts[i - 1].condition);
      }
    }
    EXPECT_EQ(seen.size(), 10u);  // 250 draws from 10 conditions
  }
}

TEST(Session, SameSeedIsBitIdenticalDifferentSeedsDiffer) {
  Config c = small_config();
  c.record_attempts = true;
  c.posture_samples = 4;
  auto run = [&](std::uint64_t seed, MemorySink& sink) {
    SyntheticWorld world = bank_world(/*bernoulli=*/true);
    Learner learner(c, seed);
    learner.run(world, sink);
    return learner.weights();
  };
  MemorySink a, b, other;
  const CircuitWeights wa = run(11, a), wb = run(11, b), wo = run(12, other);
  EXPECT_TRUE(same_weights(wa, wb));
  EXPECT_FALSE(same_weights(wa, wo));
  ASSERT_EQ(a.attempts.size(), b.attempts.size());
  for (std::size_t i = 0; i < a.attempts.size(); ++i) {
    EXPECT_EQ(a.attempts[i].r_unit, b.attempts[i].r_unit);
    EXPECT_EQ(a.attempts[i].outcome, b.attempts[i].outcome);
  }
  ASSERT_EQ(a.tests.size(), b.tests.size());
  for (std::size_t i = 0; i < a.tests.size(); ++i) {
    EXPECT_EQ(a.tests[i].successes, b.tests[i].successes);
  }
  ASSERT_EQ(a.postures.size(), b.postures.size());
  for (std::size_t i = 0; i < a.postures.size(); ++i) {
    EXPECT_EQ(a.postures[i].attempt, b.postures[i].attempt);
  }
}

TEST(Session, TestingNeverChangesTheLearningSequence) {
  // Bernoulli rewards and a world whose reach depends on the plan: the learning sequence uses
  // the learner's generator and the world's state; tests use their own generators and the
  // learner restores the world. Snapshots every 7 attempts or only at the end: same learning.
  Config c = small_config();
  auto run = [&](std::int64_t snapshot_every, MemorySink& sink) {
    Config cc = c;
    cc.snapshot_every = snapshot_every;
    SyntheticWorld world(
        [](const sim::Condition&, const sim::HandPositionPlan& plan,
           const std::optional<sim::WristPlan>& wrist, double v) {
          return (wrist->bank_rad < -1.0 ? 0.7 : 0.2) + 0.2 * v * (plan.elevation_rad > 0);
        },
        [](const sim::Condition&, const sim::HandPositionPlan& plan) {
          return plan.azimuth_rad < deg_to_rad(60.0);
        },
        /*bernoulli=*/true);
    Learner learner(cc, 21);
    learner.run(world, sink);
    EXPECT_EQ(world.grasps_without_via_point, 0);
    return learner.weights();
  };
  MemorySink rare, often;
  const CircuitWeights w_rare = run(650, rare), w_often = run(7, often);
  EXPECT_EQ(rare.tests.size(), 2u);
  EXPECT_EQ(often.tests.size(), 1u + 92u + 1u);  // 0, 7, ..., 644, 650
  EXPECT_TRUE(same_weights(w_rare, w_often));
  ASSERT_EQ(rare.blocks.size(), often.blocks.size());
  for (std::size_t i = 0; i < rare.blocks.size(); ++i) {
    EXPECT_EQ(rare.blocks[i].successes, often.blocks[i].successes);
    EXPECT_EQ(rare.blocks[i].reach1_failures, often.blocks[i].reach1_failures);
  }
}

TEST(Session, PosturesAreAReservoirSampleOfSuccesses) {
  Config c = small_config();
  c.record_attempts = true;
  c.posture_samples = 5;
  SyntheticWorld world = bank_world();
  MemorySink sink;
  Learner learner(c, 6);
  learner.run(world, sink);
  ASSERT_EQ(sink.postures.size(), 5u);
  for (std::size_t i = 0; i < sink.postures.size(); ++i) {
    const PostureSample& p = sink.postures[i];
    if (i > 0) {
      EXPECT_LT(sink.postures[i - 1].attempt, p.attempt);
    }
    const AttemptRecord& r = sink.attempts[static_cast<std::size_t>(p.attempt)];
    EXPECT_EQ(r.outcome, sim::Outcome::kSuccess);
    EXPECT_EQ(p.condition, r.condition);
    EXPECT_EQ(p.grasp_type, sim::GraspType::kPower);
    EXPECT_DOUBLE_EQ(p.E, world.success_E);
    EXPECT_DOUBLE_EQ(p.joints[sim::kWristBank], wrist_plan(learner.model(), r.r_unit).bank_rad);
  }
  // More slots than successes: every success is kept.
  c.posture_samples = 100000;
  SyntheticWorld world2 = bank_world();
  MemorySink all;
  const SessionSummary s2 = Learner(c, 6).run(world2, all);
  EXPECT_EQ(std::int64_t(all.postures.size()), s2.successes);
}

TEST(Session, WithoutRLayerTheWristPlanIsEmpty) {
  Config c = preset("SE1a");
  c.hand_locMER_code_len = c.hand_locPAR_code_len = 4;
  c.hand_locRAD_code_len = 2;
  c.MAXBABBLE = 300;
  c.snapshot_every = 100;
  c.record_attempts = true;
  c.test_attempts = 10;
  std::int64_t with_wrist = 0;
  SyntheticWorld world([&](const sim::Condition&, const sim::HandPositionPlan& plan,
                           const std::optional<sim::WristPlan>& wrist, double) {
    with_wrist += wrist.has_value();
    return plan.radius_mu > 200.0 ? 1.0 : 0.0;
  });
  MemorySink sink;
  Learner(c, 7).run(world, sink);
  EXPECT_EQ(with_wrist, 0);
  EXPECT_GT(world.grasp_calls, 300);
  for (const auto& r : sink.attempts) EXPECT_EQ(r.r_unit, -1);
  EXPECT_EQ(sink.snapshots.back().W_HR.rows(), 0);
}

TEST(Session, FaultSwitchThrowsRunErrorAtThatAttempt) {
  Config c = small_config();
  c.fail_at_attempt = 250;
  c.record_attempts = true;
  SyntheticWorld world = bank_world();
  MemorySink sink;
  Learner learner(c, 8);
  EXPECT_THROW(learner.run(world, sink), RunError);
  EXPECT_EQ(sink.attempts.size(), 250u);  // attempts 0..249 were done
  EXPECT_EQ(sink.blocks.size(), 2u);
  EXPECT_EQ(sink.snapshots.size(), 2u);  // 0 and 200
}

TEST(Session, NonFiniteRewardOrWeightThrowsRunError) {
  Config c = small_config();
  {
    SyntheticWorld world = bank_world();
    world.forced_reward = std::numeric_limits<double>::quiet_NaN();
    MemorySink sink;
    Learner learner(c, 9);
    try {
      learner.run(world, sink);
      ADD_FAILURE() << "no RunError";
    } catch (const RunError& e) {
      EXPECT_NE(std::string(e.what()).find("reward"), std::string::npos) << e.what();
    }
  }
  {
    c.eta = 1000.0;  // η·rs overflows to infinity
    SyntheticWorld world = bank_world();
    world.forced_reward = 1.7e308;
    MemorySink sink;
    Learner learner(c, 9);
    try {
      learner.run(world, sink);
      ADD_FAILURE() << "no RunError";
    } catch (const RunError& e) {
      EXPECT_NE(std::string(e.what()).find("weight"), std::string::npos) << e.what();
    }
  }
}

TEST(Session, StopFlagEndsTheRunBetweenAttemptsAndProgressIsReported) {
  Config c = small_config();
  c.MAXBABBLE = 2000;
  c.snapshot_every = 1000;
  c.curve_block = 100;
  std::atomic<bool> stop{false};
  std::vector<std::int64_t> progress;
  SyntheticWorld world = bank_world();
  MemorySink sink;
  Learner learner(c, 10);
  const SessionSummary s = learner.run(world, sink, &stop, [&](std::int64_t done) {
    progress.push_back(done);
    if (done >= 512) stop = true;
  });
  EXPECT_TRUE(s.stopped);
  EXPECT_EQ(s.attempts, 512);
  EXPECT_EQ(progress, (std::vector<std::int64_t>{256, 512, 512}));
  EXPECT_EQ(sink.blocks.size(), 5u);  // no partial block, no final snapshot after a stop
  EXPECT_EQ(sink.snapshots.size(), 1u);

  // Without a stop, progress comes every kProgressEvery attempts and once at the end.
  progress.clear();
  SyntheticWorld world2 = bank_world();
  MemorySink sink2;
  Learner(c, 10).run(world2, sink2, nullptr, [&](std::int64_t done) { progress.push_back(done); });
  ASSERT_EQ(progress.size(), 2000u / kProgressEvery + 1);
  EXPECT_EQ(progress.front(), kProgressEvery);
  EXPECT_EQ(progress.back(), 2000);
}

TEST(TestMode, CoversTheConditionsEvenly) {
  const Config c = preset("SE3b");
  const CircuitModel m = build_circuit_model(c);
  const CircuitWeights w = initial_weights(m);
  CircuitBuffers b(m);
  for (std::int64_t trials : {50, 25}) {
    SyntheticWorld world = bank_world();
    Rng rng(3);
    Rng offgrid_rng(4);
    const TestPoint tp = evaluate_weights(m, w, world, trials, rng, offgrid_rng, b);
    EXPECT_EQ(tp.trials, trials);
    EXPECT_EQ(world.set_condition_calls, 10);
    ASSERT_EQ(world.reaches_by_tilt.size(), 10u);
    for (const auto& [tilt, n] : world.reaches_by_tilt) {
      EXPECT_GE(n, trials / 10);
      EXPECT_LE(n, (trials + 9) / 10);
    }
  }
}

/// What a test-mode evaluation drew on the training conditions (on_grid) or on the off-grid
/// ones: the totals and every condition's outcome counts.
std::vector<std::int64_t> drawn(const TestPoint& tp, bool on_grid) {
  std::vector<std::int64_t> out;
  if (on_grid) {
    out = {tp.trials, tp.successes};
  } else {
    out = {tp.offgrid_trials, tp.offgrid_successes};
  }
  for (const ConditionResult& r : tp.conditions) {
    if (r.on_grid != on_grid) continue;
    out.push_back(r.trials);
    out.insert(out.end(), r.outcomes.begin(), r.outcomes.end());
  }
  return out;
}

/// SE3b's tilts tested on the training and the off-grid conditions, in a world whose grasps
/// succeed by chance (drawn from the generator the learner passes) more often for some picks.
Config se3b_both() {
  Config c = preset("SE3b");
  c.MAXBABBLE = 300;
  c.snapshot_every = 100;
  c.curve_block = 100;
  c.test_attempts = 30;
  c.test_conditions = "both";
  c.posture_samples = 0;
  return c;
}
SyntheticWorld chance_world() {
  return SyntheticWorld(
      [](const sim::Condition&, const sim::HandPositionPlan& plan,
         const std::optional<sim::WristPlan>& wrist, double v) {
        return 0.3 + 0.3 * (plan.elevation_rad > 0) + 0.2 * v * (wrist && wrist->bank_rad < 0);
      },
      {}, /*bernoulli=*/true);
}

// session.hpp: snapshot k's test runs on Rng(derive_seed({seed, kTestStreamTag, k})) and its
// off-grid part on Rng(derive_seed({seed, kOffgridTestStreamTag, k})). Replaying each test from
// its snapshot's weights on exactly those generators must give the same draws.
TEST(TestMode, EachSnapshotIsTestedOnTheGeneratorsOfItsSeedAndIndex) {
  const Config c = se3b_both();
  const std::uint64_t seed = 5;
  SyntheticWorld world = chance_world();
  MemorySink sink;
  Learner learner(c, seed);
  learner.run(world, sink);
  ASSERT_EQ(sink.snapshots.size(), 4u);  // 0, 100, 200, 300
  ASSERT_EQ(sink.tests.size(), 4u);
  CircuitBuffers buffers(learner.model());
  for (std::size_t k = 0; k < sink.snapshots.size(); ++k) {
    const WeightSnapshot& s = sink.snapshots[k];
    const CircuitWeights w{s.W_AH, s.W_AV, s.W_AR, s.W_HR, s.W_VR};
    SyntheticWorld replay = chance_world();
    Rng test_rng(derive_seed({seed, kTestStreamTag, k}));
    Rng offgrid_rng(derive_seed({seed, kOffgridTestStreamTag, k}));
    const TestPoint tp =
        evaluate_weights(learner.model(), w, replay, c.test_attempts, test_rng, offgrid_rng, buffers);
    EXPECT_GT(tp.offgrid_trials, 0);
    EXPECT_EQ(drawn(tp, true), drawn(sink.tests[k], true)) << "snapshot " << k;
    EXPECT_EQ(drawn(tp, false), drawn(sink.tests[k], false)) << "snapshot " << k << ", off-grid";
  }
}

// The same weights tested at different snapshots are different samples of the test: with no
// learning (eta = 0) the tests differ only by their generators, and no two may coincide, on
// the training conditions or on the off-grid ones.
TEST(TestMode, EqualWeightsAtDifferentSnapshotsAreTestedOnDifferentDraws) {
  Config c = se3b_both();
  c.eta = 0.0;
  SyntheticWorld world = chance_world();
  MemorySink sink;
  Learner learner(c, 5);
  learner.run(world, sink);
  ASSERT_EQ(sink.tests.size(), 4u);
  for (std::size_t k = 1; k < sink.snapshots.size(); ++k) {
    ASSERT_TRUE(same_weights(sink.snapshots[0], CircuitWeights{sink.snapshots[k].W_AH,
                                                                sink.snapshots[k].W_AV,
                                                                sink.snapshots[k].W_AR,
                                                                sink.snapshots[k].W_HR,
                                                                sink.snapshots[k].W_VR}));
  }
  for (std::size_t i = 0; i < sink.tests.size(); ++i) {
    for (std::size_t j = i + 1; j < sink.tests.size(); ++j) {
      EXPECT_NE(drawn(sink.tests[i], true), drawn(sink.tests[j], true))
          << "snapshots " << i << " and " << j;
      EXPECT_NE(drawn(sink.tests[i], false), drawn(sink.tests[j], false))
          << "snapshots " << i << " and " << j << ", off-grid";
    }
  }
}

TEST(Session, ReEnclosureLearnsAgainFromEveryTouchedGraspWithinTheAttempt) {
  // One touched grasp per session: MAXBABBLE 1, reach succeeds, the grasp is unstable
  // (kUnstable: touched) or, in the second world, never reached (kNoContact: not touched).
  Config c = small_config();
  c.MAXBABBLE = 1;
  c.snapshot_every = 1;
  c.curve_block = 1;
  c.test_attempts = 1;
  for (const std::int64_t repeats : {1, 4}) {
    SCOPED_TRACE(repeats);
    Config once = c, again = c;
    once.re_enclose = false;
    again.re_enclose = true;
    again.re_enclose_repeats = repeats;
    SyntheticWorld w1 = bank_world(), w2 = bank_world();
    MemorySink s1, s2;
    Learner l1(once, 5), l2(again, 5);
    l1.run(w1, s1);
    l2.run(w2, s2);
    EXPECT_EQ(w1.regrasp_calls, 0);
    EXPECT_EQ(w2.regrasp_calls, repeats);
    EXPECT_EQ(s2.blocks.at(0).attempts, 1);  // the attempt counts once
    // The synthetic world repeats the reward: each connection moved (1 + repeats) times as far.
    const CircuitWeights start = Learner(c, 5).weights();
    const auto moved = [&](const Eigen::MatrixXd& after, const Eigen::MatrixXd& before) {
      return (after - before).eval();
    };
    const Eigen::MatrixXd d1 = moved(l1.weights().W_AR, start.W_AR);
    const Eigen::MatrixXd d2 = moved(l2.weights().W_AR, start.W_AR);
    ASSERT_GT(d1.cwiseAbs().maxCoeff(), 0.0);
    EXPECT_LT((d2 - double(1 + repeats) * d1).cwiseAbs().maxCoeff(), 1e-12);
    const Eigen::MatrixXd h1 = moved(l1.weights().W_AH, start.W_AH);
    const Eigen::MatrixXd h2 = moved(l2.weights().W_AH, start.W_AH);
    EXPECT_LT((h2 - double(1 + repeats) * h1).cwiseAbs().maxCoeff(), 1e-12);
  }
  // A failure that touched (kUnstable) is re-enclosed; one that touched nothing is not.
  Config again = c;
  again.re_enclose = true;
  for (const bool touch : {true, false}) {
    SyntheticWorld failing(
        [](const sim::Condition&, const sim::HandPositionPlan&,
           const std::optional<sim::WristPlan>&, double) { return 0.0; });
    failing.failures_touch = touch;
    MemorySink sink;
    Learner(again, 5).run(failing, sink);
    EXPECT_EQ(failing.regrasp_calls, touch ? again.re_enclose_repeats : 0) << touch;
  }
  EXPECT_TRUE(sim::touched(sim::Outcome::kUnstable));
  EXPECT_TRUE(sim::touched(sim::Outcome::kTooFewContacts));
  EXPECT_TRUE(sim::touched(sim::Outcome::kObjectBehindPalm));
  EXPECT_FALSE(sim::touched(sim::Outcome::kNoContact));
  EXPECT_FALSE(sim::touched(sim::Outcome::kHandInObject));
  EXPECT_FALSE(sim::touched(sim::Outcome::kReach1Failed));
}

TEST(Session, InvalidConfigurationIsAnInputError) {
  Config c = small_config();
  c.snapshot_every = c.MAXBABBLE + 1;
  EXPECT_THROW(Learner(c, 1), InputError);
}

}  // namespace
}  // namespace ilgm::learn
