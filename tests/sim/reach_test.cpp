// Reach: IK convergence to reachable targets, joint limits at every iteration, unreachable
// targets, the stepper's contract, automatic hand orientation and via-point geometry.
#include "ilgm/sim/reach.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "ilgm/core/rng.hpp"
#include "ilgm/core/units.hpp"

namespace ilgm::sim {
namespace {

constexpr double kDeg = kRadPerDeg;

Config with_method(const char* method) {
  Config c;
  c.ik_method = method;
  return c;
}

// A target the arm can reach: the wrist of random arm angles drawn in the frontal workspace
// below the shoulder, where the grasping task lives (flexion −30…90°, abduction −20…60°,
// rotation −60…60°, elbow 40…140°, wrist below the shoulder). Outside it (targets above the
// shoulder with abduction at its 90° limit, the arm nearly straight or folded) the clamped
// gradient rules can stall at a limit or converge too slowly for the budget, as the original's did.
Vec3 random_reachable_target(const ArmHandModel& model, Rng& rng, JointVector* source = nullptr) {
  for (;;) {
    JointVector q = model.start_posture();
    q[kShoulderFlex] = rng.uniform(-30 * kDeg, 90 * kDeg);
    q[kShoulderAbd] = rng.uniform(-20 * kDeg, 60 * kDeg);
    q[kShoulderRot] = rng.uniform(-60 * kDeg, 60 * kDeg);
    q[kElbow] = rng.uniform(40 * kDeg, 140 * kDeg);
    const Vec3 p = arm_frames(model, q).p_wrist_W;
    if (p.z() < 0.0) {
      if (source != nullptr) *source = q;
      return p;
    }
  }
}

void expect_converges_to_random_targets(const ArmHandModel& model, std::uint64_t seed) {
  Rng rng(seed);
  for (int k = 0; k < 100; ++k) {
    const Vec3 target = random_reachable_target(model, rng);
    JointVector q = model.start_posture();
    const ReachResult r = reach_wrist_to(model, target, q);
    EXPECT_TRUE(r.converged) << "target " << target.transpose() << " residual " << r.residual_mu;
    EXPECT_LE(r.residual_mu, model.reach().tolerance_mu);
    EXPECT_LE(r.iterations, model.reach().reach1_max_iter);
    // The reported residual is the true distance at the final posture.
    EXPECT_NEAR((arm_frames(model, q).p_wrist_W - target).norm(), r.residual_mu, 1e-9);
    EXPECT_TRUE(model.within_limits(q));
  }
}

TEST(Reach, JacobianTransposeConvergesToRandomReachableTargets) {
  expect_converges_to_random_targets(ArmHandModel{Config{}}, 21);
}

TEST(Reach, DampedLeastSquaresConvergesToRandomReachableTargets) {
  expect_converges_to_random_targets(ArmHandModel{with_method("dls")}, 22);
}

TEST(Reach, DampedLeastSquaresNeedsFewerIterationsThanTheTranspose) {
  const ArmHandModel jt{Config{}};
  const ArmHandModel dls{with_method("dls")};
  Rng rng(23);
  long jt_total = 0, dls_total = 0;
  for (int k = 0; k < 50; ++k) {
    const Vec3 target = random_reachable_target(jt, rng);
    JointVector q1 = jt.start_posture(), q2 = dls.start_posture();
    jt_total += reach_wrist_to(jt, target, q1).iterations;
    dls_total += reach_wrist_to(dls, target, q2).iterations;
  }
  EXPECT_LT(dls_total, jt_total);
}

TEST(Reach, HandPointTargetsConvergeToo) {
  // Reach 2 style: a finger point (with bent fingers and a turned wrist) to a target that the
  // same point occupies at random arm angles.
  const ArmHandModel model{Config{}};
  Rng rng(24);
  for (HandPoint point :
       {HandPoint::kIndex0, HandPoint::kIndex2, HandPoint::kMiddle1, HandPoint::kThumb2}) {
    for (int k = 0; k < 20; ++k) {
      JointVector source;
      random_reachable_target(model, rng, &source);
      for (int j = kWristPitch; j < kNumJoints; ++j) source[j] = 0.3 * model.upper_limits_rad()[j];
      const Vec3 target = hand_point_W(model, arm_frames(model, source), source, point);
      JointVector q = model.start_posture();
      q.tail<kNumJoints - kNumArmJoints>() = source.tail<kNumJoints - kNumArmJoints>();
      ReachGoal goal;
      goal.point = point;
      goal.p_target_W = target;
      const ReachResult r = solve_reach(model, goal, 1000, q);
      EXPECT_TRUE(r.converged) << hand_point_name(point) << " residual " << r.residual_mu;
      // Only the arm moved.
      EXPECT_EQ(q.tail<kNumJoints - kNumArmJoints>(), source.tail<kNumJoints - kNumArmJoints>());
    }
  }
}

TEST(Reach, NeverLeavesTheJointLimitsAtAnyIteration) {
  // Targets all around, many of them unreachable or only reachable beyond a limit, so the
  // updates keep pushing joints into their limits.
  for (const char* method : {"jacobian_transpose", "dls"}) {
    const ArmHandModel model{with_method(method)};
    Rng rng(25);
    int at_limit = 0;  // steps that ended with an arm joint at a limit
    for (int k = 0; k < 40; ++k) {
      const Vec3 target = spherical_point_W(
          rng.uniform(-M_PI, M_PI), rng.uniform(-M_PI / 2, M_PI / 2), rng.uniform(100.0, 2500.0));
      JointVector q = model.start_posture();
      ReachGoal goal;
      goal.point = k % 2 == 0 ? HandPoint::kWrist : HandPoint::kIndex2;
      goal.p_target_W = target;
      goal.auto_orient = k % 3 == 0;
      goal.p_object_W = target;
      ReachStepper stepper(model, goal, 250);
      for (;;) {
        const ReachStep s = stepper.step(q);
        ASSERT_TRUE(model.within_limits(q)) << method << " iteration " << stepper.iterations();
        if (s.status != ReachStatus::kMoved) break;
        const auto arm = q.head<kNumArmJoints>().array();
        at_limit += (arm == model.lower_limits_rad().head<kNumArmJoints>().array()).any() ||
                    (arm == model.upper_limits_rad().head<kNumArmJoints>().array()).any();
      }
    }
    // The targets did drive joints into their limits, so the clamp was exercised.
    EXPECT_GT(at_limit, 100) << method;
  }
}

TEST(Reach, UnreachableTargetReportsNotConvergedWithItsResidual) {
  for (const char* method : {"jacobian_transpose", "dls"}) {
    const ArmHandModel model{with_method(method)};
    const Vec3 target(3000, 0, -800);  // 3000 mu away: the arm spans at most 800 + 700
    JointVector q = model.start_posture();
    const ReachResult r = reach_wrist_to(model, target, q);
    EXPECT_FALSE(r.converged) << method;
    EXPECT_EQ(r.iterations, model.reach().reach1_max_iter);
    // No posture gets closer than the target's distance minus the arm's span ...
    const double span = model.upper_arm_mu() + model.forearm_mu();
    EXPECT_GE(r.residual_mu, target.norm() - span - 1e-9);
    // ... and the reach gets close to that bound (the arm stretches toward the target).
    EXPECT_LE(r.residual_mu, target.norm() - span + 10.0) << method;
    EXPECT_NEAR((arm_frames(model, q).p_wrist_W - target).norm(), r.residual_mu, 1e-9);
  }
}

TEST(Reach, StepperContract) {
  const ArmHandModel model{Config{}};
  JointVector q = model.start_posture();
  ReachGoal goal;
  goal.p_target_W = Vec3(800, -100, -500);
  ReachStepper stepper(model, goal, 3);
  for (int i = 0; i < 3; ++i) {
    q[kIndexMcp] = 0.1 * (i + 1);  // the caller may pre-close fingers between steps
    const JointVector before = q;
    const ReachStep s = stepper.step(q);
    EXPECT_EQ(s.status, ReachStatus::kMoved);
    EXPECT_EQ(stepper.iterations(), i + 1);
    EXPECT_NEAR(s.residual_mu, stepper.residual_mu(before), 1e-12);
    EXPECT_NE(q.head<kNumArmJoints>(), before.head<kNumArmJoints>());
    EXPECT_EQ(q.tail<kNumJoints - kNumArmJoints>(), before.tail<kNumJoints - kNumArmJoints>());
    // Every joint step is within ±ik_max_step.
    EXPECT_LE((q - before).cwiseAbs().maxCoeff(), model.reach().max_step_rad + 1e-15);
  }
  const JointVector exhausted = q;
  const ReachStep s = stepper.step(q);
  EXPECT_EQ(s.status, ReachStatus::kBudgetExhausted);
  EXPECT_EQ(q, exhausted);
  EXPECT_EQ(stepper.iterations(), 3);

  // At the target: converged without moving, even with no budget.
  JointVector at = model.start_posture();
  ReachGoal here;
  here.p_target_W = arm_frames(model, at).p_wrist_W + Vec3(1, 0, 0);  // within 3 mu
  ReachStepper none(model, here, 0);
  const JointVector before = at;
  const ReachStep c = none.step(at);
  EXPECT_EQ(c.status, ReachStatus::kConverged);
  EXPECT_NEAR(c.residual_mu, 1.0, 1e-12);
  EXPECT_EQ(at, before);
}

TEST(Reach, StepperFramesFollowThePostureAndTheCaller) {
  const ArmHandModel model{Config{}};
  const Vec3 o = spherical_point_W(0, -20 * kDeg, 1300);
  ReachGoal goal;
  goal.point = HandPoint::kIndex2;
  goal.p_target_W = o;
  goal.auto_orient = true;
  goal.p_object_W = o;
  ReachStepper stepper(model, goal, 80);
  ASSERT_TRUE(stepper.has_hand_frame());
  JointVector q = model.start_posture();
  for (int i = 0; i < 5; ++i) {
    ASSERT_EQ(stepper.step(q).status, ReachStatus::kMoved);
    // frames() are those of the posture just produced.
    const ArmFrames fresh = arm_frames(model, q);
    EXPECT_EQ(stepper.frames().p_wrist_W, fresh.p_wrist_W);
    EXPECT_EQ(stepper.frames().R_WH, fresh.R_WH);
    q[kIndexMcp] += 0.1;  // fingers may change: the hand point moves, the frames do not
  }
  // The caller moves the arm (a back-off): the next step sees the posture it is given.
  JointVector backed = blend_postures(q, model.start_posture(), 0.5);
  const double expected = stepper.residual_mu(backed);
  EXPECT_NEAR(stepper.step(backed).residual_mu, expected, 1e-12);
  EXPECT_FALSE(ReachStepper(model, ReachGoal{}, 1).has_hand_frame());
}

TEST(Reach, TransposeUpdateIsTheScaledGradientClampedPerJoint) {
  Config c;
  const ArmHandModel model(c);
  const ArmFrames f = arm_frames(model, model.start_posture());
  const ArmJacobian J = arm_point_jacobian_W(f, f.p_wrist_W);
  const Vec3 small_error(2.0, -1.0, 0.5);  // gain·Jᵀe well inside the clamp
  EXPECT_LE((ik_update_rad(model.reach(), J, small_error) - c.ik_gain * J.transpose() * small_error)
                .norm(),
            1e-18);
  const Vec3 large_error(600.0, 0.0, 300.0);
  const ArmJoints step = ik_update_rad(model.reach(), J, large_error);
  const ArmJoints raw = c.ik_gain * J.transpose() * large_error;
  for (int j = 0; j < kNumArmJoints; ++j) {
    EXPECT_DOUBLE_EQ(step[j], std::clamp(raw[j], -c.ik_max_step, c.ik_max_step));
  }
  // DLS solves (J Jᵀ + λ² I) y = e, Δθ = Jᵀ y.
  const ArmHandModel dls{with_method("dls")};
  const double l2 = c.ik_dls_damping * c.ik_dls_damping;
  const ArmJoints d = ik_update_rad(dls.reach(), J, small_error);
  const Mat3 JJt = J * J.transpose();  // full rank at the start posture
  const Vec3 y = JJt.inverse() * (J * d);
  EXPECT_LE(((JJt + l2 * Mat3::Identity()) * y - small_error).norm(), 1e-9);
  EXPECT_LE((J.transpose() * y - d).norm(), 1e-12);  // Δθ lies in the row space of J
}

// ---- the default task: via point and object are reachable ------------------------------------

TEST(Reach, DefaultViaPointAndObjectAreReachable) {
  const Config c;
  const ArmHandModel model(c);
  const Vec3 o = spherical_point_W(c.object_azimuth_deg * kDeg, c.object_elevation_deg * kDeg,
                                   c.object_distance);
  // MODEL.md §2: the object's default centre is about 630 mu from the start wrist position.
  EXPECT_NEAR((o - arm_frames(model, model.start_posture()).p_wrist_W).norm(), 630.0, 5.0);
  JointVector q = model.start_posture();
  EXPECT_TRUE(reach_wrist_to(model, via_point_W(o, 0, 0, c.hand_locRAD_single), q).converged);
  q = model.start_posture();
  EXPECT_TRUE(reach_wrist_to(model, o, q).converged);
}

// ---- automatic hand orientation (Appendix 2) --------------------------------------------------

double angle_between(const Vec3& a, const Vec3& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

TEST(AutoOrientation, AngleTurnsTheNormalOntoTheProjection) {
  Rng rng(31);
  for (int k = 0; k < 50; ++k) {
    const Vec3 axis = Vec3(rng.normal(), rng.normal(), rng.normal()).normalized();
    const Vec3 n = axis.cross(Vec3(rng.normal(), rng.normal(), rng.normal())).normalized();
    const Vec3 knuckle(rng.uniform(-500, 500), rng.uniform(-500, 500), rng.uniform(-500, 500));
    const Vec3 object = knuckle + 300.0 * Vec3(rng.normal(), rng.normal(), rng.normal());
    const double phi = auto_orientation_angle_rad(n, axis, knuckle, object);
    const Vec3 d = object - knuckle;
    const Vec3 d_prj = d - d.dot(axis) * axis;
    const Vec3 turned = Eigen::AngleAxisd(phi, axis) * n;
    EXPECT_LE((turned - d_prj.normalized()).norm(), 1e-12);
    EXPECT_LE(std::abs(phi), M_PI);
  }
  // d along the pitch axis: the projection vanishes and φ = 0 (the paper's rule).
  EXPECT_EQ(
      auto_orientation_angle_rad(-Vec3::UnitZ(), Vec3::UnitY(), Vec3::Zero(), Vec3(0, 250, 0)),
      0.0);
  EXPECT_EQ(auto_orientation_angle_rad(-Vec3::UnitZ(), Vec3::UnitY(), Vec3::Zero(), Vec3::Zero()),
            0.0);
}

// In-plane angle ψ between the palm normal and the projection of d = o − index knuckle on the
// plane ⟂ r (the plane of the palm normal and the long axis, in which pitch turns the hand).
double in_plane_angle(const PalmPose& palm, const Vec3& object) {
  const Vec3 d = object - palm.p_index_knuckle_W;
  const Vec3 d_prj = d - d.dot(palm.u_radial_W) * palm.u_radial_W;
  return angle_between(palm.n_palmar_W, d_prj);
}

TEST(AutoOrientation, OneTurnMinimizesTheAngleToTheMeasuredDirection) {
  // The turn is the best pitch for the direction d it measured: afterwards the palm normal is
  // at the smallest angle to that d any pitch can give, atan(|d·r| / |d_prj|), or — when the
  // pitch limit clips the turn — still closer than before.
  const ArmHandModel model{Config{}};
  Rng rng(32);
  int unclipped = 0;
  for (int k = 0; k < 200; ++k) {
    JointVector q;
    for (int j = 0; j < kNumJoints; ++j)
      q[j] = rng.uniform(model.lower_limits_rad()[j], model.upper_limits_rad()[j]);
    const PalmPose palm = palm_pose(model, arm_frames(model, q));
    const Vec3 object = palm.p_index_knuckle_W + rng.uniform(-800, 800) * palm.n_palmar_W +
                        300.0 * Vec3(rng.normal(), rng.normal(), rng.normal());
    const Vec3 d = object - palm.p_index_knuckle_W;
    const double phi = auto_orientation_angle_rad(palm.n_palmar_W, palm.u_radial_W,
                                                  palm.p_index_knuckle_W, object);
    const double change = orient_hand(model, arm_frames(model, q), object, q);
    EXPECT_TRUE(model.within_limits(q));
    const PalmPose turned = palm_pose(model, arm_frames(model, q));
    const double before = angle_between(palm.n_palmar_W, d);
    const double after = angle_between(turned.n_palmar_W, d);
    EXPECT_LE(after, before + 1e-12) << "k " << k;
    if (std::abs(change - phi) < 1e-12) {
      ++unclipped;
      const double d_r = d.dot(palm.u_radial_W);
      EXPECT_NEAR(after, std::atan2(std::abs(d_r), (d - d_r * palm.u_radial_W).norm()), 1e-9);
    }
  }
  EXPECT_GT(unclipped, 50);
}

TEST(AutoOrientation, RepeatedTurnsReduceTheAngleToTheObject) {
  // The knuckle moves with the hand, so each turn re-measures d. With the object a few hundred
  // mu in front of the palm (|d_prj| > 2 · knuckle distance from the wrist, so the knuckle's
  // shift cannot overturn it), the in-plane angle ψ shrinks at every turn and converges to 0
  // when no limit is in the way.
  const ArmHandModel model{Config{}};
  const double knuckle_lever = model.finger(Finger::kIndex).p_knuckle_H.norm();
  Rng rng(33);
  int aligned = 0, off_at_start = 0;
  for (int k = 0; k < 100; ++k) {
    JointVector q;
    for (int j = 0; j < kNumJoints; ++j)
      q[j] = rng.uniform(model.lower_limits_rad()[j], model.upper_limits_rad()[j]);
    const PalmPose palm = palm_pose(model, arm_frames(model, q));
    const Vec3 object = palm.p_index_knuckle_W + rng.uniform(500, 900) * palm.n_palmar_W +
                        rng.uniform(-300, 300) * palm.u_distal_W +
                        rng.uniform(-200, 200) * palm.u_radial_W;
    const double angle_start = angle_between(palm.n_palmar_W, object - palm.p_index_knuckle_W);
    const double psi_start = in_plane_angle(palm, object);
    double psi = psi_start;
    bool clipped = false;
    for (int i = 0; i < 30; ++i) {
      const ArmFrames f = arm_frames(model, q);
      const Vec3 d = object - palm_pose(model, f).p_index_knuckle_W;
      ASSERT_GT((d - d.dot(f.R_WH.col(1)) * f.R_WH.col(1)).norm(), 2 * knuckle_lever);
      const double wanted = auto_orientation_angle_rad(
          -f.R_WH.col(2), f.R_WH.col(1), palm_pose(model, f).p_index_knuckle_W, object);
      clipped |= std::abs(orient_hand(model, f, object, q) - wanted) > 1e-12;
      const double psi_next = in_plane_angle(palm_pose(model, arm_frames(model, q)), object);
      EXPECT_LE(psi_next, psi + 1e-12) << "k " << k << " turn " << i;
      psi = psi_next;
    }
    // The full angle also has the out-of-plane part atan(|d·r| / |d_prj|), which grows a little
    // when the knuckle comes closer; a palm that starts clearly off (ψ > 0.3) still ends closer.
    const PalmPose end = palm_pose(model, arm_frames(model, q));
    if (psi_start > 0.3) {
      EXPECT_LT(angle_between(end.n_palmar_W, object - end.p_index_knuckle_W), angle_start)
          << "k " << k;
      ++off_at_start;
    }
    if (!clipped) {
      EXPECT_LT(psi, 1e-9) << "k " << k;
      ++aligned;
    }
  }
  EXPECT_GT(aligned, 30);
  EXPECT_GT(off_at_start, 30);
}

TEST(AutoOrientation, RepeatedOrientingAlignsThePalmWithinItsPlane) {
  // At the start posture, object below and ahead of the knuckle: repeated steps converge to a
  // pitch whose palm normal points at the object's projection (no limit reached here).
  const ArmHandModel model{Config{}};
  JointVector q = model.start_posture();
  const Vec3 object(1100, 67, -1100);  // in the knuckle's d–p plane
  for (int i = 0; i < 30; ++i) orient_hand(model, arm_frames(model, q), object, q);
  const ArmFrames f = arm_frames(model, q);
  const PalmPose palm = palm_pose(model, f);
  EXPECT_LT(angle_between(palm.n_palmar_W, object - palm.p_index_knuckle_W), 1e-6);
  EXPECT_LT(q[kWristPitch], 0.0);  // the object is ahead of the palm normal: extension
}

TEST(AutoOrientation, RunsInsideTheStepper) {
  const ArmHandModel model{Config{}};
  const Vec3 o = spherical_point_W(0, -20 * kDeg, 1300);
  JointVector q = model.start_posture();
  ASSERT_TRUE(reach_wrist_to(model, via_point_W(o, 0, 0, 400), q).converged);
  const PalmPose start = palm_pose(model, arm_frames(model, q));
  ReachGoal goal;
  goal.point = HandPoint::kIndex0;
  goal.p_target_W = o;
  goal.auto_orient = true;
  goal.p_object_W = o;
  ReachStepper stepper(model, goal, 10);
  double total = 0;
  for (int i = 0; i < 10; ++i) total += std::abs(stepper.step(q).pitch_change_rad);
  EXPECT_GT(total, 0.0);
  const PalmPose end = palm_pose(model, arm_frames(model, q));
  EXPECT_LT(angle_between(end.n_palmar_W, o - end.p_index_knuckle_W),
            angle_between(start.n_palmar_W, o - start.p_index_knuckle_W));
}

// ---- via point (MODEL.md §4.3) ------------------------------------------------------------------

TEST(ViaPoint, ZeroAnglesLieBetweenShoulderAndObjectStraightAhead) {
  const Vec3 o = spherical_point_W(0, 0, 1300);  // straight ahead at shoulder height
  EXPECT_LE((o - Vec3(1300, 0, 0)).norm(), 1e-12);
  const Vec3 t1 = via_point_W(o, 0, 0, 400);
  // On the shoulder–object segment, 400 short of the object.
  EXPECT_LE(t1.cross(o).norm(), 1e-9);
  EXPECT_GT(t1.dot(o), 0.0);
  EXPECT_NEAR((o - t1).norm(), 400.0, 1e-12);
  EXPECT_NEAR(t1.norm(), 900.0, 1e-12);
}

TEST(ViaPoint, OffsetDirections) {
  const Vec3 o = spherical_point_W(0, -20 * kDeg, 1300);
  // α = β = 0: on the near side (toward the body), level with the object.
  EXPECT_LE((via_point_W(o, 0, 0, 400) - (o - Vec3(400, 0, 0))).norm(), 1e-12);
  // α = 90°: to the right of the object (−y); β = 90°: above it.
  EXPECT_LE((via_point_W(o, 90 * kDeg, 0, 400) - (o + Vec3(0, -400, 0))).norm(), 1e-12);
  EXPECT_LE((via_point_W(o, 0, 90 * kDeg, 400) - (o + Vec3(0, 0, 400))).norm(), 1e-12);
  Rng rng(41);
  for (int k = 0; k < 20; ++k) {
    const double a = rng.uniform(-M_PI, M_PI), b = rng.uniform(-M_PI / 2, M_PI / 2);
    EXPECT_NEAR((via_point_W(o, a, b, 250) - o).norm(), 250.0, 1e-9);
    // w is u mirrored in x: the paper's frame turned to face back toward the shoulder.
    const Vec3 u = spherical_direction_u(a, b), w = via_offset_direction_w(a, b);
    EXPECT_DOUBLE_EQ(w.x(), -u.x());
    EXPECT_DOUBLE_EQ(w.y(), u.y());
    EXPECT_DOUBLE_EQ(w.z(), u.z());
  }
  // u(α, β): α > 0 turns right, β > 0 up.
  EXPECT_LE((spherical_direction_u(90 * kDeg, 0) - Vec3(0, -1, 0)).norm(), 1e-15);
  EXPECT_LE((spherical_direction_u(0, 90 * kDeg) - Vec3(0, 0, 1)).norm(), 1e-15);
}

TEST(BackOff, BlendedPosturesInterpolateJointWise) {
  const ArmHandModel model{Config{}};
  JointVector touching = model.start_posture(), free = model.start_posture();
  touching[kShoulderFlex] = 0.5;
  touching[kIndexMcp] = 0.4;
  EXPECT_EQ(blend_postures(touching, free, 0.0), touching);
  EXPECT_EQ(blend_postures(touching, free, 1.0), free);
  const JointVector half = blend_postures(touching, free, 0.5);
  EXPECT_DOUBLE_EQ(half[kShoulderFlex], 0.25);
  EXPECT_DOUBLE_EQ(half[kIndexMcp], 0.2);
}

}  // namespace
}  // namespace ilgm::sim
