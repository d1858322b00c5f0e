#include "ilgm/sim/kinematics.hpp"

#include <cmath>
#include <string>

#include "ilgm/core/error.hpp"

namespace ilgm::sim {
namespace {

// Right-hand rotations about the principal axes, from the cosine and sine of the angle.
Mat3 rot_x(double c, double s) {
  Mat3 r;
  r << 1, 0, 0, 0, c, -s, 0, s, c;
  return r;
}
Mat3 rot_y(double c, double s) {
  Mat3 r;
  r << c, 0, s, 0, 1, 0, -s, 0, c;
  return r;
}
Mat3 rot_z(double c, double s) {
  Mat3 r;
  r << c, -s, 0, s, c, 0, 0, 0, 1;
  return r;
}

struct FingerJoints {
  Finger finger;
  Joint mcp;
  Joint distal;
  Segment proximal_segment;
  Segment distal_segment;
};
constexpr std::array<FingerJoints, 4> kLongFingers{{
    {Finger::kIndex, kIndexMcp, kIndexDistal, kIndexProximal, kIndexDistalSeg},
    {Finger::kMiddle, kMiddleMcp, kMiddleDistal, kMiddleProximal, kMiddleDistalSeg},
    {Finger::kRing, kRingMcp, kRingDistal, kRingProximal, kRingDistalSeg},
    {Finger::kLittle, kLittleMcp, kLittleDistal, kLittleProximal, kLittleDistalSeg},
}};

Vec3 point_in_hand_W(const ArmFrames& f, const Vec3& p_H) { return f.p_wrist_W + f.R_WH * p_H; }

// Direction of a long-finger segment flexed by `angle` about +r: cos·d + sin·p = cos·x_H − sin·z_H.
Vec3 finger_direction_W(const ArmFrames& f, double angle) {
  return std::cos(angle) * f.R_WH.col(0) - std::sin(angle) * f.R_WH.col(2);
}

// Thumb frame T1 = R_WH·Rx(−flex)·Rz(−abd) (see the header's table).
Mat3 thumb_frame_T1(const ArmFrames& f, const JointVector& q) {
  const double flex = q[kThumbCmcFlex];
  const double abd = q[kThumbCmcAbd];
  return f.R_WH * rot_x(std::cos(flex), -std::sin(flex)) * rot_z(std::cos(abd), -std::sin(abd));
}

// Direction y of T1·Rz(−a) from c = cos(a), s = sin(a): c·y_T1 + s·x_T1 (the MCP and IP turn
// about −z_T1, curling the thumb toward x_T1: toward the fingers, so that it opposes them).
Vec3 thumb_direction_W(const Mat3& T1, double c, double s) { return c * T1.col(1) + s * T1.col(0); }

struct ThumbPoints {
  Vec3 base, mcp, ip, tip;
  Mat3 T1;
};
ThumbPoints thumb_points(const ArmHandModel& model, const ArmFrames& f, const JointVector& q) {
  const ThumbGeometry& g = model.thumb();
  ThumbPoints t;
  t.T1 = thumb_frame_T1(f, q);
  const double c = std::cos(q[kThumbMcp]), s = std::sin(q[kThumbMcp]);
  t.base = point_in_hand_W(f, g.p_base_H);
  t.mcp = t.base + g.lengths_mu[0] * t.T1.col(1);
  t.ip = t.mcp + g.lengths_mu[1] * thumb_direction_W(t.T1, c, s);
  // IP = MCP: the distal segment is turned by 2·mcp (double-angle formulas).
  t.tip = t.ip + g.lengths_mu[2] * thumb_direction_W(t.T1, c * c - s * s, 2.0 * s * c);
  return t;
}

}  // namespace

Vec3 hand_fixed_point_W(const ArmFrames& f, const Vec3& p_H) { return point_in_hand_W(f, p_H); }

HandPoint parse_hand_point(std::string_view s) {
  static constexpr std::array<HandPoint, 9> kPoints{
      HandPoint::kIndex0,  HandPoint::kIndex1,  HandPoint::kIndex2,
      HandPoint::kMiddle0, HandPoint::kMiddle1, HandPoint::kMiddle2,
      HandPoint::kThumb0,  HandPoint::kThumb1,  HandPoint::kThumb2};
  for (HandPoint p : kPoints) {
    if (s == hand_point_name(p)) return p;
  }
  throw InputError(SourceLocation{"", 0, "Reach2Target"},
                   "unknown reach target '" + std::string(s) +
                       "' (INDEX, MIDDLE or THUMB followed by 0, 1 or 2)");
}

const char* hand_point_name(HandPoint point) {
  switch (point) {
    case HandPoint::kWrist:
      return "WRIST";
    case HandPoint::kIndex0:
      return "INDEX0";
    case HandPoint::kIndex1:
      return "INDEX1";
    case HandPoint::kIndex2:
      return "INDEX2";
    case HandPoint::kMiddle0:
      return "MIDDLE0";
    case HandPoint::kMiddle1:
      return "MIDDLE1";
    case HandPoint::kMiddle2:
      return "MIDDLE2";
    case HandPoint::kThumb0:
      return "THUMB0";
    case HandPoint::kThumb1:
      return "THUMB1";
    case HandPoint::kThumb2:
      return "THUMB2";
  }
  return "?";
}

void compute_arm_chain(const ArmHandModel& model, const JointVector& q, ArmFrames& f) {
  const double flex = q[kShoulderFlex];
  const double abd = q[kShoulderAbd];
  const double rot = q[kShoulderRot];
  const double elbow = q[kElbow];
  const Mat3 R_flex = rot_y(std::cos(flex), -std::sin(flex));
  const Mat3 R_flex_abd = R_flex * rot_x(std::cos(abd), -std::sin(abd));
  f.R_WU = R_flex_abd * rot_z(std::cos(rot), std::sin(rot));
  // Ry(π/2 − elbow): cos = sin(elbow), sin = cos(elbow).
  f.R_WF = f.R_WU * rot_y(std::sin(elbow), std::cos(elbow));
  f.p_elbow_W = -model.upper_arm_mu() * f.R_WU.col(2);
  f.p_wrist_W = f.p_elbow_W + model.forearm_mu() * f.R_WF.col(0);
  f.u_arm_axis_W[0] = -Vec3::UnitY();
  f.u_arm_axis_W[1] = -R_flex.col(0);
  f.u_arm_axis_W[2] = f.R_WU.col(2);  // Rz keeps z: equal to R_flex_abd.col(2)
  f.u_arm_axis_W[3] = -f.R_WU.col(1);
}

void compute_hand_frame(const JointVector& q, ArmFrames& f) {
  const double bank = q[kWristBank];
  const double heading = q[kWristHeading];
  const double pitch = q[kWristPitch];
  f.R_WH = f.R_WF * rot_x(std::cos(bank), -std::sin(bank)) *
           rot_z(std::cos(heading), -std::sin(heading)) * rot_y(std::cos(pitch), std::sin(pitch));
}

void compute_arm_frames(const ArmHandModel& model, const JointVector& q, ArmFrames& frames) {
  compute_arm_chain(model, q, frames);
  compute_hand_frame(q, frames);
}

ArmFrames arm_frames(const ArmHandModel& model, const JointVector& q) {
  ArmFrames f;
  compute_arm_frames(model, q, f);
  return f;
}

Vec3 hand_point_W(const ArmHandModel& model, const ArmFrames& f, const JointVector& q,
                  HandPoint point) {
  auto long_finger = [&](Finger finger, Joint mcp, Joint distal, int level) -> Vec3 {
    const FingerGeometry& g = model.finger(finger);
    Vec3 p = point_in_hand_W(f, g.p_knuckle_H);
    if (level >= 1) p += g.proximal_mu * finger_direction_W(f, q[mcp]);
    if (level >= 2) p += g.distal_mu * finger_direction_W(f, q[mcp] + q[distal]);
    return p;
  };
  auto thumb = [&](int level) -> Vec3 {
    const ThumbPoints t = thumb_points(model, f, q);
    return level == 0 ? t.mcp : level == 1 ? t.ip : t.tip;
  };
  switch (point) {
    case HandPoint::kWrist:
      return f.p_wrist_W;
    case HandPoint::kIndex0:
      return long_finger(Finger::kIndex, kIndexMcp, kIndexDistal, 0);
    case HandPoint::kIndex1:
      return long_finger(Finger::kIndex, kIndexMcp, kIndexDistal, 1);
    case HandPoint::kIndex2:
      return long_finger(Finger::kIndex, kIndexMcp, kIndexDistal, 2);
    case HandPoint::kMiddle0:
      return long_finger(Finger::kMiddle, kMiddleMcp, kMiddleDistal, 0);
    case HandPoint::kMiddle1:
      return long_finger(Finger::kMiddle, kMiddleMcp, kMiddleDistal, 1);
    case HandPoint::kMiddle2:
      return long_finger(Finger::kMiddle, kMiddleMcp, kMiddleDistal, 2);
    case HandPoint::kThumb0:
      return thumb(0);
    case HandPoint::kThumb1:
      return thumb(1);
    case HandPoint::kThumb2:
      return thumb(2);
  }
  ILGM_DEMAND(false, "unknown hand point");
  return f.p_wrist_W;
}

ArmJacobian arm_point_jacobian_W(const ArmFrames& f, const Vec3& p_W) {
  ArmJacobian J;
  J.col(0) = f.u_arm_axis_W[0].cross(p_W);
  J.col(1) = f.u_arm_axis_W[1].cross(p_W);
  J.col(2) = f.u_arm_axis_W[2].cross(p_W);
  J.col(3) = f.u_arm_axis_W[3].cross(p_W - f.p_elbow_W);
  return J;
}

PalmPose palm_pose(const ArmHandModel& model, const ArmFrames& f) {
  PalmPose palm;
  palm.p_wrist_W = f.p_wrist_W;
  palm.p_index_knuckle_W = point_in_hand_W(f, model.finger(Finger::kIndex).p_knuckle_H);
  palm.p_little_knuckle_W = point_in_hand_W(f, model.finger(Finger::kLittle).p_knuckle_H);
  palm.p_centre_W = (palm.p_wrist_W + palm.p_index_knuckle_W + palm.p_little_knuckle_W) / 3.0;
  palm.u_distal_W = f.R_WH.col(0);
  palm.u_radial_W = f.R_WH.col(1);
  palm.n_palmar_W = -f.R_WH.col(2);
  return palm;
}

void compute_hand_pose(const ArmHandModel& model, const ArmFrames& f, const JointVector& q,
                       HandPose& pose) {
  const Vec3 u_flex_W = f.R_WH.col(1);  // every long-finger joint flexes about +r
  for (const FingerJoints& fj : kLongFingers) {
    const FingerGeometry& g = model.finger(fj.finger);
    const Vec3 knuckle = point_in_hand_W(f, g.p_knuckle_H);
    const Vec3 middle = knuckle + g.proximal_mu * finger_direction_W(f, q[fj.mcp]);
    const Vec3 tip = middle + g.distal_mu * finger_direction_W(f, q[fj.mcp] + q[fj.distal]);
    pose.segments[fj.proximal_segment] = SegmentPose{knuckle, middle, u_flex_W, knuckle};
    pose.segments[fj.distal_segment] = SegmentPose{middle, tip, u_flex_W, middle};
  }
  const ThumbPoints t = thumb_points(model, f, q);
  const Vec3 u_cmc_flex_W = -f.R_WH.col(0);
  const Vec3 u_mcp_W = -t.T1.col(2);
  pose.segments[kThumbMetacarpal] = SegmentPose{t.base, t.mcp, u_cmc_flex_W, t.base};
  pose.segments[kThumbProximal] = SegmentPose{t.mcp, t.ip, u_mcp_W, t.mcp};
  pose.segments[kThumbDistal] = SegmentPose{t.ip, t.tip, u_mcp_W, t.ip};
  pose.palm = palm_pose(model, f);
}

HandPose hand_pose(const ArmHandModel& model, const JointVector& q) {
  const ArmFrames f = arm_frames(model, q);
  HandPose pose;
  compute_hand_pose(model, f, q, pose);
  return pose;
}

}  // namespace ilgm::sim
