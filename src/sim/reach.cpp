#include "ilgm/sim/reach.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

#include "ilgm/core/error.hpp"

namespace ilgm::sim {

ArmJoints ik_update_rad(const ReachParameters& params, const ArmJacobian& J, const Vec3& e_W) {
  ArmJoints delta;
  if (params.method == IkMethod::kJacobianTranspose) {
    delta = params.gain_rad_per_mu2 * (J.transpose() * e_W);
  } else {
    const double lambda2 = params.dls_damping_mu * params.dls_damping_mu;
    const Mat3 A = J * J.transpose() + lambda2 * Mat3::Identity();  // SPD for λ > 0
    delta = J.transpose() * A.llt().solve(e_W);
  }
  const double m = params.max_step_rad;
  return delta.cwiseMax(-m).cwiseMin(m);
}

ReachStepper::ReachStepper(const ArmHandModel& model, const ReachGoal& goal, int max_iterations)
    : model_(&model),
      goal_(goal),
      max_iterations_(max_iterations),
      needs_hand_frame_(goal.point != HandPoint::kWrist || goal.auto_orient) {
  ILGM_DEMAND(max_iterations >= 0, "negative IK budget");
}

bool ReachStepper::frames_match(const JointVector& q) const {
  if (!frames_valid_) return false;
  if (q.head<kNumArmJoints>() != frames_q_.head<kNumArmJoints>()) return false;
  return !needs_hand_frame_ || q.segment<3>(kWristPitch) == frames_q_.segment<3>(kWristPitch);
}

void ReachStepper::refresh_frames(const JointVector& q) {
  compute_arm_chain(*model_, q, frames_);
  if (needs_hand_frame_) compute_hand_frame(q, frames_);
  frames_q_ = q.head<kNumArmJoints + 3>();
  frames_valid_ = true;
}

ReachStep ReachStepper::step(JointVector& q) {
  ReachStep out;
  if (!frames_match(q)) refresh_frames(q);
  const Vec3 p_W = hand_point_W(*model_, frames_, q, goal_.point);
  const Vec3 e_W = goal_.p_target_W - p_W;
  out.residual_mu = e_W.norm();
  if (out.residual_mu <= model_->reach().tolerance_mu) {
    out.status = ReachStatus::kConverged;
    return out;
  }
  if (iterations_ >= max_iterations_) {
    out.status = ReachStatus::kBudgetExhausted;
    return out;
  }
  const JointVector& lo = model_->lower_limits_rad();
  const JointVector& hi = model_->upper_limits_rad();
  ArmJacobian J = arm_point_jacobian_W(frames_, p_W);
  ArmJoints delta = ik_update_rad(model_->reach(), J, e_W);
  if (model_->reach().method == IkMethod::kDampedLeastSquares) {
    // A joint resting at a limit and asked to go beyond it would absorb part of the DLS step
    // and stall the others: take it out (zero its column) and solve again, once. (Jacobian
    // transpose treats every joint separately, so it needs no such pass.)
    bool blocked = false;
    for (int j = 0; j < kNumArmJoints; ++j) {
      if ((q[j] <= lo[j] && delta[j] < 0.0) || (q[j] >= hi[j] && delta[j] > 0.0)) {
        J.col(j).setZero();
        blocked = true;
      }
    }
    if (blocked) delta = ik_update_rad(model_->reach(), J, e_W);
  }
  for (int j = 0; j < kNumArmJoints; ++j) q[j] = std::clamp(q[j] + delta[j], lo[j], hi[j]);
  // The orientation uses the same (pre-update) frames as the arm step.
  if (goal_.auto_orient) out.pitch_change_rad = orient_hand(*model_, frames_, goal_.p_object_W, q);
  ++iterations_;
  // Frames of the new posture: for the caller's contact check now, and for the next step.
  refresh_frames(q);
  out.status = ReachStatus::kMoved;
  return out;
}

double ReachStepper::residual_mu(const JointVector& q) const {
  ArmFrames f;
  compute_arm_chain(*model_, q, f);
  if (needs_hand_frame_) compute_hand_frame(q, f);
  return (goal_.p_target_W - hand_point_W(*model_, f, q, goal_.point)).norm();
}

ReachResult solve_reach(const ArmHandModel& model, const ReachGoal& goal, int max_iterations,
                        JointVector& q) {
  ReachStepper stepper(model, goal, max_iterations);
  ReachStep s;
  do {
    s = stepper.step(q);
  } while (s.status == ReachStatus::kMoved);
  ReachResult result;
  result.converged = s.status == ReachStatus::kConverged;
  result.residual_mu = s.residual_mu;  // the last step() saw the final posture and left it
  result.iterations = stepper.iterations();
  return result;
}

ReachResult reach_wrist_to(const ArmHandModel& model, const Vec3& p_via_W, JointVector& q) {
  ReachGoal goal;
  goal.point = HandPoint::kWrist;
  goal.p_target_W = p_via_W;
  return solve_reach(model, goal, model.reach().reach1_max_iter, q);
}

double auto_orientation_angle_rad(const Vec3& n_palmar_W, const Vec3& u_pitch_axis_W,
                                  const Vec3& p_index_knuckle_W, const Vec3& p_object_W) {
  const Vec3 d = p_object_W - p_index_knuckle_W;
  const Vec3 d_prj = d - d.dot(u_pitch_axis_W) * u_pitch_axis_W;
  const double d_norm = d.norm();
  if (d_norm == 0.0 || d_prj.norm() <= 1e-12 * d_norm) return 0.0;
  // Signed angle from n to d_prj, both ⟂ the axis: atan2((n × d_prj)·axis, n·d_prj).
  return std::atan2(n_palmar_W.cross(d_prj).dot(u_pitch_axis_W), n_palmar_W.dot(d_prj));
}

double orient_hand(const ArmHandModel& model, const ArmFrames& frames, const Vec3& p_object_W,
                   JointVector& q) {
  const Vec3 p_index_knuckle_W =
      frames.p_wrist_W + frames.R_WH * model.finger(Finger::kIndex).p_knuckle_H;
  const double phi = auto_orientation_angle_rad(-frames.R_WH.col(2), frames.R_WH.col(1),
                                                p_index_knuckle_W, p_object_W);
  const double before = q[kWristPitch];
  q[kWristPitch] = std::clamp(before + phi, model.lower_limits_rad()[kWristPitch],
                              model.upper_limits_rad()[kWristPitch]);
  return q[kWristPitch] - before;
}

Vec3 spherical_direction_u(double azimuth_rad, double elevation_rad) {
  const double cb = std::cos(elevation_rad);
  return Vec3(cb * std::cos(azimuth_rad), -cb * std::sin(azimuth_rad), std::sin(elevation_rad));
}

Vec3 spherical_point_W(double azimuth_rad, double elevation_rad, double radius_mu) {
  return radius_mu * spherical_direction_u(azimuth_rad, elevation_rad);
}

Vec3 via_offset_direction_w(double azimuth_rad, double elevation_rad) {
  const double cb = std::cos(elevation_rad);
  return Vec3(-cb * std::cos(azimuth_rad), -cb * std::sin(azimuth_rad), std::sin(elevation_rad));
}

Vec3 via_point_W(const Vec3& p_object_W, double azimuth_rad, double elevation_rad,
                 double radius_mu) {
  return p_object_W + radius_mu * via_offset_direction_w(azimuth_rad, elevation_rad);
}

JointVector blend_postures(const JointVector& from, const JointVector& to, double s) {
  return from + s * (to - from);
}

}  // namespace ilgm::sim
