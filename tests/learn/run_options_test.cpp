// Run options (the keys of role RunOption in config_keys.inc) choose what a learner records and
// how it is tested; they are left out of a run's identity, so a learner must babble and learn
// exactly the same whatever their values. These tests run real sessions (sim::GraspWorld) and
// compare every attempt and the final weights bit for bit.
#include <gtest/gtest.h>

#include <set>
#include <string>
#include <vector>

#include "ilgm/core/config.hpp"
#include "ilgm/learn/memory_sink.hpp"
#include "ilgm/learn/session.hpp"
#include "ilgm/sim/world.hpp"

namespace ilgm::learn {
namespace {

struct Session {
  MemorySink sink;
  SessionSummary summary;
};

Session run_session(const Config& c, std::uint64_t seed) {
  const sim::WorldModel model(c);
  sim::GraspWorld world(model);
  Session s;
  Learner learner(c, seed);
  s.summary = learner.run(world, s.sink);
  return s;
}

bool same_record(const AttemptRecord& a, const AttemptRecord& b) {
  return a.attempt == b.attempt && a.condition == b.condition && a.h_unit == b.h_unit &&
         a.v_unit == b.v_unit && a.r_unit == b.r_unit && a.outcome == b.outcome &&
         (a.E == b.E || (a.E != a.E && b.E != b.E)) && a.reward == b.reward &&
         a.n_contacts == b.n_contacts && a.grasp_type == b.grasp_type;
}

void expect_same_learning(const Session& a, const Session& b, const std::string& what) {
  EXPECT_EQ(a.summary.attempts, b.summary.attempts) << what;
  EXPECT_EQ(a.summary.successes, b.summary.successes) << what;
  ASSERT_FALSE(a.sink.snapshots.empty()) << what;
  ASSERT_FALSE(b.sink.snapshots.empty()) << what;
  const WeightSnapshot& wa = a.sink.snapshots.back();
  const WeightSnapshot& wb = b.sink.snapshots.back();
  EXPECT_EQ(wa.attempt, wb.attempt) << what;
  EXPECT_TRUE(wa.W_AH == wb.W_AH && wa.W_AV == wb.W_AV && wa.W_AR == wb.W_AR &&
              wa.W_HR == wb.W_HR && wa.W_VR == wb.W_VR)
      << what << ": the final weights differ";
  if (!a.sink.attempts.empty() && !b.sink.attempts.empty()) {
    ASSERT_EQ(a.sink.attempts.size(), b.sink.attempts.size()) << what;
    for (std::size_t i = 0; i < a.sink.attempts.size(); ++i) {
      ASSERT_TRUE(same_record(a.sink.attempts[i], b.sink.attempts[i]))
          << what << ": attempt " << i << " differs";
    }
  }
}

struct Variant {
  std::string key;
  Value value;
};

class RunOptions : public ::testing::TestWithParam<const char*> {};

TEST_P(RunOptions, LeaveEveryAttemptAndTheFinalWeightsBitIdentical) {
  Config base = preset(GetParam());
  base.MAXBABBLE = 400;
  base.snapshot_every = 200;
  base.curve_block = 100;
  base.test_attempts = 20;
  base.record_attempts = true;
  base.posture_samples = 4;
  const std::uint64_t seed = 17;
  const Session reference = run_session(base, seed);
  ASSERT_GT(reference.summary.successes, 0) << "a session without a success tests little";

  std::vector<Variant> variants{{"record_attempts", false},
                                {"posture_samples", std::int64_t{0}},
                                {"posture_samples", std::int64_t{1}},
                                {"fail_at_attempt", std::int64_t{100000}},
                                {"snapshot_every", std::int64_t{37}},
                                {"curve_block", std::int64_t{77}},
                                {"test_attempts", std::int64_t{7}}};
  if (base.condition != "none") variants.push_back({"test_conditions", std::string("both")});
  std::set<std::string> covered;
  for (const Variant& v : variants) {
    Config c = base;
    set_value(c, v.key, v.value, {});
    const std::string what = std::string(GetParam()) + " " + v.key + " = " + format_value(v.value);
    ASSERT_EQ(identity_json(c), identity_json(base)) << what;
    const Session other = run_session(c, seed);
    expect_same_learning(reference, other, what);
    if (c.curve_block == base.curve_block) {
      ASSERT_EQ(other.sink.blocks.size(), reference.sink.blocks.size()) << what;
      for (std::size_t i = 0; i < other.sink.blocks.size(); ++i) {
        EXPECT_EQ(other.sink.blocks[i].successes, reference.sink.blocks[i].successes) << what;
        EXPECT_EQ(other.sink.blocks[i].mean_reward, reference.sink.blocks[i].mean_reward) << what;
      }
    }
    covered.insert(v.key);
  }
  for (const auto& k : config_keys()) {
    if (k.role == KeyRole::RunOption && (k.name != "test_conditions" || base.condition != "none")) {
      EXPECT_TRUE(covered.count(k.name)) << "run option " << k.name << " is not tested";
    }
  }
}

// A science key, changed, does change the learning: the comparison above can fail.
TEST(RunOptionsControl, AScienceKeyChangesTheLearning) {
  Config base = preset("SE1b");
  base.MAXBABBLE = 400;
  base.snapshot_every = 200;
  base.curve_block = 100;
  base.test_attempts = 20;
  base.record_attempts = true;
  Config other = base;
  other.Randomness = 0.9;
  const Session a = run_session(base, 17), b = run_session(other, 17);
  const WeightSnapshot& wa = a.sink.snapshots.back();
  const WeightSnapshot& wb = b.sink.snapshots.back();
  EXPECT_FALSE(wa.W_AH == wb.W_AH && wa.W_AR == wb.W_AR);
}

INSTANTIATE_TEST_SUITE_P(Presets, RunOptions,
                         ::testing::Values("SE1a", "SE1b", "SE2", "SE3b", "SE4"));

}  // namespace
}  // namespace ilgm::learn
