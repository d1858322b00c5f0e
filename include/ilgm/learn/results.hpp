// ilgm/learn/results.hpp — what one learner reports, and the sink it reports to.
//
// The learner does no file I/O: it hands every result to a ResultSink as soon as it exists, so
// memory stays constant over a run and the engine can stream results to HDF5 from one writer
// thread. Counts are per block of `curve_block` attempts (the last block may be shorter).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "ilgm/sim/environment.hpp"  // sim::Condition
#include "ilgm/sim/types.hpp"

namespace ilgm::learn {

using GraspCounts = std::array<std::int64_t, sim::kNumGraspTypes>;  ///< power, precision, side, other

/// One block of the learning (babbling) curve.
struct BlockStats {
  std::int64_t block = 0;           ///< 0-based block index
  std::int64_t first_attempt = 0;   ///< 0-based index of the block's first attempt
  std::int64_t attempts = 0;        ///< attempts in this block
  std::int64_t successes = 0;
  double success_rate = 0.0;        ///< successes / attempts
  double mean_reward = 0.0;
  double mean_E = 0.0;              ///< over attempts where E was computed (NaN if none)
  std::int64_t reach1_failures = 0;
  std::int64_t no_contact = 0;      ///< approaches that touched nothing
  std::int64_t hand_in_object = 0;  ///< attempts that began with the hand inside the object
  GraspCounts grasp_counts{};       ///< of successful grasps
};

using OutcomeCounts = std::array<std::int64_t, sim::kNumOutcomes>;  ///< indexed by sim::Outcome

/// What the circuit would plan for one input at α = 0: each layer's most probable unit (its
/// mode: the lowest-numbered unit of largest probability), that unit's probability, and the
/// distribution's mean of each decoded value. R is taken given the H and V modes; without an R
/// layer (SE1a) its entries are NaN. Angles in rad, the radius in mu.
struct LearnedModes {
  sim::HandPositionPlan h_mode, h_mean;
  double h_mode_p = 0.0;
  double v_mode = 0.0, v_mean = 0.0, v_mode_p = 0.0;
  sim::WristPlan r_mode, r_mean;
  double r_mode_p = 0.0;
};

/// Test mode's results for one condition (Config key test_conditions).
struct ConditionResult {
  sim::Condition placement;
  bool on_grid = true;  ///< a training condition; false: off-grid (never trained)
  std::array<double, 3> grid_position{0.0, 0.0, 0.0};  ///< fractional, on the condition grid
  std::int64_t trials = 0;
  std::int64_t successes = 0;
  double success_rate = 0.0;  ///< successes / trials (NaN without trials)
  double mean_E = 0.0;        ///< over trials where E was computed (NaN if none)
  OutcomeCounts outcomes{};   ///< trials per outcome (a failed reach 1 is kReach1Failed)
  GraspCounts grasp_counts{}; ///< of successful trials
  LearnedModes modes;
};

/// One test-mode evaluation (weights as at `attempt`, α = 0, learning off). The totals are over
/// the training conditions (trials = 0 and NaN rates when test_conditions is "offgrid"); the
/// offgrid_ totals over the off-grid ones (0 trials and NaN when they are not evaluated).
struct TestPoint {
  std::int64_t attempt = 0;         ///< attempts of learning done when the weights were taken
  std::int64_t trials = 0;
  std::int64_t successes = 0;
  double success_rate = 0.0;
  double mean_E = 0.0;
  GraspCounts grasp_counts{};
  std::int64_t offgrid_trials = 0;
  std::int64_t offgrid_successes = 0;
  double offgrid_success_rate = 0.0;
  /// One entry per evaluated condition, in the order of ConditionSet::tests.
  std::vector<ConditionResult> conditions;
};

/// The connection matrices at one moment. Each matrix is [post units × pre units].
struct WeightSnapshot {
  std::int64_t attempt = 0;
  Eigen::MatrixXd W_AH, W_AV, W_AR, W_HR, W_VR;
};

/// One row of the optional per-attempt table.
struct AttemptRecord {
  std::int64_t attempt = 0;
  std::int32_t condition = 0;       ///< input condition index (= its A unit when A sees it)
  std::int32_t h_unit = -1, v_unit = -1, r_unit = -1;  ///< -1 where not chosen (R in SE1a)
  sim::Outcome outcome = sim::Outcome::kNoContact;
  double E = 0.0;
  double reward = 0.0;
  std::int32_t n_contacts = 0;
  sim::GraspType grasp_type = sim::GraspType::kNone;
};

/// A final hand posture of a successful grasp, for pictures.
struct PostureSample {
  std::int64_t attempt = 0;
  std::int32_t condition = 0;
  sim::Condition placement;
  sim::JointVector joints = sim::JointVector::Zero();  ///< radians, order of sim::Joint
  double E = 0.0;
  sim::GraspType grasp_type = sim::GraspType::kNone;
};

/// Receives a learner's results in order. Implementations must not throw on ordinary use.
class ResultSink {
 public:
  virtual ~ResultSink() = default;
  virtual void on_block(const BlockStats& block) = 0;
  virtual void on_test(const TestPoint& test) = 0;
  virtual void on_snapshot(const WeightSnapshot& snapshot) = 0;
  virtual void on_attempt(const AttemptRecord& record) = 0;  ///< only if record_attempts
  virtual void on_posture(const PostureSample& posture) = 0;
};

}  // namespace ilgm::learn
