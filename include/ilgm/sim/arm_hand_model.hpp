// ilgm/sim/arm_hand_model.hpp — the immutable description of the simulated arm and hand.
//
// ArmHandModel is built once from a Config (MODEL.md §2 geometry in mu, joint limits converted
// from degrees to radians, the start posture, the reach parameters of §4.3–4.6), validated, and
// then shared read-only by every learner (the Model half of Pinocchio's Model/Data split; the
// per-posture results live in ArmFrames / HandPose, see kinematics.hpp).
//
// Hand coordinates. Points fixed to the hand are stored in the hand frame H of kinematics.hpp,
// whose axes are x = d (distal), y = r (radial, thumb side), z = −p (dorsal, the back of the
// hand). H is right-handed; the palm normal p is −z_H. MODEL.md writes hand points as (r, d);
// they are stored here as the H vector (d, r, 0).
#pragma once

#include <array>

#include "ilgm/core/config.hpp"
#include "ilgm/sim/types.hpp"

namespace ilgm::sim {

/// Inverse-kinematics update rule (MODEL.md §7, key ik_method).
enum class IkMethod : int { kJacobianTranspose = 0, kDampedLeastSquares = 1 };

/// One long finger (index, middle, ring, little): knuckle and the two phalanx capsules.
struct FingerGeometry {
  Vec3 p_knuckle_H = Vec3::Zero();  ///< MCP joint centre in H (d, r, 0), mu
  double proximal_mu = 0.0;         ///< knuckle → middle joint (PIP)
  double distal_mu = 0.0;  ///< middle joint → fingertip (PIP and DIP coupled, one segment)
};

/// The thumb: CMC joint and its three segments (metacarpal, proximal, distal).
struct ThumbGeometry {
  Vec3 p_base_H = Vec3::Zero();               ///< CMC joint centre in H (d, r, 0), mu
  std::array<double, 3> lengths_mu{0, 0, 0};  ///< metacarpal, proximal, distal
};

/// Reach parameters of MODEL.md §4.3–4.6 (keys of the "reach" group), in simulation units.
struct ReachParameters {
  IkMethod method = IkMethod::kJacobianTranspose;
  double gain_rad_per_mu2 = 5e-7;  ///< Jacobian-transpose gain η (ik_gain)
  double max_step_rad = 0.1;       ///< per-joint step clamp (ik_max_step)
  double tolerance_mu = 3.0;       ///< success distance (ik_tolerance)
  int reach1_max_iter = 250;       ///< IK iterations of reach 1 (to the via point)
  int reach2_max_iter = 80;        ///< IK iterations of reach 2 (the approach)
  double dls_damping_mu = 50.0;    ///< damped-least-squares λ (ik_dls_damping)
  int backoff_steps = 8;           ///< blended steps of the back-off to the last free posture
};

/// Immutable arm/hand geometry, joint limits, start posture and reach parameters.
class ArmHandModel {
 public:
  /// Builds and validates the model from `config` (MODEL.md §2). Throws InputError naming the
  /// offending key for impossible input: a non-positive length, a lower limit above its upper
  /// limit, a start posture outside the limits, a degenerate palm (wrist, index and little
  /// knuckles collinear), an index knuckle not on the radial side of the little knuckle, a
  /// knuckle not distal of the wrist, a non-positive Jacobian-transpose gain or DLS damping.
  explicit ArmHandModel(const Config& config);

  double upper_arm_mu() const { return upper_arm_mu_; }  ///< shoulder → elbow
  double forearm_mu() const { return forearm_mu_; }      ///< elbow → wrist

  /// Geometry of a long finger; `finger` must not be Finger::kThumb.
  const FingerGeometry& finger(Finger finger) const;
  const ThumbGeometry& thumb() const { return thumb_; }
  double phalanx_radius_mu() const { return phalanx_radius_mu_; }  ///< capsule radius
  double palm_thickness_mu() const { return palm_thickness_mu_; }  ///< palm slab thickness

  /// Joint limits in radians, in JointVector order (types.hpp). lower <= upper element-wise.
  const JointVector& lower_limits_rad() const { return lower_rad_; }
  const JointVector& upper_limits_rad() const { return upper_rad_; }
  /// Clamps every joint of `q` into [lower, upper].
  void clamp_to_limits(JointVector& q) const;
  /// Clamps joint `joint` of `q` into its limits.
  void clamp_joint(JointVector& q, Joint joint) const;
  /// True when every joint of `q` lies within its limits (inclusive).
  bool within_limits(const JointVector& q) const;

  /// Start posture of every approach (keys start_arm_deg, start_wrist_deg; MODEL.md §2): fingers
  /// open, i.e. at 0 clamped into their limits. Radians.
  const JointVector& start_posture() const { return start_; }

  const ReachParameters& reach() const { return reach_; }

 private:
  double upper_arm_mu_ = 0.0;
  double forearm_mu_ = 0.0;
  std::array<FingerGeometry, 4> fingers_{};  ///< index, middle, ring, little
  ThumbGeometry thumb_{};
  double phalanx_radius_mu_ = 0.0;
  double palm_thickness_mu_ = 0.0;
  JointVector lower_rad_ = JointVector::Zero();
  JointVector upper_rad_ = JointVector::Zero();
  JointVector start_ = JointVector::Zero();
  ReachParameters reach_{};
};

}  // namespace ilgm::sim
