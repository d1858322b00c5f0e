#include "ilgm/sim/arm_hand_model.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "ilgm/core/error.hpp"
#include "ilgm/core/units.hpp"

namespace ilgm::sim {
namespace {


[[noreturn]] void fail(const char* key, const std::string& message) {
  throw InputError(SourceLocation{"", 0, key}, message);
}

double positive_length(double value, const char* key) {
  if (!std::isfinite(value) || value <= 0.0) {
    fail(key, "must be a positive length in mu (got " + std::to_string(value) + ")");
  }
  return value;
}

void set_limits(JointVector& lower, JointVector& upper, Joint joint,
                const std::array<double, 2>& limits_deg, const char* key) {
  if (!std::isfinite(limits_deg[0]) || !std::isfinite(limits_deg[1]))
    fail(key, "limits must be finite");
  if (limits_deg[0] > limits_deg[1]) fail(key, "lower limit above upper limit");
  lower[joint] = limits_deg[0] * kRadPerDeg;
  upper[joint] = limits_deg[1] * kRadPerDeg;
}

Vec3 hand_point_from_rd(const std::array<double, 2>& rd) { return Vec3(rd[1], rd[0], 0.0); }

}  // namespace

ArmHandModel::ArmHandModel(const Config& c) {
  upper_arm_mu_ = positive_length(c.upper_arm_length, "upper_arm_length");
  forearm_mu_ = positive_length(c.forearm_length, "forearm_length");

  struct FingerKeys {
    const std::array<double, 2>* knuckle;
    const char* knuckle_key;
    const std::array<double, 2>* phalanges;
    const char* phalanges_key;
  };
  const std::array<FingerKeys, 4> finger_keys{{
      {&c.knuckle_index_rd, "knuckle_index_rd", &c.phalanges_index, "phalanges_index"},
      {&c.knuckle_middle_rd, "knuckle_middle_rd", &c.phalanges_middle, "phalanges_middle"},
      {&c.knuckle_ring_rd, "knuckle_ring_rd", &c.phalanges_ring, "phalanges_ring"},
      {&c.knuckle_little_rd, "knuckle_little_rd", &c.phalanges_little, "phalanges_little"},
  }};
  for (std::size_t i = 0; i < finger_keys.size(); ++i) {
    const FingerKeys& k = finger_keys[i];
    if (!std::isfinite((*k.knuckle)[0]) || !std::isfinite((*k.knuckle)[1]))
      fail(k.knuckle_key, "must be finite");
    if ((*k.knuckle)[1] <= 0.0) {
      fail(k.knuckle_key, "the knuckle must lie distal of the wrist (d > 0, got " +
                              std::to_string((*k.knuckle)[1]) + ")");
    }
    fingers_[i].p_knuckle_H = hand_point_from_rd(*k.knuckle);
    fingers_[i].proximal_mu = positive_length((*k.phalanges)[0], k.phalanges_key);
    fingers_[i].distal_mu = positive_length((*k.phalanges)[1], k.phalanges_key);
  }
  // The palm is the triangle wrist – index knuckle – little knuckle (MODEL.md §2); it must have
  // an area, and the index must be on the radial (thumb) side of a right hand.
  const Vec3& index = fingers_[0].p_knuckle_H;
  const Vec3& little = fingers_[3].p_knuckle_H;
  if (index.y() <= little.y()) {
    fail("knuckle_index_rd", "the index knuckle must lie radial of the little knuckle (r greater)");
  }
  const double palm_area2 = std::abs(index.x() * little.y() - index.y() * little.x());
  if (palm_area2 < 1e-6 * index.squaredNorm() + 1e-12) {
    fail("knuckle_little_rd",
         "wrist, index knuckle and little knuckle are collinear: the palm has no area");
  }

  if (!std::isfinite(c.thumb_base_rd[0]) || !std::isfinite(c.thumb_base_rd[1]))
    fail("thumb_base_rd", "must be finite");
  thumb_.p_base_H = hand_point_from_rd(c.thumb_base_rd);
  for (int i = 0; i < 3; ++i)
    thumb_.lengths_mu[i] = positive_length(c.phalanges_thumb[i], "phalanges_thumb");
  phalanx_radius_mu_ = positive_length(c.phalanx_radius, "phalanx_radius");
  palm_thickness_mu_ = positive_length(c.palm_thickness, "palm_thickness");

  set_limits(lower_rad_, upper_rad_, kShoulderFlex, c.shoulder_flex_limits_deg,
             "shoulder_flex_limits_deg");
  set_limits(lower_rad_, upper_rad_, kShoulderAbd, c.shoulder_abd_limits_deg,
             "shoulder_abd_limits_deg");
  set_limits(lower_rad_, upper_rad_, kShoulderRot, c.shoulder_rot_limits_deg,
             "shoulder_rot_limits_deg");
  set_limits(lower_rad_, upper_rad_, kElbow, c.elbow_limits_deg, "elbow_limits_deg");
  set_limits(lower_rad_, upper_rad_, kWristPitch, c.wrist_pitch_limits_deg,
             "wrist_pitch_limits_deg");
  set_limits(lower_rad_, upper_rad_, kWristHeading, c.wrist_heading_limits_deg,
             "wrist_heading_limits_deg");
  set_limits(lower_rad_, upper_rad_, kWristBank, c.wrist_bank_limits_deg, "wrist_bank_limits_deg");
  set_limits(lower_rad_, upper_rad_, kThumbCmcFlex, c.thumb_cmc_flex_limits_deg,
             "thumb_cmc_flex_limits_deg");
  set_limits(lower_rad_, upper_rad_, kThumbCmcAbd, c.thumb_cmc_abd_limits_deg,
             "thumb_cmc_abd_limits_deg");
  set_limits(lower_rad_, upper_rad_, kThumbMcp, c.thumb_mcp_limits_deg, "thumb_mcp_limits_deg");
  for (Joint j : {kIndexMcp, kIndexDistal, kMiddleMcp, kMiddleDistal, kRingMcp, kRingDistal,
                  kLittleMcp, kLittleDistal}) {
    set_limits(lower_rad_, upper_rad_, j, c.finger_limits_deg, "finger_limits_deg");
  }

  // Start posture: arm and wrist as configured (must be within limits), fingers open.
  start_.setZero();
  for (int i = 0; i < 4; ++i) start_[kShoulderFlex + i] = c.start_arm_deg[i] * kRadPerDeg;
  for (int i = 0; i < 3; ++i) start_[kWristPitch + i] = c.start_wrist_deg[i] * kRadPerDeg;
  for (int j = 0; j < kWristPitch; ++j) {
    if (!(start_[j] >= lower_rad_[j] && start_[j] <= upper_rad_[j])) {
      fail("start_arm_deg",
           "joint " + std::to_string(j) + " of the start posture is outside its limits");
    }
  }
  for (int j = kWristPitch; j <= kWristBank; ++j) {
    if (!(start_[j] >= lower_rad_[j] && start_[j] <= upper_rad_[j])) {
      fail("start_wrist_deg", "joint " + std::to_string(j - kWristPitch) +
                                  " of the start wrist posture is outside its limits");
    }
  }
  for (int j = kThumbCmcFlex; j < kNumJoints; ++j)
    start_[j] = std::clamp(0.0, lower_rad_[j], upper_rad_[j]);

  // Reach parameters.
  if (c.ik_method == "jacobian_transpose") {
    reach_.method = IkMethod::kJacobianTranspose;
  } else if (c.ik_method == "dls") {
    reach_.method = IkMethod::kDampedLeastSquares;
  } else {
    fail("ik_method", "unknown method '" + c.ik_method + "' (jacobian_transpose or dls)");
  }
  if (reach_.method == IkMethod::kJacobianTranspose && !(c.ik_gain > 0.0)) {
    fail("ik_gain",
         "must be positive for ik_method = jacobian_transpose (the arm would never move)");
  }
  if (reach_.method == IkMethod::kDampedLeastSquares && !(c.ik_dls_damping > 0.0)) {
    fail("ik_dls_damping", "must be positive for ik_method = dls (singular postures)");
  }
  if (!(c.ik_max_step > 0.0)) fail("ik_max_step", "must be positive");
  if (!(c.ik_tolerance > 0.0)) fail("ik_tolerance", "must be positive");
  if (c.reach1_max_iter < 1) fail("reach1_max_iter", "must be at least 1");
  if (c.reach2_max_iter < 1) fail("reach2_max_iter", "must be at least 1");
  if (c.backoff_steps < 1) fail("backoff_steps", "must be at least 1");
  reach_.gain_rad_per_mu2 = c.ik_gain;
  reach_.max_step_rad = c.ik_max_step;
  reach_.tolerance_mu = c.ik_tolerance;
  reach_.reach1_max_iter = static_cast<int>(c.reach1_max_iter);
  reach_.reach2_max_iter = static_cast<int>(c.reach2_max_iter);
  reach_.dls_damping_mu = c.ik_dls_damping;
  reach_.backoff_steps = static_cast<int>(c.backoff_steps);
}

const FingerGeometry& ArmHandModel::finger(Finger finger) const {
  ILGM_DEMAND(finger != Finger::kThumb, "the thumb has its own geometry: use thumb()");
  return fingers_[static_cast<std::size_t>(static_cast<int>(finger) - 1)];
}

void ArmHandModel::clamp_to_limits(JointVector& q) const {
  q = q.cwiseMax(lower_rad_).cwiseMin(upper_rad_);
}

void ArmHandModel::clamp_joint(JointVector& q, Joint joint) const {
  q[joint] = std::clamp(q[joint], lower_rad_[joint], upper_rad_[joint]);
}

bool ArmHandModel::within_limits(const JointVector& q) const {
  return (q.array() >= lower_rad_.array()).all() && (q.array() <= upper_rad_.array()).all();
}

}  // namespace ilgm::sim
