// ilgm/sim/types.hpp — shared vocabulary of the simulated arm, hand and attempt outcome.
//
// Frames (MODEL.md §1): world frame W, right-handed, origin at the shoulder, x forward (away from
// the body), y left, z up. Lengths in model units (mu), angles in radians. Names follow Drake's
// habit: p_X_W is point X expressed in W, n_ a unit normal, u_ a unit direction.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <string>

namespace ilgm::sim {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

/// Degrees of freedom of the arm and hand (MODEL.md §2), in the order of JointVector.
enum Joint : int {
  kShoulderFlex = 0,  ///< flexion/extension
  kShoulderAbd,       ///< abduction/adduction
  kShoulderRot,       ///< humeral rotation
  kElbow,             ///< elbow flexion (0 = straight arm)
  kWristPitch,        ///< extension/flexion
  kWristHeading,      ///< radial/ulnar deviation
  kWristBank,         ///< pronation/supination
  kThumbCmcFlex,
  kThumbCmcAbd,
  kThumbMcp,          ///< IP coupled to MCP
  kIndexMcp,
  kIndexDistal,       ///< PIP and DIP coupled
  kMiddleMcp,
  kMiddleDistal,
  kRingMcp,
  kRingDistal,
  kLittleMcp,
  kLittleDistal,
  kNumJoints
};
inline constexpr int kNumArmJoints = 4;  ///< joints 0..3 move the wrist; IK acts on these

using JointVector = Eigen::Matrix<double, kNumJoints, 1>;
using ArmJoints = Eigen::Matrix<double, kNumArmJoints, 1>;

enum class Finger : int { kThumb = 0, kIndex, kMiddle, kRing, kLittle };

/// Phalanges (contact capsules), proximal to distal within each finger.
enum Segment : int {
  kThumbMetacarpal = 0,
  kThumbProximal,
  kThumbDistal,
  kIndexProximal,
  kIndexDistalSeg,
  kMiddleProximal,
  kMiddleDistalSeg,
  kRingProximal,
  kRingDistalSeg,
  kLittleProximal,
  kLittleDistalSeg,
  kNumSegments
};

/// Pose of one phalanx: a capsule from p_start_W to p_end_W, and the segment's own joint.
struct SegmentPose {
  Vec3 p_start_W = Vec3::Zero();
  Vec3 p_end_W = Vec3::Zero();
  Vec3 u_joint_axis_W = Vec3::UnitY();  ///< unit axis; positive rotation = flexion (closing)
  Vec3 p_joint_W = Vec3::Zero();        ///< a point on the joint axis (the joint centre)
};

/// Palm frame and slab (MODEL.md §2: centre = mean of wrist, index and little knuckles).
struct PalmPose {
  Vec3 p_wrist_W = Vec3::Zero();
  Vec3 p_index_knuckle_W = Vec3::Zero();
  Vec3 p_little_knuckle_W = Vec3::Zero();
  Vec3 p_centre_W = Vec3::Zero();
  Vec3 u_distal_W = Vec3::UnitX();   ///< d: continuing the forearm
  Vec3 u_radial_W = Vec3::UnitY();   ///< r: toward the thumb side
  Vec3 n_palmar_W = -Vec3::UnitZ();  ///< p: palm normal, the side the fingers flex toward
};

/// Every contact-relevant piece of the hand in one configuration.
struct HandPose {
  std::array<SegmentPose, kNumSegments> segments;
  PalmPose palm;
};

/// Grasp types of MODEL.md §6.
enum class GraspType : std::int8_t { kNone = -1, kPower = 0, kPrecision = 1, kSide = 2, kOther = 3 };
inline constexpr int kNumGraspTypes = 4;
const char* grasp_type_name(GraspType type);

/// How one attempt ended (MODEL.md §4).
enum class Outcome : std::int8_t {
  kSuccess = 0,           ///< stable grasp, E < costThreshold
  kReach1Failed = 1,      ///< the via point was not reached (approach abandoned)
  kNoContact = 2,         ///< reach 2 reached the object centre or ran out without touching
  kTooFewContacts = 3,    ///< fewer than 2 contacts (palm included)
  kObjectBehindPalm = 4,  ///< object centre behind the palm plane
  kUnstable = 5,          ///< E >= costThreshold
  /// At the via point (wrist set) the hand is already inside the object: a phalanx's axis or the
  /// palm's mid-plane lies inside it. There is no contact-free posture to back off to, so the
  /// attempt fails with rs_neg to all connections (like kNoContact) instead of enclosing.
  kHandInObject = 6,
};
inline constexpr int kNumOutcomes = 7;
const char* outcome_name(Outcome outcome);

}  // namespace ilgm::sim
