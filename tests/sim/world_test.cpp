// One whole grasp attempt (MODEL.md §4 steps 3–10): a stable power grasp exists on the SE1
// sphere and is found by scanning plans; failures happen for the stated reasons; no contact is
// missed between closing steps; attempts are reproducible; joint limits hold.
#include "ilgm/sim/world.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <optional>

#include "ilgm/core/error.hpp"
#include "ilgm/core/rng.hpp"

namespace ilgm::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;

/// A random plan over the ranges of the H and R layers of MODEL.md §5.1 (radius fixed at the
/// single-unit value), v in [0, 1].
struct Plan {
  HandPositionPlan h;
  WristPlan r;
  double v = 0.5;
};
Plan random_plan(const Config& c, Rng& rng) {
  Plan p;
  p.h.azimuth_rad = rng.uniform(c.hand_locMER_range_deg[0], c.hand_locMER_range_deg[1]) * kDeg;
  p.h.elevation_rad = rng.uniform(c.hand_locPAR_range_deg[0], c.hand_locPAR_range_deg[1]) * kDeg;
  p.h.radius_mu = c.hand_locRAD_single;
  p.r.bank_rad = rng.uniform(c.hand_rotBANK_range_deg[1], c.hand_rotBANK_range_deg[0]) * kDeg;
  p.r.pitch_rad = rng.uniform(c.hand_rotPITCH_range_deg[0], c.hand_rotPITCH_range_deg[1]) * kDeg;
  p.r.heading_rad = 0.0;
  p.v = rng.uniform01();
  return p;
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

TEST(GraspWorld, ScanFindsAStablePowerGraspOnTheSphere) {
  const Config c = preset("SE1b");
  const WorldModel model(c);
  GraspWorld world(model);
  AttemptTrace trace;
  world.set_trace(&trace);
  Rng rng(11);
  int attempts = 0;
  std::optional<AttemptResult> found;
  Plan plan;
  // Azimuth × elevation of the via point, bank × pitch of the wrist (degrees).
  for (double el = -60; el <= 60 && !found; el += 30) {
    for (double az = -30; az <= 90 && !found; az += 30) {
      plan.h = HandPositionPlan{az * kDeg, el * kDeg, c.hand_locRAD_single};
      if (!world.reach_via_point(plan.h)) continue;
      for (double bank = 10; bank >= -180 && !found; bank -= 19) {
        for (double pitch = -90; pitch <= 90 && !found; pitch += 18) {
          plan.r = WristPlan{bank * kDeg, pitch * kDeg, 0.0};
          ++attempts;
          const AttemptResult r = world.grasp(plan.r, plan.v, rng);
          if (r.outcome == Outcome::kSuccess && r.grasp_type == GraspType::kPower) found = r;
        }
      }
    }
  }
  ASSERT_TRUE(found.has_value()) << "no power grasp in " << attempts << " attempts";
  const AttemptResult& r = *found;
  EXPECT_LT(r.E, c.costThreshold);
  EXPECT_DOUBLE_EQ(r.reward, c.reward_base - r.E);
  EXPECT_TRUE(r.palm_contact);
  EXPECT_GE(r.n_contacts, 4);  // palm plus at least 3 fingers
  // The trace describes the same grasp: its contact list classifies as power, the fingers
  // touching belong to at least 3 fingers, and the posture is within the limits.
  EXPECT_EQ(classify_grasp(trace.contacts), GraspType::kPower);
  EXPECT_EQ(trace.evaluation.outcome, Outcome::kSuccess);
  EXPECT_TRUE(trace.contact);
  EXPECT_TRUE(model.arm().within_limits(r.final_joints));
  // E of the final posture's contact list, recomputed from scratch, is a stable grasp too.
  const HandPose pose = hand_pose(model.arm(), r.final_joints);
  ContactData data(model.contact());
  data.set_object_pose(world.object_pose());
  const ContactList list = contact_list(model.contact(), data, pose);
  EXPECT_EQ(list.count, r.n_contacts);
  Config det = c;
  det.force_search = "deterministic";
  Rng unused(1);
  const StabilityResult s = minimize_stability_cost(make_stability_model(det), list,
                                                    world.object_pose().p_centre_W, unused);
  EXPECT_LE(s.cost.E, r.E + 1e-9);  // the global minimum is never above the stochastic result
}

TEST(GraspWorld, ViaPointOutOfReachFailsReach1) {
  const Config c = preset("SE1b");
  const WorldModel model(c);
  GraspWorld world(model);
  AttemptTrace trace;
  world.set_trace(&trace);
  // Azimuth 180°: the via point lies beyond the object, 400 mu farther from the shoulder,
  // outside the arm's reach (upper arm + forearm = 1500 mu).
  const HandPositionPlan beyond{M_PI, 0.0, 400.0};
  const Vec3 t1 = via_point_W(world.object_pose().p_centre_W, beyond.azimuth_rad,
                              beyond.elevation_rad, beyond.radius_mu);
  ASSERT_GT(t1.norm(), c.upper_arm_length + c.forearm_length);
  EXPECT_FALSE(world.reach_via_point(beyond));
  EXPECT_FALSE(trace.reach1.converged);
  EXPECT_GT(trace.reach1.residual_mu, c.ik_tolerance);
  EXPECT_DOUBLE_EQ(model.reach_fail_reward(), c.reach_fail_factor * c.negReinforcement);
  Rng rng(1);
  EXPECT_THROW(world.grasp(WristPlan{}, 0.5, rng), RunError);  // no via posture to start from
}

TEST(GraspWorld, ObjectBehindThePalmIsReportedAsSuch) {
  const Config c = preset("SE1b");
  const WorldModel model(c);
  GraspWorld world(model);
  Rng plans(5), rng(6);
  int checked = 0;
  for (int i = 0; i < 400 && checked < 5; ++i) {
    const Plan p = random_plan(c, plans);
    if (!world.reach_via_point(p.h)) continue;
    const AttemptResult r = world.grasp(p.r, p.v, rng);
    if (r.outcome != Outcome::kObjectBehindPalm) continue;
    // The reason holds at the final posture: the object centre is behind the palm plane.
    const PalmPose palm = hand_pose(model.arm(), r.final_joints).palm;
    EXPECT_LT((world.object_pose().p_centre_W - palm.p_centre_W).dot(palm.n_palmar_W), 0.0);
    EXPECT_TRUE(std::isnan(r.E));
    EXPECT_DOUBLE_EQ(r.reward, c.negReinforcement);
    ++checked;
  }
  EXPECT_EQ(checked, 5);
}

/// Distance from point c to the segment a–b.
double point_segment_distance(const Vec3& c, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const double t = std::clamp((c - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (a + t * ab - c).norm();
}

/// Whether the hand at q is inside a sphere (centre o, radius R) beyond touching: some phalanx
/// axis, or the palm's mid-plane rectangle (over the wrist and the index and little knuckles,
/// along d and r), comes nearer to o than R. Independent of the engine's distance code.
bool hand_inside_sphere(const ArmHandModel& arm, const JointVector& q, const Vec3& o, double R) {
  const HandPose hand = hand_pose(arm, q);
  for (const SegmentPose& s : hand.segments) {
    if (point_segment_distance(o, s.p_start_W, s.p_end_W) < R) return true;
  }
  const PalmPose& p = hand.palm;
  double d_lo = 1e300, d_hi = -1e300, r_lo = 1e300, r_hi = -1e300;
  for (const Vec3& corner : {p.p_wrist_W, p.p_index_knuckle_W, p.p_little_knuckle_W}) {
    const Vec3 rel = corner - p.p_centre_W;
    d_lo = std::min(d_lo, rel.dot(p.u_distal_W));
    d_hi = std::max(d_hi, rel.dot(p.u_distal_W));
    r_lo = std::min(r_lo, rel.dot(p.u_radial_W));
    r_hi = std::max(r_hi, rel.dot(p.u_radial_W));
  }
  const Vec3 rel = o - p.p_centre_W;  // nearest point of the rectangle, in closed form
  const double dd = std::clamp(rel.dot(p.u_distal_W), d_lo, d_hi);
  const double rr = std::clamp(rel.dot(p.u_radial_W), r_lo, r_hi);
  return (p.p_centre_W + dd * p.u_distal_W + rr * p.u_radial_W - o).norm() < R;
}

/// Random SE1a attempts with via points over the whole H radius range 100..400 mu around the
/// sphere of radius 110: the nearest ones start with the hand inside the sphere.
struct InsideCounts {
  int inside = 0, retreated = 0, touching_only = 0, attempts = 0;
};
InsideCounts run_inside_cases(const std::string& via_inside) {
  Config c = preset("SE1a");
  c.via_inside = via_inside;
  const WorldModel model(c);
  GraspWorld world(model);
  AttemptTrace trace;
  world.set_trace(&trace);
  Rng plans(3), rng(4);
  InsideCounts n;
  for (int i = 0; i < 600; ++i) {
    Plan p = random_plan(c, plans);
    p.h.radius_mu = plans.uniform(c.hand_locRAD_range[0], c.hand_locRAD_range[1]);
    if (!world.reach_via_point(p.h)) continue;
    ++n.attempts;
    const AttemptResult r = world.grasp(std::nullopt, p.v, rng);  // SE1a: automatic orientation
    const Vec3 o = world.object_pose().p_centre_W;
    const bool began_inside = hand_inside_sphere(model.arm(), trace.q_via, o, c.sphere_radius);
    EXPECT_EQ(began_inside, trace.via_inside_depth_mu > 0.0) << i;
    if (r.outcome == Outcome::kHandInObject) {
      ++n.inside;
      EXPECT_TRUE(began_inside) << i;
      EXPECT_FALSE(trace.retreat_succeeded);
      EXPECT_EQ(trace.enclose_steps, 0);  // never an enclosure from inside the object
      EXPECT_TRUE(std::isnan(r.E));
      EXPECT_DOUBLE_EQ(r.reward, c.negReinforcement);
      EXPECT_EQ(r.n_contacts, 0);
      if (via_inside == "fail") {
        EXPECT_TRUE(r.final_joints == trace.q_via);
      }
    } else if (began_inside) {
      // retreated until free, then approached as usual: never enclosed from inside
      ++n.retreated;
      EXPECT_EQ(via_inside, "retreat");
      EXPECT_TRUE(trace.retreat_succeeded);
      EXPECT_GT(trace.retreat_steps, 0);
      EXPECT_FALSE(trace.contact_at_via_point);
      EXPECT_FALSE(hand_inside_sphere(model.arm(), trace.q_stop, o, c.sphere_radius)) << i;
    } else if (trace.contact_at_via_point) {
      ++n.touching_only;  // touching but outside: the enclosure starts at the via point
      EXPECT_EQ(trace.retreat_steps, 0);
    }
  }
  return n;
}

TEST(GraspWorld, HandInsideTheObjectAtTheViaPointFailsWhenToldTo) {
  const InsideCounts n = run_inside_cases("fail");
  // Both cases are common in SE1a (255 and 32 of these attempts), so both checks ran.
  EXPECT_GE(n.inside, 20);
  EXPECT_GE(n.touching_only, 5);
  EXPECT_EQ(n.retreated, 0);
  EXPECT_STREQ(outcome_name(Outcome::kHandInObject), "hand_in_object");
}

TEST(GraspWorld, HandInsideTheObjectAtTheViaPointRetreatsUntilFree) {
  const InsideCounts fail = run_inside_cases("fail");
  const InsideCounts n = run_inside_cases("retreat");  // the default
  EXPECT_EQ(preset("SE1a").via_inside, "retreat");
  EXPECT_EQ(n.attempts, fail.attempts);  // the same plans
  EXPECT_EQ(n.inside + n.retreated, fail.inside);
  EXPECT_GE(n.retreated, 20);
  EXPECT_LT(n.inside, n.retreated / 4);  // the retreat almost always frees the hand
}

TEST(GraspWorld, NoApproachBudgetMeansNoContact) {
  Config c = preset("SE1b");
  c.reach2_max_iter = 1;  // one approach step from 700 mu away cannot reach the sphere
  const WorldModel model(c);
  GraspWorld world(model);
  AttemptTrace trace;
  world.set_trace(&trace);
  Rng rng(1);
  ASSERT_TRUE(world.reach_via_point(HandPositionPlan{0.0, 0.0, 700.0}));
  const AttemptResult r = world.grasp(WristPlan{-90 * kDeg, 0.0, 0.0}, 0.5, rng);
  ASSERT_FALSE(trace.contact_at_via_point);
  EXPECT_EQ(r.outcome, Outcome::kNoContact);
  EXPECT_DOUBLE_EQ(r.reward, c.negReinforcement);
  EXPECT_EQ(trace.approach_steps, c.reach2_max_iter);
  EXPECT_EQ(trace.approach_end, ReachStatus::kBudgetExhausted);
}

// After every enclosure (sub)step no phalanx that was outside the object at the start of the
// enclosure penetrates it by more than its radius (+ the contact tolerance): a touch is never
// stepped over. Checked on the default geometry and with a 4× coarser closing step, where the
// subdivision has to act.
void check_no_missed_contacts(const char* preset_name, double enclose_step,
                              bool expect_subdivision) {
  Config c = preset(preset_name);
  c.enclose_step = enclose_step;
  const WorldModel model(c);
  GraspWorld world(model);
  AttemptTrace trace;
  world.set_trace(&trace);
  Rng plans(21), rng(22);
  int enclosures = 0, subdivided = 0;
  for (int i = 0; i < 300; ++i) {
    const Plan p = random_plan(c, plans);
    if (!world.reach_via_point(p.h)) continue;
    world.grasp(p.r, p.v, rng);
    if (!trace.contact) continue;
    ++enclosures;
    if (trace.enclose_substeps > 0) ++subdivided;
    EXPECT_LE(trace.max_enclosure_penetration_mu, c.phalanx_radius + c.contact_tolerance)
        << preset_name << " attempt " << i;
  }
  EXPECT_GT(enclosures, 100);
  if (expect_subdivision) {
    EXPECT_GT(subdivided, 0);
  }
}

TEST(GraspWorld, NoContactMissedBetweenClosingSteps) {
  check_no_missed_contacts("SE1b", 0.15, false);
  check_no_missed_contacts("SE3b", 0.15, false);
  check_no_missed_contacts("SE1b", 0.6, true);
}

TEST(GraspWorld, SamePlanAndSeedGiveBitIdenticalResults) {
  for (const char* name : {"SE1a", "SE1b", "SE3b"}) {
    const Config c = preset(name);
    const WorldModel model(c);
    GraspWorld a(model), b(model);
    Rng plans(31);
    for (int i = 0; i < 60; ++i) {
      const Plan p = random_plan(c, plans);
      const bool ra = a.reach_via_point(p.h);
      // Another reach in between must not change the next one (reach 1 starts from the start
      // posture every time).
      b.reach_via_point(random_plan(c, plans).h);
      ASSERT_EQ(ra, b.reach_via_point(p.h));
      for (int j = 0; j < kNumJoints; ++j)
        ASSERT_TRUE(same_bits(a.via_posture()[j], b.via_posture()[j]));
      if (!ra) continue;
      std::optional<WristPlan> wrist;
      if (!c.auto_hand_orientation) wrist = p.r;
      Rng ga(1000 + i), gb(1000 + i);
      const AttemptResult x = a.grasp(wrist, p.v, ga);
      const AttemptResult y = b.grasp(wrist, p.v, gb);
      EXPECT_EQ(x.outcome, y.outcome);
      EXPECT_TRUE(same_bits(x.E, y.E) || (std::isnan(x.E) && std::isnan(y.E)));
      EXPECT_TRUE(same_bits(x.reward, y.reward));
      EXPECT_EQ(x.n_contacts, y.n_contacts);
      EXPECT_EQ(x.palm_contact, y.palm_contact);
      EXPECT_EQ(x.grasp_type, y.grasp_type);
      for (int j = 0; j < kNumJoints; ++j)
        EXPECT_TRUE(same_bits(x.final_joints[j], y.final_joints[j]));
      // The same world repeats itself too.
      ASSERT_TRUE(a.reach_via_point(p.h));
      Rng gc(1000 + i);
      const AttemptResult z = a.grasp(wrist, p.v, gc);
      EXPECT_TRUE(same_bits(x.reward, z.reward));
      for (int j = 0; j < kNumJoints; ++j)
        EXPECT_TRUE(same_bits(x.final_joints[j], z.final_joints[j]));
    }
  }
}

TEST(GraspWorld, FinalPosturesStayWithinTheJointLimits) {
  for (const char* name : {"SE1a", "SE1b", "SE2", "SE3a", "SE4"}) {
    const Config c = preset(name);
    const WorldModel model(c);
    GraspWorld world(model);
    Rng plans(41), rng(42);
    for (int i = 0; i < 200; ++i) {
      Plan p = random_plan(c, plans);
      // Wrist plans beyond the limits are clipped (MODEL.md §4.5).
      p.r.heading_rad = plans.uniform(-90 * kDeg, 90 * kDeg);
      if (!world.reach_via_point(p.h)) continue;
      ASSERT_TRUE(model.arm().within_limits(world.via_posture()));
      std::optional<WristPlan> wrist;
      if (!c.auto_hand_orientation) wrist = p.r;
      const AttemptResult r = world.grasp(wrist, p.v, rng);
      EXPECT_TRUE(model.arm().within_limits(r.final_joints)) << name << " attempt " << i;
    }
  }
}

TEST(GraspWorld, RegraspClosesAgainFromTheLastGraspAndEvaluatesAgain) {
  Config c = preset("SE1b");
  c.force_search = "deterministic";  // the same contacts give the same E
  const WorldModel model(c);
  GraspWorld world(model);
  Rng rng(3), plans(4);
  EXPECT_THROW(world.regrasp(rng), RunError);  // nothing enclosed yet
  int touched_grasps = 0;
  for (int i = 0; i < 400 && touched_grasps < 20; ++i) {
    HandPositionPlan h{plans.uniform(-0.5, 1.5), plans.uniform(-1.0, 1.0), 400.0};
    WristPlan r{plans.uniform(-3.1, 0.1), plans.uniform(-1.5, 1.5), 0.0};
    if (!world.reach_via_point(h)) continue;
    const AttemptResult first = world.grasp(r, plans.uniform01(), rng);
    if (!touched(first.outcome)) {
      EXPECT_THROW(world.regrasp(rng), RunError) << "no enclosure to repeat";
      continue;
    }
    ++touched_grasps;
    const AttemptResult again = world.regrasp(rng);
    // The arm and wrist stay; fingers that touched stay blocked where they were.
    for (int j = 0; j < kThumbCmcFlex; ++j) EXPECT_EQ(again.final_joints[j], first.final_joints[j]);
    for (int j = kThumbCmcFlex; j < kNumJoints; ++j) {
      EXPECT_GE(again.final_joints[j], first.final_joints[j] - 1e-12);
    }
    if (again.final_joints == first.final_joints) {
      EXPECT_EQ(again.outcome, first.outcome);
      EXPECT_EQ(again.n_contacts, first.n_contacts);
      EXPECT_TRUE(std::isnan(first.E) ? std::isnan(again.E) : again.E == first.E);
    }
  }
  EXPECT_EQ(touched_grasps, 20);
}

// regrasp() re-encloses an unchanged grasp once and then reuses it; a traced world re-encloses
// on every call. Both must give the same repeats, bit for bit, under the stochastic search.
TEST(GraspWorld, RegraspOfASettledEnclosureEqualsEnclosingAgainEveryTime) {
  const Config c = preset("SE1b");
  const WorldModel model(c);
  GraspWorld cached(model), traced(model);
  AttemptTrace trace;
  traced.set_trace(&trace);
  Rng rng_cached(8), rng_traced(8), plans(9);
  int touched_grasps = 0;
  for (int i = 0; i < 600 && touched_grasps < 15; ++i) {
    HandPositionPlan h{plans.uniform(-0.5, 1.5), plans.uniform(-1.0, 1.0), 400.0};
    WristPlan r{plans.uniform(-3.1, 0.1), plans.uniform(-1.5, 1.5), 0.0};
    const double v = plans.uniform01();
    const bool reached = cached.reach_via_point(h);
    ASSERT_EQ(traced.reach_via_point(h), reached);
    if (!reached) continue;
    const AttemptResult first = cached.grasp(r, v, rng_cached);
    ASSERT_EQ(traced.grasp(r, v, rng_traced).reward, first.reward);
    if (!touched(first.outcome)) continue;
    ++touched_grasps;
    for (int k = 0; k < 29; ++k) {
      const AttemptResult a = cached.regrasp(rng_cached), b = traced.regrasp(rng_traced);
      EXPECT_EQ(a.outcome, b.outcome) << "grasp " << i << " repeat " << k;
      EXPECT_EQ(a.reward, b.reward) << "grasp " << i << " repeat " << k;
      EXPECT_EQ(a.final_joints, b.final_joints) << "grasp " << i << " repeat " << k;
    }
    EXPECT_EQ(rng_cached.next_u64(), rng_traced.next_u64()) << "grasp " << i;
  }
  EXPECT_EQ(touched_grasps, 15);
}

// A repeat of a grasp that no force magnitudes make stable fails without a search (and draws
// no random number); one that could be stable is searched again.
TEST(GraspWorld, RegraspSkipsTheSearchOnlyWhereNoMagnitudesAreStable) {
  const Config c = preset("SE1b");  // stochastic force search
  const WorldModel model(c);
  GraspWorld world(model);
  Rng rng(5), plans(6);
  int hopeless = 0, searched = 0;
  for (int i = 0; i < 3000 && (hopeless < 10 || searched < 10); ++i) {
    HandPositionPlan h{plans.uniform(-0.5, 1.5), plans.uniform(-1.0, 1.0), 400.0};
    WristPlan r{plans.uniform(-3.1, 0.1), plans.uniform(-1.5, 1.5), 0.0};
    if (!world.reach_via_point(h)) continue;
    const AttemptResult first = world.grasp(r, plans.uniform01(), rng);
    if (first.outcome != Outcome::kSuccess && first.outcome != Outcome::kUnstable) continue;
    Rng before = rng;
    const AttemptResult again = world.regrasp(rng);
    if (again.final_joints != first.final_joints) continue;  // the fingers moved: a new grasp
    const bool drew = rng.next_u64() != before.next_u64();
    if (!drew) {
      ++hopeless;
      EXPECT_EQ(again.outcome, Outcome::kUnstable);
      EXPECT_EQ(again.reward, c.negReinforcement);
      EXPECT_GE(again.E, c.costThreshold);
      EXPECT_LE(again.E, first.E + 1e-9);  // the minimum, never above what the search found
    } else {
      ++searched;
    }
  }
  EXPECT_GE(hopeless, 10);
  EXPECT_GE(searched, 10);
}

TEST(GraspWorld, RejectsUnsupportedSwitches) {
  Config c = preset("SE1b");
  c.Reach2Target = "PINKY9";
  EXPECT_THROW(WorldModel{c}, InputError);
}

TEST(GraspWorld, EnclosureRatesComeFromTheConfig) {
  const Config c = preset("SE1b");
  const WorldModel model(c);
  const JointVector& d = model.enclose_step_rad();
  for (int j = 0; j < kThumbCmcFlex; ++j) EXPECT_EQ(d[j], 0.0);
  EXPECT_DOUBLE_EQ(d[kThumbCmcFlex], c.enclose_rates_thumb[0] * c.enclose_step);
  EXPECT_DOUBLE_EQ(d[kIndexMcp], c.enclose_rates_index[0] * c.enclose_step);
  EXPECT_DOUBLE_EQ(d[kLittleDistal], c.enclose_rates_other[1] * c.enclose_step);
}

}  // namespace
}  // namespace ilgm::sim
