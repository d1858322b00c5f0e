// Forward kinematics against postures computed by hand from MODEL.md §2, joint-axis identities,
// and the arm Jacobian against central finite differences.
#include "ilgm/sim/kinematics.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "ilgm/core/rng.hpp"

namespace ilgm::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;
// FK is a handful of products of rotation matrices: positions of ~1500 mu are exact to a few
// ulps of 1500 (~1e-12); 1e-9 mu leaves room for any platform's libm.
constexpr double kPosTol = 1e-9;

::testing::AssertionResult vectors_near(const Vec3& actual, const Vec3& expected, double tol) {
  if ((actual - expected).norm() <= tol) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << "actual " << actual.transpose() << ", expected " << expected.transpose()
         << ", distance " << (actual - expected).norm() << " > " << tol;
}
#define EXPECT_VEC_NEAR(actual, expected, tol) \
  EXPECT_TRUE(vectors_near((actual), (expected), (tol)))

class Kinematics : public ::testing::Test {
 protected:
  Config config;
  ArmHandModel model{config};
  JointVector start = model.start_posture();

  ArmFrames frames(const JointVector& q) const { return arm_frames(model, q); }
  Vec3 point(const JointVector& q, HandPoint p) const {
    return hand_point_W(model, frames(q), q, p);
  }
  JointVector random_posture(Rng& rng) const {
    JointVector q;
    for (int j = 0; j < kNumJoints; ++j) {
      q[j] = rng.uniform(model.lower_limits_rad()[j], model.upper_limits_rad()[j]);
    }
    return q;
  }
};

// ---- the start posture (MODEL.md §2) --------------------------------------------------------

TEST_F(Kinematics, StartPostureArmAndPalm) {
  // Upper arm hanging down 800, forearm forward 700: wrist at (700, 0, -800).
  const ArmFrames f = frames(start);
  EXPECT_VEC_NEAR(f.p_elbow_W, Vec3(0, 0, -800), kPosTol);
  EXPECT_VEC_NEAR(f.p_wrist_W, Vec3(700, 0, -800), kPosTol);
  // Palm down, thumb side left (+y, a right hand), fingers forward.
  const PalmPose palm = palm_pose(model, f);
  EXPECT_VEC_NEAR(palm.u_distal_W, Vec3::UnitX(), 1e-15);
  EXPECT_VEC_NEAR(palm.u_radial_W, Vec3::UnitY(), 1e-15);
  EXPECT_VEC_NEAR(palm.n_palmar_W, -Vec3::UnitZ(), 1e-15);
  // Knuckles at wrist + d·x + r·y: index (r, d) = (67, 156), little (-83, 144).
  EXPECT_VEC_NEAR(palm.p_index_knuckle_W, Vec3(856, 67, -800), kPosTol);
  EXPECT_VEC_NEAR(palm.p_little_knuckle_W, Vec3(844, -83, -800), kPosTol);
  // Centre = mean of wrist, index and little knuckles.
  EXPECT_VEC_NEAR(palm.p_centre_W, Vec3((700 + 856 + 844) / 3.0, (0 + 67 - 83) / 3.0, -800),
                  kPosTol);
}

TEST_F(Kinematics, StartPostureFingersAndThumb) {
  // Open fingers continue straight along d: index knuckle 856, +88 middle joint, +77 tip.
  EXPECT_VEC_NEAR(point(start, HandPoint::kIndex0), Vec3(856, 67, -800), kPosTol);
  EXPECT_VEC_NEAR(point(start, HandPoint::kIndex1), Vec3(944, 67, -800), kPosTol);
  EXPECT_VEC_NEAR(point(start, HandPoint::kIndex2), Vec3(1021, 67, -800), kPosTol);
  // Middle: knuckle (0, 159), phalanges 108, 90.
  EXPECT_VEC_NEAR(point(start, HandPoint::kMiddle2), Vec3(700 + 159 + 108 + 90, 0, -800), kPosTol);
  // Thumb base at (r, d) = (35, 10), segments 98, 90, 50 radially outward (+y) in the palm plane.
  EXPECT_VEC_NEAR(point(start, HandPoint::kThumb0), Vec3(710, 35 + 98, -800), kPosTol);
  EXPECT_VEC_NEAR(point(start, HandPoint::kThumb1), Vec3(710, 35 + 98 + 90, -800), kPosTol);
  EXPECT_VEC_NEAR(point(start, HandPoint::kThumb2), Vec3(710, 35 + 98 + 90 + 50, -800), kPosTol);
  EXPECT_VEC_NEAR(point(start, HandPoint::kWrist), Vec3(700, 0, -800), kPosTol);
}

// ---- single arm joints from the start posture ------------------------------------------------

TEST_F(Kinematics, ShoulderFlexionRaisesTheArmForward) {
  // +90° about −y turns the hanging arm forward: elbow (800, 0, 0); the forearm, forward in the
  // start posture, points up: wrist (800, 0, 700); the palm, down in the start posture, faces
  // forward (+x).
  JointVector q = start;
  q[kShoulderFlex] = 90 * kDeg;
  const ArmFrames f = frames(q);
  EXPECT_VEC_NEAR(f.p_elbow_W, Vec3(800, 0, 0), kPosTol);
  EXPECT_VEC_NEAR(f.p_wrist_W, Vec3(800, 0, 700), kPosTol);
  EXPECT_VEC_NEAR(palm_pose(model, f).n_palmar_W, Vec3::UnitX(), 1e-15);
  // −90° (extension) swings the elbow backward.
  q[kShoulderFlex] = -90 * kDeg;
  EXPECT_VEC_NEAR(frames(q).p_elbow_W, Vec3(-800, 0, 0), kPosTol);
}

TEST_F(Kinematics, ShoulderAbductionRaisesTheArmSideways) {
  // +90° about −x: the arm goes out to the right (−y), horizontal: elbow (0, −800, 0); the
  // forearm stays forward: wrist (700, −800, 0); the palm faces right.
  JointVector q = start;
  q[kShoulderAbd] = 90 * kDeg;
  const ArmFrames f = frames(q);
  EXPECT_VEC_NEAR(f.p_elbow_W, Vec3(0, -800, 0), kPosTol);
  EXPECT_VEC_NEAR(f.p_wrist_W, Vec3(700, -800, 0), kPosTol);
  EXPECT_VEC_NEAR(palm_pose(model, f).n_palmar_W, -Vec3::UnitY(), 1e-15);
}

TEST_F(Kinematics, HumeralRotationSwingsTheForearmMedially) {
  // +90° (internal rotation) about the upper-arm axis: the forearm swings from +x to +y (the
  // body's left); the elbow does not move; the palm stays down.
  JointVector q = start;
  q[kShoulderRot] = 90 * kDeg;
  const ArmFrames f = frames(q);
  EXPECT_VEC_NEAR(f.p_elbow_W, Vec3(0, 0, -800), kPosTol);
  EXPECT_VEC_NEAR(f.p_wrist_W, Vec3(0, 700, -800), kPosTol);
  const PalmPose palm = palm_pose(model, f);
  EXPECT_VEC_NEAR(palm.u_distal_W, Vec3::UnitY(), 1e-15);
  EXPECT_VEC_NEAR(palm.n_palmar_W, -Vec3::UnitZ(), 1e-15);
}

TEST_F(Kinematics, ElbowFlexionFoldsTheForearm) {
  // 180°: folded back onto the hanging upper arm, the wrist is 700 above the elbow.
  JointVector q = start;
  q[kElbow] = 180 * kDeg;
  EXPECT_VEC_NEAR(frames(q).p_wrist_W, Vec3(0, 0, -100), kPosTol);
  // 10° (nearly straight): the forearm leans 10° forward of straight down.
  q[kElbow] = 10 * kDeg;
  EXPECT_VEC_NEAR(frames(q).p_wrist_W,
                  Vec3(700 * std::sin(10 * kDeg), 0, -800 - 700 * std::cos(10 * kDeg)), kPosTol);
  // 0°: a straight arm hangs 1500 down.
  q[kElbow] = 0.0;
  EXPECT_VEC_NEAR(frames(q).p_wrist_W, Vec3(0, 0, -1500), kPosTol);
}

// ---- single wrist joints ---------------------------------------------------------------------

TEST_F(Kinematics, WristBankTurnsAboutTheForearm) {
  JointVector q = start;
  q[kWristBank] = -90 * kDeg;  // supinated halfway: thumb up, palm facing left (a handshake)
  PalmPose palm = palm_pose(model, frames(q));
  EXPECT_VEC_NEAR(palm.u_distal_W, Vec3::UnitX(), 1e-15);
  EXPECT_VEC_NEAR(palm.u_radial_W, Vec3::UnitZ(), 1e-15);
  EXPECT_VEC_NEAR(palm.n_palmar_W, Vec3::UnitY(), 1e-15);
  EXPECT_VEC_NEAR(palm.p_index_knuckle_W, Vec3(856, 0, -800 + 67), kPosTol);
  q[kWristBank] = -180 * kDeg;  // palm up
  palm = palm_pose(model, frames(q));
  EXPECT_VEC_NEAR(palm.n_palmar_W, Vec3::UnitZ(), 1e-15);
  EXPECT_VEC_NEAR(palm.u_radial_W, -Vec3::UnitY(), 1e-15);
  // The wrist itself does not move.
  EXPECT_VEC_NEAR(palm.p_wrist_W, Vec3(700, 0, -800), kPosTol);
}

TEST_F(Kinematics, WristPitchFlexesTowardThePalm) {
  // +90° flexion: the hand points where the palm faced (down), the palm faces back (−x).
  JointVector q = start;
  q[kWristPitch] = 90 * kDeg;
  const PalmPose palm = palm_pose(model, frames(q));
  EXPECT_VEC_NEAR(palm.u_distal_W, -Vec3::UnitZ(), 1e-15);
  EXPECT_VEC_NEAR(palm.n_palmar_W, -Vec3::UnitX(), 1e-15);
  EXPECT_VEC_NEAR(palm.u_radial_W, Vec3::UnitY(), 1e-15);
  EXPECT_VEC_NEAR(palm.p_index_knuckle_W, Vec3(700, 67, -800 - 156), kPosTol);
}

TEST_F(Kinematics, WristHeadingDeviatesInThePalmPlane) {
  // +90° (ulnar side, geometry only: the limit is 80°): d turns to −r = −y, r turns to +x.
  JointVector q = start;
  q[kWristHeading] = 90 * kDeg;
  PalmPose palm = palm_pose(model, frames(q));
  EXPECT_VEC_NEAR(palm.u_distal_W, -Vec3::UnitY(), 1e-15);
  EXPECT_VEC_NEAR(palm.u_radial_W, Vec3::UnitX(), 1e-15);
  EXPECT_VEC_NEAR(palm.n_palmar_W, -Vec3::UnitZ(), 1e-15);
  EXPECT_VEC_NEAR(palm.p_index_knuckle_W, Vec3(700 + 67, -156, -800), kPosTol);
  // −20° (the radial limit): d turns toward the thumb side.
  q[kWristHeading] = -20 * kDeg;
  palm = palm_pose(model, frames(q));
  EXPECT_VEC_NEAR(palm.u_distal_W, Vec3(std::cos(20 * kDeg), std::sin(20 * kDeg), 0), 1e-15);
}

// ---- fingers and thumb -----------------------------------------------------------------------

TEST_F(Kinematics, IndexFlexesTowardThePalm) {
  JointVector q = start;
  q[kIndexMcp] = 90 * kDeg;  // proximal phalanx straight down (p = −z)
  EXPECT_VEC_NEAR(point(q, HandPoint::kIndex0), Vec3(856, 67, -800), kPosTol);
  EXPECT_VEC_NEAR(point(q, HandPoint::kIndex1), Vec3(856, 67, -800 - 88), kPosTol);
  EXPECT_VEC_NEAR(point(q, HandPoint::kIndex2), Vec3(856, 67, -800 - 88 - 77), kPosTol);
  q[kIndexDistal] = 90 * kDeg;  // distal segment turned back toward the wrist (−x)
  EXPECT_VEC_NEAR(point(q, HandPoint::kIndex2), Vec3(856 - 77, 67, -800 - 88), kPosTol);
}

TEST_F(Kinematics, ThumbJoints) {
  const Vec3 base(710, 35, -800);
  JointVector q = start;
  q[kThumbCmcFlex] = 90 * kDeg;  // out of the palm plane toward p: metacarpal points down
  EXPECT_VEC_NEAR(point(q, HandPoint::kThumb0), base + Vec3(0, 0, -98), kPosTol);
  EXPECT_VEC_NEAR(point(q, HandPoint::kThumb2), base + Vec3(0, 0, -98 - 90 - 50), kPosTol);
  // Then MCP curls the pad toward the fingers (+x, distal), IP by as much again. (The first
  // version curled it toward the ulnar side −y, under the palm; this test encoded that.)
  q[kThumbMcp] = 90 * kDeg;
  EXPECT_VEC_NEAR(point(q, HandPoint::kThumb1), base + Vec3(90, 0, -98), kPosTol);
  EXPECT_VEC_NEAR(point(q, HandPoint::kThumb2), base + Vec3(90, 0, -98 + 50), kPosTol);

  q = start;
  q[kThumbCmcAbd] = 90 * kDeg;  // in the palm plane toward the fingers (+x); geometry only
  EXPECT_VEC_NEAR(point(q, HandPoint::kThumb0), base + Vec3(98, 0, 0), kPosTol);
  q = start;
  q[kThumbMcp] =
      90 * kDeg;  // flat thumb: proximal phalanx toward d, distal (MCP+IP=180°) back to −y
  EXPECT_VEC_NEAR(point(q, HandPoint::kThumb1), base + Vec3(90, 98, 0), kPosTol);
  EXPECT_VEC_NEAR(point(q, HandPoint::kThumb2), base + Vec3(90, 98 - 50, 0), kPosTol);
}

// Opposition (MODEL.md §2, §6): closing the hand at the grasp reflex's rates brings the thumb
// pad to the index and middle pads. Identity: along the closing motion, the thumb's distal
// segment comes within two phalanx radii of the index distal segment, i.e. the two pads would
// meet, while at the open hand they are far apart.
TEST_F(Kinematics, ClosingBringsTheThumbPadToTheIndexAndMiddlePads) {
  const double step = config.enclose_step;
  const double radius = config.phalanx_radius;
  auto segment_distance = [](const SegmentPose& a, const SegmentPose& b) {
    // Sampled segment–segment distance (fine enough for a 2-radius criterion).
    double best = 1e300;
    for (int i = 0; i <= 50; ++i)
      for (int j = 0; j <= 50; ++j) {
        const Vec3 pa = a.p_start_W + (i / 50.0) * (a.p_end_W - a.p_start_W);
        const Vec3 pb = b.p_start_W + (j / 50.0) * (b.p_end_W - b.p_start_W);
        best = std::min(best, (pa - pb).norm());
      }
    return best;
  };
  JointVector q = start;
  const double open_index = segment_distance(hand_pose(model, q).segments[kThumbDistal],
                                             hand_pose(model, q).segments[kIndexDistalSeg]);
  double closest_index = open_index, closest_middle = 1e300;
  const auto& t = config.enclose_rates_thumb;
  const auto& ix = config.enclose_rates_index;
  const auto& o = config.enclose_rates_other;
  const JointVector& hi = model.upper_limits_rad();
  for (int k = 0; k < static_cast<int>(config.enclose_max_steps); ++k) {
    q[kThumbCmcFlex] += t[0] * step;
    q[kThumbCmcAbd] += t[1] * step;
    q[kThumbMcp] += t[2] * step;
    q[kIndexMcp] += ix[0] * step;
    q[kIndexDistal] += ix[1] * step;
    q[kMiddleMcp] += o[0] * step;
    q[kMiddleDistal] += o[1] * step;
    for (int j = kThumbCmcFlex; j < kNumJoints; ++j) q[j] = std::min(q[j], hi[j]);
    const HandPose pose = hand_pose(model, q);
    closest_index = std::min(closest_index, segment_distance(pose.segments[kThumbDistal],
                                                             pose.segments[kIndexDistalSeg]));
    closest_middle = std::min(closest_middle, segment_distance(pose.segments[kThumbDistal],
                                                               pose.segments[kMiddleDistalSeg]));
  }
  EXPECT_GT(open_index, 4.0 * radius);
  // Thumb against index (the opposition of the precision and side grips, MODEL.md §6). The
  // middle pad is not enough: a thumb curling under the palm crosses the middle finger's
  // curled distal segment (24.6 mu) but stays 82.6 mu from the index.
  EXPECT_LT(closest_index, 2.0 * radius) << "index " << closest_index;
  EXPECT_LT(closest_middle, 4.0 * radius) << "middle " << closest_middle;
}

// ---- identities at random postures ------------------------------------------------------------

TEST_F(Kinematics, RotationsStayOrthonormalAndSegmentsKeepTheirLengths) {
  Rng rng(11);
  const double lengths[kNumSegments] = {98, 90, 50, 88, 77, 108, 90, 94, 84, 55, 63};
  for (int k = 0; k < 50; ++k) {
    const JointVector q = random_posture(rng);
    const ArmFrames f = frames(q);
    for (const Mat3* R : {&f.R_WU, &f.R_WF, &f.R_WH}) {
      EXPECT_LE((R->transpose() * *R - Mat3::Identity()).norm(), 1e-14);
      EXPECT_NEAR(R->determinant(), 1.0, 1e-14);
    }
    EXPECT_NEAR((f.p_elbow_W).norm(), 800.0, kPosTol);
    EXPECT_NEAR((f.p_wrist_W - f.p_elbow_W).norm(), 700.0, kPosTol);
    HandPose pose;
    compute_hand_pose(model, f, q, pose);
    for (int s = 0; s < kNumSegments; ++s) {
      EXPECT_NEAR((pose.segments[s].p_end_W - pose.segments[s].p_start_W).norm(), lengths[s],
                  kPosTol)
          << s;
      EXPECT_NEAR(pose.segments[s].u_joint_axis_W.norm(), 1.0, 1e-14);
    }
    // The palm frame is orthonormal with p = r × d (d, r, −p right-handed), and p is normal to
    // the palm triangle.
    const PalmPose& palm = pose.palm;
    EXPECT_VEC_NEAR(palm.n_palmar_W, palm.u_radial_W.cross(palm.u_distal_W), 1e-14);
    const Vec3 n_triangle =
        (palm.p_index_knuckle_W - palm.p_wrist_W).cross(palm.p_little_knuckle_W - palm.p_wrist_W);
    EXPECT_NEAR(std::abs(n_triangle.normalized().dot(palm.n_palmar_W)), 1.0, 1e-12);
  }
}

TEST_F(Kinematics, HandPointsAgreeWithTheHandPose) {
  Rng rng(12);
  for (int k = 0; k < 20; ++k) {
    const JointVector q = random_posture(rng);
    const ArmFrames f = frames(q);
    const HandPose pose = hand_pose(model, q);
    auto p = [&](HandPoint h) { return hand_point_W(model, f, q, h); };
    EXPECT_VEC_NEAR(p(HandPoint::kWrist), pose.palm.p_wrist_W, 0.0);
    EXPECT_VEC_NEAR(hand_fixed_point_W(f, model.finger(Finger::kLittle).p_knuckle_H),
                    pose.palm.p_little_knuckle_W, 0.0);
    EXPECT_VEC_NEAR(p(HandPoint::kIndex0), pose.segments[kIndexProximal].p_start_W, kPosTol);
    EXPECT_VEC_NEAR(p(HandPoint::kIndex0), pose.palm.p_index_knuckle_W, kPosTol);
    EXPECT_VEC_NEAR(p(HandPoint::kIndex1), pose.segments[kIndexDistalSeg].p_start_W, kPosTol);
    EXPECT_VEC_NEAR(p(HandPoint::kIndex2), pose.segments[kIndexDistalSeg].p_end_W, kPosTol);
    EXPECT_VEC_NEAR(p(HandPoint::kMiddle0), pose.segments[kMiddleProximal].p_start_W, kPosTol);
    EXPECT_VEC_NEAR(p(HandPoint::kMiddle1), pose.segments[kMiddleProximal].p_end_W, kPosTol);
    EXPECT_VEC_NEAR(p(HandPoint::kMiddle2), pose.segments[kMiddleDistalSeg].p_end_W, kPosTol);
    EXPECT_VEC_NEAR(p(HandPoint::kThumb0), pose.segments[kThumbMetacarpal].p_end_W, kPosTol);
    EXPECT_VEC_NEAR(p(HandPoint::kThumb1), pose.segments[kThumbProximal].p_end_W, kPosTol);
    EXPECT_VEC_NEAR(p(HandPoint::kThumb2), pose.segments[kThumbDistal].p_end_W, kPosTol);
    // Consecutive segments are connected; each segment starts at its own joint.
    for (Segment s : {kThumbProximal, kThumbDistal, kIndexDistalSeg, kMiddleDistalSeg,
                      kRingDistalSeg, kLittleDistalSeg}) {
      EXPECT_VEC_NEAR(pose.segments[s].p_start_W, pose.segments[s - 1].p_end_W, 0.0);
    }
    for (int s = 0; s < kNumSegments; ++s) {
      EXPECT_VEC_NEAR(pose.segments[s].p_start_W, pose.segments[s].p_joint_W, 0.0);
    }
  }
}

// Central difference of a hand point with respect to joint j.
Vec3 central_difference(const ArmHandModel& model, JointVector q, int j, HandPoint point,
                        double h) {
  q[j] += h;
  const Vec3 plus = hand_point_W(model, arm_frames(model, q), q, point);
  q[j] -= 2 * h;
  const Vec3 minus = hand_point_W(model, arm_frames(model, q), q, point);
  return (plus - minus) / (2 * h);
}

// MuJoCo's habit: tolerances about 10× the residuals observed with zero tolerance. With
// h = 1e-6 rad on ~1500 mu the rounding error of the difference is ~eps·1500/h ≈ 3e-7 mu/rad and
// the truncation error h²·‖p'''‖/6 ≈ 3e-10; observed: at most 4.3e-7 mu/rad over 300 random,
// straight-arm and gimbal-locked postures, all 10 hand points (column norms up to 1.8e3 mu/rad).
constexpr double kFdStep = 1e-6;  // rad
constexpr double kFdTol = 4e-6;   // mu/rad

// The segment's own joint axis predicts how flexing that joint moves its end point:
// d p_end / d q = u_axis × (p_end − p_joint) (MODEL.md §4.8 force directions).
TEST_F(Kinematics, OwnJointAxesPredictFlexionMotion) {
  Rng rng(13);
  struct Own {
    Segment segment;
    Joint joint;
    HandPoint end;
  };
  const Own owns[] = {
      {kIndexProximal, kIndexMcp, HandPoint::kIndex1},
      {kIndexDistalSeg, kIndexDistal, HandPoint::kIndex2},
      {kMiddleProximal, kMiddleMcp, HandPoint::kMiddle1},
      {kMiddleDistalSeg, kMiddleDistal, HandPoint::kMiddle2},
      {kThumbMetacarpal, kThumbCmcFlex, HandPoint::kThumb0},
      {kThumbProximal, kThumbMcp, HandPoint::kThumb1},
  };
  for (int k = 0; k < 20; ++k) {
    const JointVector q = random_posture(rng);
    const HandPose pose = hand_pose(model, q);
    for (const Own& o : owns) {
      const SegmentPose& s = pose.segments[o.segment];
      const Vec3 predicted = s.u_joint_axis_W.cross(s.p_end_W - s.p_joint_W);
      EXPECT_VEC_NEAR(central_difference(model, q, o.joint, o.end, kFdStep), predicted, kFdTol)
          << "segment " << o.segment;
    }
    // The thumb's IP turns with its MCP about the same axis: the tip moves by both rotations.
    const SegmentPose& prox = pose.segments[kThumbProximal];
    const SegmentPose& dist = pose.segments[kThumbDistal];
    EXPECT_VEC_NEAR(dist.u_joint_axis_W, prox.u_joint_axis_W, 1e-15);
    const Vec3 tip_rate = prox.u_joint_axis_W.cross(dist.p_end_W - prox.p_joint_W) +
                          dist.u_joint_axis_W.cross(dist.p_end_W - dist.p_joint_W);
    EXPECT_VEC_NEAR(central_difference(model, q, kThumbMcp, HandPoint::kThumb2, kFdStep), tip_rate,
                    kFdTol);
  }
}

TEST_F(Kinematics, FlexionClosesTowardThePalm) {
  // From the open hand every long-finger phalanx's own joint and the thumb's CMC flexion move
  // the segment's end toward p; the thumb's MCP and IP curl it toward d, the fingers (its pad
  // faces them: opposition). Requiring p for the thumb's MCP/IP too would describe a thumb
  // that curls under the palm, whose pad never meets a finger pad (MODEL.md §2).
  const HandPose pose = hand_pose(model, start);
  for (int s = 0; s < kNumSegments; ++s) {
    const SegmentPose& seg = pose.segments[s];
    const Vec3 motion = seg.u_joint_axis_W.cross(seg.p_end_W - seg.p_joint_W);
    const bool thumb_curl = s == kThumbProximal || s == kThumbDistal;
    const Vec3& toward = thumb_curl ? pose.palm.u_distal_W : pose.palm.n_palmar_W;
    EXPECT_GT(motion.normalized().dot(toward), 0.99) << "segment " << s;
  }
}

// ---- the arm Jacobian -------------------------------------------------------------------------

void expect_jacobian_matches_differences(const ArmHandModel& model, const JointVector& q) {
  const ArmFrames f = arm_frames(model, q);
  for (int p = 0; p <= static_cast<int>(HandPoint::kThumb2); ++p) {
    const auto point = static_cast<HandPoint>(p);
    const ArmJacobian J = arm_point_jacobian_W(f, hand_point_W(model, f, q, point));
    for (int j = 0; j < kNumArmJoints; ++j) {
      EXPECT_VEC_NEAR(J.col(j), central_difference(model, q, j, point, kFdStep), kFdTol)
          << hand_point_name(point) << " joint " << j << " q " << q.head<7>().transpose();
    }
  }
}

TEST_F(Kinematics, JacobianMatchesFiniteDifferencesAtRandomPostures) {
  Rng rng(14);
  for (int k = 0; k < 30; ++k) expect_jacobian_matches_differences(model, random_posture(rng));
}

TEST_F(Kinematics, JacobianMatchesFiniteDifferencesNearLimits) {
  Rng rng(15);
  for (int k = 0; k < 30; ++k) {
    JointVector q = random_posture(rng);
    for (int j = 0; j < kNumJoints; ++j) {  // every joint within 1e-3 rad of one of its limits
      q[j] = rng.bernoulli(0.5) ? model.lower_limits_rad()[j] + 1e-3
                                : model.upper_limits_rad()[j] - 1e-3;
    }
    expect_jacobian_matches_differences(model, q);
  }
}

TEST_F(Kinematics, JacobianMatchesFiniteDifferencesNearSingularities) {
  Rng rng(16);
  for (int k = 0; k < 20; ++k) {
    JointVector q = random_posture(rng);
    q[kElbow] = model.lower_limits_rad()[kElbow];  // nearly straight arm (10°)
    expect_jacobian_matches_differences(model, q);
    q[kElbow] = 1e-4;  // straight arm (outside the limits; FK does not care)
    expect_jacobian_matches_differences(model, q);
    q[kShoulderAbd] = 90 * kDeg;  // flexion and humeral-rotation axes aligned (gimbal lock)
    expect_jacobian_matches_differences(model, q);
  }
  // At the straight arm the wrist's Jacobian loses rank: no joint moves it along the arm.
  JointVector q = start;
  q[kElbow] = 0.0;
  const ArmFrames f = arm_frames(model, q);
  const ArmJacobian J = arm_point_jacobian_W(f, f.p_wrist_W);
  const Vec3 along_arm = f.p_wrist_W.normalized();
  EXPECT_LE((along_arm.transpose() * J).norm(), 1e-9);
}

TEST_F(Kinematics, JacobianColumnsAreAxisCrossLever) {
  // The shoulder axes pass through the origin, the elbow axis through the elbow: at the start
  // posture the elbow flexion moves the wrist straight up (forearm forward, axis −y), shoulder
  // flexion moves it along (0,−1,0) × (700, 0, −800) = (800, 0, 700).
  const ArmFrames f = frames(start);
  const ArmJacobian J = arm_point_jacobian_W(f, f.p_wrist_W);
  EXPECT_VEC_NEAR(J.col(kElbow), Vec3(0, 0, 700), kPosTol);
  EXPECT_VEC_NEAR(J.col(kShoulderFlex), Vec3(800, 0, 700), kPosTol);
  EXPECT_VEC_NEAR(J.col(kShoulderRot), Vec3(0, 700, 0), kPosTol);  // internal: toward +y
}

TEST(HandPointNames, RoundTripAndRejectUnknown) {
  for (int p = 1; p <= static_cast<int>(HandPoint::kThumb2); ++p) {
    const auto point = static_cast<HandPoint>(p);
    EXPECT_EQ(parse_hand_point(hand_point_name(point)), point);
  }
  const Config c;
  EXPECT_EQ(parse_hand_point(c.Reach2Target), HandPoint::kIndex0);
  try {
    parse_hand_point("RING2");
    ADD_FAILURE() << "RING2 accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.where().key, "Reach2Target");
  }
  EXPECT_THROW(parse_hand_point("WRIST"), InputError);  // not a Reach2Target value
}

}  // namespace
}  // namespace ilgm::sim
