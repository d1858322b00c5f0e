// ilgm/sim/reach.hpp — reaching: inverse kinematics on the 4 arm joints, the via point, and
// the automatic hand orientation (MODEL.md §4 steps 3–6; paper Appendix 2).
//
// IK moves the arm joints (shoulder flex, abd, rot, elbow) so that a hand point (the wrist in
// reach 1, the Reach2Target point in reach 2) goes to a target; hand joints are carried along
// rigidly. One IK iteration computes the error e = p_target − p (mu) and the arm Jacobian J
// (3 × 4, mu/rad, kinematics.hpp) at the current posture and updates
//   Jacobian transpose (the paper's rule, default):  Δθ = η · Jᵀ e,            η = ik_gain
//   damped least squares (ik_method = "dls"):         Δθ = Jᵀ (J Jᵀ + λ² I)⁻¹ e, λ = ik_dls_damping
// then clamps every component of Δθ to ±ik_max_step and the new angles to the joint limits,
// so no iteration ever leaves the limits. Success: ‖e‖ ≤ ik_tolerance.
//
// Reach 2 is a process of single steps (ReachStepper), so the caller can check hand–object
// contact after every step, keep the last contact-free posture, back off to it in blended
// steps (blend_postures) and pre-close the fingers between steps. A typical approach:
//
//   ReachStepper approach(model, goal, model.reach().reach2_max_iter);
//   JointVector q_free = q;
//   for (;;) {
//     preshape_fingers(q);                          // caller: finger joints, optional
//     const ReachStep s = approach.step(q);         // arm joints (and pitch) move
//     if (s.status != ReachStatus::kMoved) break;   // converged without touching / budget
//     compute_hand_pose(model, approach.frames(), q, pose);   // no second FK pass
//     if (touches(pose)) { back_off(q, q_free); break; }
//     q_free = q;
//   }
#pragma once

#include "ilgm/sim/arm_hand_model.hpp"
#include "ilgm/sim/kinematics.hpp"
#include "ilgm/sim/types.hpp"

namespace ilgm::sim {

/// Where to drive which hand point, and whether the hand orients itself on the way.
struct ReachGoal {
  HandPoint point = HandPoint::kWrist;  ///< end effector
  Vec3 p_target_W = Vec3::Zero();       ///< mu
  /// Automatic hand orientation (Appendix 2, SE1a): each step also turns the wrist pitch by φ
  /// toward p_object_W (see orient_hand()).
  bool auto_orient = false;
  Vec3 p_object_W = Vec3::Zero();  ///< object centre o, used when auto_orient
};

enum class ReachStatus : std::int8_t {
  kMoved = 0,            ///< one IK update was applied to the posture
  kConverged = 1,        ///< already within ik_tolerance: posture unchanged
  kBudgetExhausted = 2,  ///< max_iterations updates done and not within tolerance: unchanged
};

/// What one ReachStepper::step() did.
struct ReachStep {
  ReachStatus status = ReachStatus::kMoved;
  double residual_mu = 0.0;  ///< ‖p_target − p‖ at the posture step() received (before moving)
  double pitch_change_rad = 0.0;  ///< wrist pitch change of the auto orientation (0 if off)
};

/// Outcome of a whole reach.
struct ReachResult {
  bool converged = false;
  double residual_mu = 0.0;  ///< ‖p_target − p‖ at the final posture
  int iterations = 0;        ///< IK updates applied
};

/// The arm-joint update of one IK iteration for Jacobian J (mu/rad) and error e_W (mu), with
/// the rule of params.method and each component clamped to ±params.max_step_rad. Radians.
ArmJoints ik_update_rad(const ReachParameters& params, const ArmJacobian& J, const Vec3& e_W);

/// A reach as a sequence of single IK steps (see the header comment). Holds a reference to
/// `model`, which must outlive it; cheap to construct (no allocation). Not thread-safe: one
/// stepper per learner.
class ReachStepper {
 public:
  /// `max_iterations` >= 0: the update budget (reach1_max_iter / reach2_max_iter of the model).
  ReachStepper(const ArmHandModel& model, const ReachGoal& goal, int max_iterations);

  /// One IK iteration at posture `q` (rad): computes the residual; when it is within tolerance
  /// returns kConverged, when the budget is used up returns kBudgetExhausted (q unchanged in
  /// both cases); otherwise updates the arm joints of `q` (and, with auto_orient, the wrist
  /// pitch) within their limits and returns kMoved. Other joints of `q` are never changed, so
  /// the caller may set finger joints between steps.
  ReachStep step(JointVector& q);

  /// ‖p_target − p‖ (mu) of the goal's point at posture `q` (one forward-kinematics pass).
  double residual_mu(const JointVector& q) const;

  int iterations() const { return iterations_; }  ///< updates applied so far
  int max_iterations() const { return max_iterations_; }
  const ReachGoal& goal() const { return goal_; }
  /// Frames of the posture the last step() left in `q` (after a kMoved step: the new posture),
  /// so the caller can build the hand pose for its contact check without another FK pass
  /// (compute_hand_pose(model, stepper.frames(), q, pose)). They depend on the arm and wrist
  /// joints only, so they stay valid when the caller changes finger joints; step() recomputes
  /// them itself when the arm or wrist joints of the `q` it receives differ. R_WH is valid only
  /// if has_hand_frame() (the goal is a hand point or auto_orient is on).
  const ArmFrames& frames() const { return frames_; }
  bool has_hand_frame() const { return needs_hand_frame_; }

 private:
  bool frames_match(const JointVector& q) const;
  void refresh_frames(const JointVector& q);

  const ArmHandModel* model_;
  ReachGoal goal_;
  int max_iterations_;
  int iterations_ = 0;
  bool needs_hand_frame_;
  bool frames_valid_ = false;
  Eigen::Matrix<double, kNumArmJoints + 3, 1> frames_q_;  ///< arm and wrist joints of frames_
  ArmFrames frames_;
};

/// Runs a ReachStepper on `q` until it converges or its budget is used up; `q` ends at the
/// final posture (within limits if it started within them).
ReachResult solve_reach(const ArmHandModel& model, const ReachGoal& goal, int max_iterations,
                        JointVector& q);

/// Reach 1 (MODEL.md §4.4): drives the wrist to p_via_W with budget reach1_max_iter.
ReachResult reach_wrist_to(const ArmHandModel& model, const Vec3& p_via_W, JointVector& q);

// ---- automatic hand orientation (paper Appendix 2, MODEL.md §4.5) ----------------------------

/// Signed angle φ (rad) about u_pitch_axis_W (unit) that turns the palm normal n_palmar_W
/// (unit, ⟂ axis) onto the projection of d = p_object_W − p_index_knuckle_W on the plane
/// ⟂ u_pitch_axis_W (the plane of the palm normal and the hand's long axis). In (−π, π].
/// 0 when that projection vanishes (relative to ‖d‖, or d = 0).
double auto_orientation_angle_rad(const Vec3& n_palmar_W, const Vec3& u_pitch_axis_W,
                                  const Vec3& p_index_knuckle_W, const Vec3& p_object_W);

/// Turns the wrist pitch of `q` by φ of auto_orientation_angle_rad() for the posture of
/// `frames` (from compute_arm_frames(q)), clipped to the pitch limits. Positive pitch turns
/// about +r, so pitch += φ reduces the angle. Returns the change applied (rad).
double orient_hand(const ArmHandModel& model, const ArmFrames& frames, const Vec3& p_object_W,
                   JointVector& q);

// ---- via point (MODEL.md §4.3) ---------------------------------------------------------------

/// Direction u(α, β) = (cosβ cosα, −cosβ sinα, sinβ) of MODEL.md §1 (α > 0 right, β > 0 up).
Vec3 spherical_direction_u(double azimuth_rad, double elevation_rad);
/// The point r·u(α, β) (mu), e.g. an object centre given from the shoulder.
Vec3 spherical_point_W(double azimuth_rad, double elevation_rad, double radius_mu);
/// Via-point offset direction w(α, β) = (−cosβ cosα, −cosβ sinα, sinβ): α = β = 0 points from
/// the object back toward the shoulder side (−x), α > 0 to the right (−y), β > 0 up.
Vec3 via_offset_direction_w(double azimuth_rad, double elevation_rad);
/// Via point t1 = o + r·w(α, β) (mu).
Vec3 via_point_W(const Vec3& p_object_W, double azimuth_rad, double elevation_rad,
                 double radius_mu);

// ---- back-off --------------------------------------------------------------------------------

/// (1 − s)·from + s·to, joint-wise (s in [0, 1]): the k-th of n back-off steps from the
/// touching posture to the last free one is blend_postures(touching, free, k / n).
JointVector blend_postures(const JointVector& from, const JointVector& to, double s);

}  // namespace ilgm::sim
