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

/// One test-mode evaluation (weights as at `attempt`, α = 0, learning off).
struct TestPoint {
  std::int64_t attempt = 0;         ///< attempts of learning done when the weights were taken
  std::int64_t trials = 0;
  std::int64_t successes = 0;
  double success_rate = 0.0;
  double mean_E = 0.0;
  GraspCounts grasp_counts{};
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
