// ilgm/sim/kinematics.hpp — forward kinematics of the arm and hand, hand points and their
// positional Jacobian with respect to the 4 arm joints (MODEL.md §1, §2; paper Appendix 2).
//
// Cost model. compute_arm_chain() computes the shoulder–elbow–wrist chain only (what reach 1
// needs); compute_hand_frame() adds the hand orientation from the 3 wrist joints (what any hand
// point or the palm frame needs); compute_hand_pose() fills every phalanx capsule (only when
// contacts are checked). All results go into caller-owned fixed-size structs: no allocation.
//
// ---- Frames ---------------------------------------------------------------------------------
// World W (MODEL.md §1): origin at the shoulder, x forward, y left, z up. Every link frame is
// right-handed and given by its rotation R_WX (columns = the link's axes in W):
//   U (upper arm)  the humerus points along −z_U (shoulder → elbow).
//   F (forearm)    x_F points along the forearm (elbow → wrist); y_F is the radial side and
//                  z_F the dorsal side of the hand at zero wrist angles.
//   H (hand)       x_H = d (distal), y_H = r (radial, toward the thumb), z_H = −p (dorsal);
//                  the palm normal p = −z_H. PalmPose reports d, r, p explicitly.
// Rx(a), Ry(a), Rz(a) are right-hand rotations by angle a about the local x, y, z axes; a
// rotation "about u by +a" turns vectors counter-clockwise seen from the tip of u.
//
// ---- Joints (angle q[j] in rad, JointVector order of types.hpp) -----------------------------
// The chain, each factor a rotation in the frame produced by the factors before it:
//   R_WU = Ry(−flex) · Rx(−abd) · Rz(rot)             shoulder (centre: the origin)
//   R_WF = R_WU · Ry(π/2 − elbow)                      elbow (centre: p_elbow_W)
//   R_WH = R_WF · Rx(−bank) · Rz(−heading) · Ry(pitch)  wrist (centre: p_wrist_W)
//   long finger: proximal phalanx along Ry(mcp)·x_H, distal segment along Ry(mcp + distal)·x_H
//   thumb: T0 = R_WH · Rx(−cmc_flex), T1 = T0 · Rz(−cmc_abd); metacarpal along y_T1, proximal
//          phalanx along T1·Rz(−mcp)·y, distal along T1·Rz(−2·mcp)·y (IP = MCP)
// so each joint turns right-handedly by +q about the axis below:
//   joint           axis                          + means
//   shoulder flex   −y_W                          arm swings forward and up (90°: horizontal
//                                                 forward, 180°: straight up); − extension
//   shoulder abd    −x after flexion              arm out to the right, away from the body
//   shoulder rot    +z_U (elbow → shoulder)       internal rotation: forearm swings left (+y)
//   elbow           −y_U                          flexion; 0 = straight arm, 90° = start
//   wrist bank      −x_F (forearm axis, backward) pronation past palm-down; −90°: thumb up,
//                                                 palm facing left; −180°: palm up
//   wrist heading   p (after bank, before pitch)  ulnar deviation, d turns toward −r;
//                                                 − radial deviation
//   wrist pitch     +r = y_H                      flexion, d turns toward p; − extension
//   finger MCP      +r = y_H                      flexion toward p (centre: the knuckle)
//   finger distal   +r = y_H                      flexion toward p (centre: the PIP joint)
//   thumb CMC flex  −d = −x_H                     thumb swings out of the palm plane toward p
//   thumb CMC abd   −z_T0                         thumb turns toward the fingers (d)
//   thumb MCP, IP   −z_T1                         curls toward x_T1 (toward d, the fingers:
//                                                 opposition); centres MCP, IP
// Opposition (MODEL.md §2, §6): CMC flexion swings the abducted thumb out of the palm plane to
// the palmar side (90°: pointing along p below the radial palm edge), and MCP/IP then curl its
// pad toward d, where the flexing index and middle pads arrive (they curl toward p, then −d).
// Curling MCP/IP toward −z_T1 instead (−r at 90° CMC: under the palm toward the little finger)
// would keep the thumb pad from ever meeting a finger pad, and no precision or side grip could
// form.
// The thumb's segments point along y of their frame: at zero thumb angles along +r, i.e.
// radially outward in the palm plane (MODEL.md §2). A "+" rotation of every hand joint about
// its documented axis closes the hand, so SegmentPose::u_joint_axis_W × (p − p_joint_W) is the
// direction a point p on the segment moves when that joint flexes (MODEL.md §4.8).
//
// Posture checks (the defaults): all arm angles 0 → the arm hangs straight down with the
// forearm continuing down; shoulder 0, elbow 90°, wrist 0 (the start posture) → elbow at
// (0, 0, −800), wrist at (700, 0, −800), forearm forward, palm down (p = −z_W), thumb side
// r = +y_W, d = +x_W.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>  // cross products
#include <array>
#include <cstdint>
#include <string_view>

#include "ilgm/sim/arm_hand_model.hpp"
#include "ilgm/sim/types.hpp"

namespace ilgm::sim {

/// Positional Jacobian of a point with respect to the 4 arm joints (shoulder flex, abd, rot,
/// elbow): mu per rad.
using ArmJacobian = Eigen::Matrix<double, 3, kNumArmJoints>;

/// Arm chain and hand frame for one posture (the Data half of the model/data split).
struct ArmFrames {
  Mat3 R_WU = Mat3::Identity();   ///< upper-arm frame
  Mat3 R_WF = Mat3::Identity();   ///< forearm frame
  Mat3 R_WH = Mat3::Identity();   ///< hand frame (columns d, r, −p); set by compute_hand_frame()
  Vec3 p_elbow_W = Vec3::Zero();  ///< mu
  Vec3 p_wrist_W = Vec3::Zero();  ///< mu
  /// Unit axes of the 4 arm joints in W (positive rotation as in the table above). The three
  /// shoulder axes pass through the shoulder (the origin), the elbow axis through p_elbow_W.
  std::array<Vec3, kNumArmJoints> u_arm_axis_W{};
};

/// Points on the hand that can be driven by inverse kinematics: the wrist (reach 1) and the
/// Reach2Target points {INDEX, MIDDLE, THUMB} × {0 knuckle (MCP), 1 middle joint, 2 tip}
/// (MODEL.md §2). For the thumb, 0 is its MCP (end of the metacarpal), 1 its IP joint.
enum class HandPoint : std::int8_t {
  kWrist = 0,
  kIndex0,
  kIndex1,
  kIndex2,
  kMiddle0,
  kMiddle1,
  kMiddle2,
  kThumb0,
  kThumb1,
  kThumb2,
};

/// Parses a Reach2Target value ("INDEX0" … "THUMB2"). Throws InputError naming the key
/// Reach2Target for anything else.
HandPoint parse_hand_point(std::string_view reach2_target);
/// "WRIST", "INDEX0", … "THUMB2".
const char* hand_point_name(HandPoint point);

/// Computes the arm chain (R_WU, R_WF, elbow, wrist, arm joint axes) of posture `q` (rad).
/// Reads only the 4 arm joints; leaves frames.R_WH untouched. Any q (no limit check).
void compute_arm_chain(const ArmHandModel& model, const JointVector& q, ArmFrames& frames);
/// Computes frames.R_WH from frames.R_WF and the wrist joints of `q`.
/// Precondition: compute_arm_chain() was called for the same arm joints.
void compute_hand_frame(const JointVector& q, ArmFrames& frames);
/// compute_arm_chain() followed by compute_hand_frame().
void compute_arm_frames(const ArmHandModel& model, const JointVector& q, ArmFrames& frames);
/// Convenience: the frames of `q` returned by value.
ArmFrames arm_frames(const ArmHandModel& model, const JointVector& q);

/// Position (mu, W) of a hand point in posture `q`; depends on the finger joints of that
/// finger (levels 1, 2 and thumb points). Precondition: `frames` from compute_arm_frames(q)
/// (for HandPoint::kWrist compute_arm_chain() suffices).
Vec3 hand_point_W(const ArmHandModel& model, const ArmFrames& frames, const JointVector& q,
                  HandPoint point);

/// Position (mu, W) of a point fixed to the hand, given in hand coordinates p_H = (d, r, −p)
/// (e.g. a point on the palm slab). Precondition: `frames` from compute_arm_frames().
Vec3 hand_fixed_point_W(const ArmFrames& frames, const Vec3& p_H);

/// Geometric positional Jacobian of a point p_W rigidly attached distal of the elbow:
/// column j = u_arm_axis_W[j] × (p_W − centre_j), mu/rad (3 × 4).
ArmJacobian arm_point_jacobian_W(const ArmFrames& frames, const Vec3& p_W);

/// Palm frame (MODEL.md §2): wrist, index and little knuckles, centre = their mean, d/r/p.
/// Precondition: `frames` from compute_arm_frames().
PalmPose palm_pose(const ArmHandModel& model, const ArmFrames& frames);

/// Every phalanx capsule (start, end, own joint axis and centre) and the palm of posture `q`.
/// A segment's own joint: MCP for a long finger's proximal phalanx, PIP for its distal segment;
/// CMC flexion for the thumb metacarpal, MCP for its proximal and IP for its distal phalanx.
/// Each segment starts at its own joint (p_start_W == p_joint_W).
/// Precondition: `frames` from compute_arm_frames(q).
void compute_hand_pose(const ArmHandModel& model, const ArmFrames& frames, const JointVector& q,
                       HandPose& pose);
/// Convenience: arm frames and hand pose of `q`, returned by value.
HandPose hand_pose(const ArmHandModel& model, const JointVector& q);

}  // namespace ilgm::sim
