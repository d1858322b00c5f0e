// ilgm/sim/environment.hpp — what the learner asks of the world, one call per step of
// MODEL.md §4. The learner (ilgm/learn) is written against this interface only, so it can be
// tested against synthetic reward maps; the simulated arm/hand world implements it for real runs.
#pragma once

#include <optional>

#include "ilgm/core/rng.hpp"
#include "ilgm/sim/types.hpp"

namespace ilgm::sim {

/// An input condition (MODEL.md §5.5): the object's placement. Angles in radians, lengths in mu.
struct Condition {
  double tilt_rad = 0.0;        ///< rotation about the forward axis x
  double azimuth_rad = 0.0;     ///< object centre, spherical from the shoulder (MODEL.md §1)
  double elevation_rad = 0.0;
  double distance_mu = 1300.0;
};

/// The hand-position plan decoded from H: spherical offset of the via point around the object.
struct HandPositionPlan {
  double azimuth_rad = 0.0;
  double elevation_rad = 0.0;
  double radius_mu = 400.0;
};

/// The wrist plan decoded from R (absent when automatic hand orientation is on).
struct WristPlan {
  double bank_rad = 0.0;
  double pitch_rad = 0.0;
  double heading_rad = 0.0;
};

/// Everything one grasp attempt produced.
struct AttemptResult {
  Outcome outcome = Outcome::kNoContact;
  double E = 0.0;            ///< stability cost; NaN when it was not computed
  double reward = 0.0;       ///< rs (MODEL.md §4.10); for kReach1Failed: reach_fail_factor·rs_neg
  int n_contacts = 0;        ///< contacts in the contact list, palm included
  bool palm_contact = false;
  GraspType grasp_type = GraspType::kNone;  ///< classified for successful grasps
  JointVector final_joints = JointVector::Zero();  ///< posture at the end of the attempt
};

class Environment {
 public:
  virtual ~Environment() = default;
  /// Places the object for a new input condition.
  virtual void set_condition(const Condition& condition) = 0;
  /// Reach 1: from the start posture to the via point of `plan`. Returns false on failure
  /// (the approach is then abandoned); on success the arm rests at the via point.
  /// Must be deterministic given the current condition and `plan`: after a test-mode evaluation
  /// the learner places its condition again and repeats reach 1 to resume an approach.
  virtual bool reach_via_point(const HandPositionPlan& plan) = 0;
  /// Wrist, reach 2 (approach), enclosure, contact list, stability and reward, starting from
  /// the via-point posture of the last successful reach_via_point(). `wrist` is empty when the
  /// hand orients itself (SE1a). `v` in [0, 1] is the virtual-finger value.
  virtual AttemptResult grasp(const std::optional<WristPlan>& wrist, double v, Rng& rng) = 0;
  /// The original's re-enclosure (Config key re_enclose): from where the last grasp() ended,
  /// the fingers close again and the grasp is evaluated again (contact list, a new force
  /// search, reward), the arm and wrist staying. Precondition: the last grasp() touched the
  /// object (its outcome is none of kNoContact, kHandInObject).
  virtual AttemptResult regrasp(Rng& rng) = 0;
};

/// True for the outcomes of a grasp whose approach touched the object (the hand enclosed it).
inline bool touched(Outcome outcome) {
  return outcome != Outcome::kNoContact && outcome != Outcome::kHandInObject &&
         outcome != Outcome::kReach1Failed;
}

}  // namespace ilgm::sim
