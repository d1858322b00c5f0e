// Hand–object contacts: capsules and the palm slab against every object at hand-computed poses,
// the analytic engine against FCL, the per-step touch mask, and the contact list of §4.8.
#include <gtest/gtest.h>

#include <fcl/geometry/shape/capsule.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/collision_object.h>
#include <fcl/narrowphase/distance.h>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <thread>
#include <vector>

#include "hand_fixture.hpp"
#include "ilgm/core/rng.hpp"
#include "ilgm/sim/contact.hpp"
#include "ilgm/sim/stability.hpp"

namespace ilgm::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

Config config_for(const std::string& object) {
  Config c;
  c.object = object;
  return c;
}

struct World {
  ContactModel model;
  ContactData data;
  World(const std::string& object, double tilt_rad = 0.0,
        ContactEngine engine = ContactEngine::kAnalytic)
      : World(config_for(object), tilt_rad, engine) {}
  World(const Config& config, double tilt_rad = 0.0,
        ContactEngine engine = ContactEngine::kAnalytic)
      : model(make_contact_model(config, engine)), data(model) {
    Condition cond;  // default centre: 1300 mu at elevation −20°
    cond.elevation_rad = -20 * kPi / 180;
    cond.tilt_rad = tilt_rad;
    data.set_object_pose(place_object(model.object, cond));
  }
  const Vec3& o() const { return data.object_pose().p_centre_W; }
  PartProximity capsule(const Vec3& a, const Vec3& b) {
    SegmentPose s;
    s.p_start_W = a;
    s.p_end_W = b;
    return capsule_proximity(model, data, kIndexDistalSeg, s);
  }
};

Vec3 random_vec(Rng& rng, double half) {
  return Vec3(rng.uniform(-half, half), rng.uniform(-half, half), rng.uniform(-half, half));
}
Vec3 random_unit(Rng& rng) {
  Vec3 v;
  do v = random_vec(rng, 1.0);
  while (v.norm() < 0.1 || v.norm() > 1.0);
  return v.normalized();
}

// ---- capsules at hand-computed poses --------------------------------------------------------

TEST(Capsule, SphereKnownDistances) {
  World w("sphere");
  const double r = w.model.phalanx_radius_mu, R = 110;
  for (double gap : {0.5, 2.0, -5.0}) {
    const Vec3 c = w.o() + Vec3(0, 0, R + r + gap);
    const PartProximity p = w.capsule(c - Vec3(40, 0, 0), c + Vec3(40, 0, 0));
    EXPECT_NEAR(p.distance_mu, gap, 1e-9);
    EXPECT_EQ(p.touching, gap <= w.model.contact_tolerance_mu);
    EXPECT_TRUE(p.p_surface_W.isApprox(w.o() + Vec3(0, 0, R), 1e-12));
    EXPECT_TRUE(p.n_outward_W.isApprox(Vec3::UnitZ(), 1e-12));
  }
}

TEST(Capsule, RodKnownDistances) {
  World w("cylinder");  // tilt 0: axis along y, radius 100, half length 350
  const double r = w.model.phalanx_radius_mu;
  // Across the rod, above it.
  Vec3 c = w.o() + Vec3(0, 100, 100 + r + 0.7);
  PartProximity p = w.capsule(c - Vec3(50, 0, 0), c + Vec3(50, 0, 0));
  EXPECT_NEAR(p.distance_mu, 0.7, 1e-9);
  EXPECT_TRUE(p.touching);
  EXPECT_TRUE(p.n_outward_W.isApprox(Vec3::UnitZ(), 1e-9));
  // Beyond the left end cap, pointing forward.
  c = w.o() + Vec3(0, 350 + r + 3, 20);
  p = w.capsule(c - Vec3(50, 0, 0), c + Vec3(50, 0, 0));
  EXPECT_NEAR(p.distance_mu, 3, 1e-9);
  EXPECT_FALSE(p.touching);
  EXPECT_TRUE(p.n_outward_W.isApprox(Vec3::UnitY(), 1e-9));
  // Tilted 90°: the rod stands vertical, the same capsule is now beside it.
  World up("cylinder", kPi / 2);
  c = up.o() + Vec3(100 + r + 0.25, 0, 0);
  p = up.capsule(c - Vec3(0, 30, 0), c + Vec3(0, 30, 0));
  EXPECT_NEAR(p.distance_mu, 0.25, 1e-9);
  EXPECT_TRUE(p.n_outward_W.isApprox(Vec3::UnitX(), 1e-9));
}

TEST(Capsule, CoinPlateCubeKnownDistances) {
  const double r = 16;
  World coin("coin");  // lying flat, thickness 50
  Vec3 c = coin.o() + Vec3(10, 0, 25 + r + 0.9);
  PartProximity p = coin.capsule(c - Vec3(0, 30, 0), c + Vec3(0, 30, 0));
  EXPECT_NEAR(p.distance_mu, 0.9, 1e-9);
  EXPECT_TRUE(p.touching);
  // Plate 150 × 150 × 30: a capsule along y beside its top-forward edge, offset (12, 16) and
  // (9, 12) from the edge: distances 20 − 16 = 4 and 15 − 16 = −1.
  World plate("plate");
  c = plate.o() + Vec3(75 + 12, 0, 15 + 16);
  p = plate.capsule(c - Vec3(0, 40, 0), c + Vec3(0, 40, 0));
  EXPECT_NEAR(p.distance_mu, 4, 1e-9);
  EXPECT_FALSE(p.touching);
  EXPECT_TRUE(p.n_outward_W.isApprox(Vec3(0.6, 0, 0.8), 1e-9));
  c = plate.o() + Vec3(75 + 9, 0, 15 + 12);
  p = plate.capsule(c - Vec3(0, 40, 0), c + Vec3(0, 40, 0));
  EXPECT_NEAR(p.distance_mu, -1, 1e-9);
  EXPECT_TRUE(p.touching);
  // Cube side 66: a capsule pointing away from a corner along the diagonal, its end 0.4 away.
  World cube("cube");
  const Vec3 diag = Vec3(1, 1, 1).normalized();
  const Vec3 corner = cube.o() + Vec3(33, 33, 33);
  p = cube.capsule(corner + (r + 0.4) * diag, corner + (r + 60) * diag);
  EXPECT_NEAR(p.distance_mu, 0.4, 1e-9);
  EXPECT_TRUE(p.touching);
  EXPECT_TRUE(p.n_outward_W.isApprox(diag, 1e-9));
  EXPECT_TRUE(p.p_surface_W.isApprox(corner, 1e-12));
}

// ---- the analytic engine against FCL --------------------------------------------------------

// Random capsules around every object (tilted): distances agree with FCL's signed distance, and
// for separated capsules the analytic normal agrees with FCL's nearest-point direction.
TEST(Capsule, AnalyticAgreesWithFcl) {
  Rng rng(21);
  const double r = 16;
  for (const char* name : {"sphere", "cylinder", "coin", "plate", "cube"}) {
    World analytic(name, 0.5);
    World fcl_world(name, 0.5, ContactEngine::kFcl);
    int separated = 0;
    double worst_distance = 0, worst_normal = 0;
    for (int k = 0; k < 300; ++k) {
      const Vec3 a = analytic.o() + random_vec(rng, analytic.model.object.bounding_radius_mu + 60);
      const Vec3 b = a + 80 * random_unit(rng);
      const PartProximity pa = analytic.capsule(a, b);
      const PartProximity pf = fcl_world.capsule(a, b);
      if (pa.distance_mu < -2.0) continue;  // deep penetration: FCL's EPA is coarse there
      worst_distance = std::max(worst_distance, std::abs(pa.distance_mu - pf.distance_mu));
      if (pa.distance_mu > 1.0) {
        ++separated;
        // FCL's nearest points, directly.
        fcl::DistanceRequestd req(true, true);
        fcl::DistanceResultd res;
        auto cap = std::make_shared<fcl::Capsuled>(r, (b - a).norm());
        fcl::CollisionObjectd co(cap);
        co.setTransform(Eigen::Quaterniond::FromTwoVectors(Vec3::UnitZ(), (b - a).normalized())
                            .toRotationMatrix(),
                        0.5 * (a + b));
        fcl::CollisionObjectd obj(make_fcl_geometry(analytic.model.object));
        obj.setTransform(analytic.data.object_pose().R_WO, analytic.o());
        fcl::distance(&co, &obj, req, res);
        const Vec3 n_fcl = (res.nearest_points[0] - res.nearest_points[1]).normalized();
        worst_normal = std::max(worst_normal, (n_fcl - pa.n_outward_W).norm());
        // FCL's object point is a nearest point too (it need not be the same one where the
        // capsule lies parallel to a face): on the surface, at the same distance from the axis.
        const Vec3 q = res.nearest_points[1];
        EXPECT_NEAR(signed_distance(analytic.model.object, analytic.data.object_pose(), q), 0,
                    1e-3);
        const Vec3 e = b - a;
        const Vec3 axis_point = a + std::clamp((q - a).dot(e) / e.squaredNorm(), 0.0, 1.0) * e;
        EXPECT_NEAR((q - axis_point).norm() - r, pa.distance_mu, 1e-3) << name;
      }
    }
    EXPECT_GT(separated, 50) << name;
    EXPECT_LT(worst_distance, 1e-3) << name;
    EXPECT_LT(worst_normal, 5e-3) << name;  // FCL's nearest points come from GJK (tol 1e-6)
    std::printf("%-8s worst |d_analytic - d_fcl| = %.2e mu, worst |n_analytic - n_fcl| = %.2e\n",
                name, worst_distance, worst_normal);
  }
}

// Penetrating capsules: FCL's contact normal (fcl::collide) agrees with the analytic one.
TEST(Capsule, PenetrationNormalAgreesWithFclCollide) {
  World w("cylinder", 0.3);
  const Vec3 axis = w.data.object_pose().R_WO * Vec3::UnitZ();
  const Vec3 side = axis.cross(Vec3::UnitX()).normalized();
  // A capsule parallel to the rod's axis, sunk 3 mu into its side.
  const Vec3 c = w.o() + (100 + 16 - 3) * side;
  const Vec3 a = c - 40 * axis, b = c + 40 * axis;
  const PartProximity p = w.capsule(a, b);
  EXPECT_NEAR(p.distance_mu, -3, 1e-9);
  EXPECT_TRUE(p.n_outward_W.isApprox(side, 1e-9));
  auto cap = std::make_shared<fcl::Capsuled>(16, 80);
  fcl::CollisionObjectd co(cap);
  co.setTransform(Eigen::Quaterniond::FromTwoVectors(Vec3::UnitZ(), axis).toRotationMatrix(), c);
  fcl::CollisionObjectd obj(make_fcl_geometry(w.model.object));
  obj.setTransform(w.data.object_pose().R_WO, w.o());
  fcl::CollisionRequestd req(1, true);
  fcl::CollisionResultd res;
  ASSERT_GT(fcl::collide(&obj, &co, req, res), 0u);
  // FCL's normal points from the first object (the rod) to the second (the capsule).
  EXPECT_GT(res.getContact(0).normal.dot(p.n_outward_W), 1 - 1e-3);
  EXPECT_NEAR(res.getContact(0).penetration_depth, 3, 1e-2);
}

// ---- hand topology and the per-step query ---------------------------------------------------

TEST(TouchMask, DistalChainsAndBlocking) {
  EXPECT_EQ(distal_chain_mask(kThumbMetacarpal),
            part_bit(kThumbMetacarpal) | part_bit(kThumbProximal) | part_bit(kThumbDistal));
  EXPECT_EQ(distal_chain_mask(kThumbDistal), part_bit(kThumbDistal));
  EXPECT_EQ(distal_chain_mask(kIndexProximal),
            part_bit(kIndexProximal) | part_bit(kIndexDistalSeg));
  EXPECT_EQ(distal_chain_mask(kLittleDistalSeg), part_bit(kLittleDistalSeg));
  EXPECT_EQ(blocking_mask(kThumbCmcAbd), distal_chain_mask(kThumbMetacarpal));
  EXPECT_EQ(blocking_mask(kThumbMcp), distal_chain_mask(kThumbProximal));
  EXPECT_EQ(blocking_mask(kRingMcp), distal_chain_mask(kRingProximal));
  EXPECT_EQ(blocking_mask(kMiddleDistal), part_bit(kMiddleDistalSeg));
  // Every segment is in exactly one finger's chain from its first segment.
  TouchMask all = 0;
  for (Segment s :
       {kThumbMetacarpal, kIndexProximal, kMiddleProximal, kRingProximal, kLittleProximal}) {
    EXPECT_EQ(all & distal_chain_mask(s), 0u);
    all |= distal_chain_mask(s);
  }
  EXPECT_EQ(all, kAllSegmentsMask);
  EXPECT_THROW(segment_of_joint(kElbow), InternalError);
}

/// A flat hand (palm down) whose palmar face is `gap` above the top of the object's bounding
/// sphere, its palm centre over the object centre.
HandPose hand_over(const World& w, double gap, const test::FingerAngles& q = {}) {
  Config c;
  const HandPose probe = test::make_hand(c, Vec3::Zero(), test::palm_down());
  const Vec3 centre_offset = probe.palm.p_centre_W;  // palm centre relative to the wrist
  const Vec3 palm_centre =
      w.o() + Vec3(0, 0, w.model.object.bounding_radius_mu + w.model.palm_half_thickness_mu + gap);
  return test::make_hand(c, palm_centre - centre_offset, test::palm_down(), q);
}

// Both engines give the same mask on random hands near every object (skipping parts within
// 1e-3 mu of the tolerance, where FCL's GJK accuracy decides).
TEST(TouchMask, EnginesAgreeOnRandomHands) {
  Rng rng(31);
  Config c;
  for (const char* name : {"sphere", "cylinder", "coin", "plate", "cube"}) {
    World analytic(name, 0.7);
    World reference(name, 0.7, ContactEngine::kFcl);
    int touches = 0, compared = 0;
    for (int k = 0; k < 60; ++k) {
      const Mat3 R =
          Eigen::Quaterniond::FromTwoVectors(Vec3::UnitZ(), random_unit(rng)).toRotationMatrix() *
          test::palm_down();
      test::FingerAngles q;
      q.thumb = {rng.uniform(0, 1.5), rng.uniform(0, 1.5)};
      for (auto& f : q.fingers) f = {rng.uniform(0, 1.8), rng.uniform(0, 1.8)};
      const HandPose h = test::make_hand(
          c, analytic.o() + random_vec(rng, 150) - R * Vec3(100, 0, 0) + R.col(2) * -120.0, R, q);
      const TouchMask ma = touching_parts(analytic.model, analytic.data, h);
      const TouchMask mf = touching_parts(reference.model, reference.data, h);
      for (int s = 0; s <= kNumSegments; ++s) {
        const double d = s < kNumSegments
                             ? capsule_proximity(analytic.model, analytic.data,
                                                 static_cast<Segment>(s), h.segments[s])
                                   .distance_mu
                             : palm_proximity(reference.model, reference.data, h.palm).distance_mu;
        if (std::abs(d - analytic.model.contact_tolerance_mu) < 1e-3) continue;
        ++compared;
        touches += (ma >> s) & 1u;
        EXPECT_EQ((ma >> s) & 1u, (mf >> s) & 1u) << name << " part " << s << " d " << d;
        EXPECT_EQ(((ma >> s) & 1u) == 1u, d <= analytic.model.contact_tolerance_mu) << name << s;
      }
    }
    EXPECT_GT(touches, 20) << name;
    EXPECT_GT(compared, 600) << name;
  }
}

// The model is shared read-only; each learner (thread) owns its ContactData, FCL objects
// included. Two threads give the answers of one.
TEST(TouchMask, OneContactDataPerThreadSharesTheModel) {
  const World reference_world("cylinder", 0.4);
  const ContactModel& model = reference_world.model;
  const ObjectPose pose = reference_world.data.object_pose();
  Rng rng(41);
  Config c;
  std::vector<HandPose> hands;
  for (int k = 0; k < 40; ++k) {
    test::FingerAngles q;
    for (auto& f : q.fingers) f = {rng.uniform(0, 1.5), rng.uniform(0, 1.5)};
    hands.push_back(test::make_hand(c, pose.p_centre_W + random_vec(rng, 200) - Vec3(100, 0, -150),
                                    test::palm_down(), q));
  }
  auto run = [&](std::vector<TouchMask>& out) {
    ContactData data(model);
    data.set_object_pose(pose);
    for (const HandPose& h : hands) out.push_back(touching_parts(model, data, h));
  };
  std::vector<TouchMask> expected, a, b;
  run(expected);
  std::thread ta(run, std::ref(a)), tb(run, std::ref(b));
  ta.join();
  tb.join();
  EXPECT_EQ(a, expected);
  EXPECT_EQ(b, expected);
  int touching = 0;
  for (TouchMask m : expected) touching += m != 0;
  EXPECT_GT(touching, 5);
}

TEST(Palm, SlabSpansWristAndKnucklesAndTouchesFromAbove) {
  World w("sphere");
  const HandPose h = hand_over(w, 0.5);
  const OrientedBox slab = palm_slab(w.model, h.palm);
  // (r, d) extents: d from the wrist (0) to the index knuckle (156); r from −83 to 67.
  EXPECT_TRUE(slab.half_extents_mu.isApprox(Vec3(78, 75, 15)));
  EXPECT_TRUE(slab.R_WB.isUnitary(1e-12));
  EXPECT_NEAR(slab.R_WB.determinant(), 1.0, 1e-12);
  // The slab's palmar face is 0.5 above the sphere's top, and covers it.
  const PartProximity p = palm_proximity(w.model, w.data, h.palm);
  EXPECT_NEAR(p.distance_mu, 0.5, 1e-9);
  EXPECT_TRUE(p.touching);
  EXPECT_TRUE(p.n_outward_W.isApprox(Vec3::UnitZ(), 1e-9));
  EXPECT_EQ(touching_parts(w.model, w.data, h), part_bit(kPalm));  // flat fingers clear
  // 3 mu higher: not touching.
  EXPECT_EQ(touching_parts(w.model, w.data, hand_over(w, 3.0)), 0u);
}

// The palm slab's distance: the analytic bounds (converged) against FCL's box distance.
TEST(Palm, AnalyticDistanceAgreesWithFcl) {
  Rng rng(51);
  Config c;
  for (const char* name : {"sphere", "cylinder", "coin", "plate", "cube"}) {
    World analytic(name, 0.6);
    World reference(name, 0.6, ContactEngine::kFcl);
    int compared = 0;
    double worst = 0;
    for (int k = 0; k < 100; ++k) {
      const Mat3 R =
          Eigen::Quaterniond::FromTwoVectors(Vec3::UnitZ(), random_unit(rng)).toRotationMatrix() *
          test::palm_down();
      const HandPose h = test::make_hand(c, analytic.o() + random_vec(rng, 300), R);
      const PartProximity pa = palm_proximity(analytic.model, analytic.data, h.palm);
      const PartProximity pf = palm_proximity(reference.model, reference.data, h.palm);
      if (pf.distance_mu < 1.0) continue;
      ++compared;
      worst = std::max(worst, std::abs(pa.distance_mu - pf.distance_mu));
      EXPECT_NEAR(pa.distance_mu, pf.distance_mu, 1e-3) << name;
      EXPECT_NEAR(
          signed_distance(analytic.model.object, analytic.data.object_pose(), pa.p_surface_W), 0,
          1e-9);
    }
    EXPECT_GT(compared, 40) << name;
    std::printf("%-8s palm: worst |d_analytic - d_fcl| = %.2e mu\n", name, worst);
  }
}

TEST(Palm, RodDistanceAndCacheFollowsTheObject) {
  World w("cylinder");  // axis along y: the palm (facing down) lies across it
  const HandPose h = hand_over(w, 0.0);
  // The bounding sphere of the rod is much bigger than its radius: lift to the rod's top.
  HandPose low = h;
  const double drop = w.model.object.bounding_radius_mu - 100.0 - 0.5;
  auto shift = [&](HandPose& hp, const Vec3& v) {
    for (auto& s : hp.segments) {
      s.p_start_W += v;
      s.p_end_W += v;
      s.p_joint_W += v;
    }
    hp.palm.p_wrist_W += v;
    hp.palm.p_index_knuckle_W += v;
    hp.palm.p_little_knuckle_W += v;
    hp.palm.p_centre_W += v;
  };
  shift(low, Vec3(0, 0, -drop));
  const PartProximity p = palm_proximity(w.model, w.data, low.palm);
  EXPECT_NEAR(p.distance_mu, 0.5, 1e-9);
  EXPECT_TRUE(p.touching);
  EXPECT_NE(touching_parts(w.model, w.data, low) & part_bit(kPalm), 0u);
  // Move the object away: the cached palm answer must not survive.
  ObjectPose away = w.data.object_pose();
  away.p_centre_W.z() -= 10;
  w.data.set_object_pose(away);
  EXPECT_EQ(touching_parts(w.model, w.data, low) & part_bit(kPalm), 0u);
  EXPECT_NEAR(palm_proximity(w.model, w.data, low.palm).distance_mu, 10.5, 1e-9);
}

// ---- the contact list -----------------------------------------------------------------------

TEST(ContactList, ObjectBehindThePalmFails) {
  World w("sphere");
  const HandPose h = hand_over(w, 0.0);
  HandPose flipped = h;  // the same hand facing up: the object is behind its palm plane
  flipped.palm.n_palmar_W = -flipped.palm.n_palmar_W;
  const ContactList list = contact_list(w.model, w.data, flipped);
  EXPECT_TRUE(list.object_behind_palm);
  EXPECT_EQ(list.count, 0);
  EXPECT_FALSE(contact_list(w.model, w.data, h).object_behind_palm);
}

/// The test enclosure reflex of MODEL.md §4.7 on the fixture hand: flex each finger joint by its
/// rate until it is blocked (its segment or a distal one touches) or at its limit.
HandPose enclose(World& w, HandPose start_hand, const Vec3& p_wrist_W) {
  Config c;
  test::FingerAngles q;
  HandPose h = start_hand;
  const double step = c.enclose_step, limit = c.finger_limits_deg[1] * kPi / 180;
  for (int it = 0; it < c.enclose_max_steps; ++it) {
    const TouchMask touching = touching_parts(w.model, w.data, h);
    bool moved = false;
    auto flex = [&](double& angle, Joint j, double rate) {
      if ((touching & blocking_mask(j)) != 0 || angle >= limit) return;
      angle = std::min(limit, angle + rate * step);
      moved = true;
    };
    flex(q.thumb[0], kThumbCmcFlex, c.enclose_rates_thumb[0]);
    flex(q.thumb[1], kThumbMcp, c.enclose_rates_thumb[2]);
    flex(q.fingers[0][0], kIndexMcp, c.enclose_rates_index[0]);
    flex(q.fingers[0][1], kIndexDistal, c.enclose_rates_index[1]);
    for (int f = 1; f < 4; ++f) {
      flex(q.fingers[f][0], static_cast<Joint>(kIndexMcp + 2 * f), c.enclose_rates_other[0]);
      flex(q.fingers[f][1], static_cast<Joint>(kIndexDistal + 2 * f), c.enclose_rates_other[1]);
    }
    if (!moved) break;
    h = test::make_hand(c, p_wrist_W, test::palm_down(), q);
  }
  return h;
}

// The palm on the sphere and the fingers closed around it: every contact's point lies on the
// surface, its normal is the sphere's radial direction, and its force direction is the motion
// of the contact point under its own joint's flexion.
TEST(ContactList, EnclosedSphereContactsAreGeometricallyConsistent) {
  World w("sphere");
  const HandPose open = hand_over(w, 0.5);
  const HandPose h = enclose(w, open, open.palm.p_wrist_W);
  const ContactList list = contact_list(w.model, w.data, h);
  ASSERT_FALSE(list.object_behind_palm);
  EXPECT_TRUE(list.palm_contact);
  EXPECT_EQ(list.touching, touching_parts(w.model, w.data, h));  // same decision as per step
  EXPECT_GE(list.count, 4);
  int fingers_touching = 0;
  Vec3 net_finger_push = Vec3::Zero();
  for (const Contact& c : list)
    if (c.part != kPalm) net_finger_push += c.n_W.dot(c.u_force_W) * c.n_W;
  // The fingers close on the sphere's upper half and press it away from the palm...
  EXPECT_GT(net_finger_push.dot(h.palm.n_palmar_W), 0.0);
  for (const Contact& c : list) {
    EXPECT_NEAR((c.p_W - w.o()).norm(), 110, 1e-9);
    EXPECT_TRUE(c.n_W.isApprox((c.p_W - w.o()).normalized(), 1e-9));
    EXPECT_NEAR(c.u_force_W.norm(), 1, 1e-12);
    if (c.part == kPalm) {
      // ...so the palm (palm_rule "counteract", the default) holds against that push.
      EXPECT_TRUE(c.u_force_W.isApprox(-h.palm.n_palmar_W));
      EXPECT_EQ(c.min_magnitude, 0.0);
      continue;
    }
    ++fingers_touching;
    const SegmentPose& seg = h.segments[c.part];
    EXPECT_NEAR(c.u_force_W.dot(seg.u_joint_axis_W), 0, 1e-12);
    // The lever ends on the phalanx's skeleton: for a sphere, the axis point nearest the
    // centre, not the surface point c.p_W: with the lever to the surface a pad contact near
    // its joint slips (ContactList.PadContactNearTheJointPushesAlongTheNormal).
    const Vec3 e = seg.p_end_W - seg.p_start_W;
    const double t = std::clamp((w.o() - seg.p_start_W).dot(e) / e.squaredNorm(), 0.0, 1.0);
    const Vec3 p_axis = seg.p_start_W + t * e;
    EXPECT_NEAR(c.u_force_W.dot(p_axis - seg.p_joint_W), 0, 1e-9);
    // Finite rotation about the joint axis moves the skeleton point along u.
    const double dq = 1e-6;
    const Vec3 moved =
        seg.p_joint_W + Eigen::AngleAxisd(dq, seg.u_joint_axis_W) * (p_axis - seg.p_joint_W);
    EXPECT_GT((moved - p_axis).normalized().dot(c.u_force_W), 1 - 1e-6);
    // Flexion pushes into the sphere.
    EXPECT_LT(c.u_force_W.dot(c.n_W), 0);
    if (finger_of(static_cast<Segment>(c.part)) != Finger::kThumb) {
      EXPECT_TRUE(c.side == ContactSide::kPalmar || c.side == ContactSide::kTip)
          << c.part << " side " << static_cast<int>(c.side);
    }
  }
  EXPECT_GE(fingers_touching, 3);
}

/// A hand over the sphere with every segment moved out of the way, except one under the sphere
/// whose joint axis makes its flexion push the object toward the palm (axis_sign +1) or away.
HandPose one_finger_under(const World& w, double palm_gap, double axis_sign) {
  HandPose h = hand_over(w, palm_gap);
  for (auto& s : h.segments) {
    s.p_start_W += Vec3(5000, 0, 0);
    s.p_end_W += Vec3(5000, 0, 0);
    s.p_joint_W += Vec3(5000, 0, 0);
  }
  SegmentPose& seg = h.segments[kMiddleDistalSeg];
  const Vec3 bottom = w.o() - Vec3(0, 0, 110 + 16 + 0.5);
  seg.p_start_W = bottom - Vec3(30, 0, 0);
  seg.p_end_W = bottom + Vec3(30, 0, 0);
  seg.p_joint_W = bottom - Vec3(50, 0, 0);          // level with the touching axis point
  seg.u_joint_axis_W = axis_sign * -Vec3::UnitY();  // (−y) × x = +z: pushes up, toward the palm
  return h;
}

// A phalanx lying on the sphere with its pad, the touch point near its joint: flexing the
// joint pushes the pad straight into the object, u = −n (MODEL.md §4.8). With the lever
// measured to the object surface point (16 mu off the axis), u tilted by atan(16 / 10) ≈ 58°
// toward the tangent and the contact "slipped" (ratio 1.6; near the joint, ratios of 10^6).
TEST(ContactList, PadContactNearTheJointPushesAlongTheNormal) {
  World w("sphere");
  HandPose h = one_finger_under(w, 100 - 15, +1);
  SegmentPose& seg = h.segments[kMiddleDistalSeg];
  const Vec3 bottom = w.o() - Vec3(0, 0, 110 + 16 + 0.5);
  seg.p_start_W = seg.p_joint_W = bottom - Vec3(10, 0, 0);  // the touch is 10 mu from the joint
  seg.p_end_W = bottom + Vec3(80, 0, 0);
  const ContactList list = contact_list(w.model, w.data, h);
  ASSERT_GE(list.count, 1);
  const Contact& c = list.contacts[0];
  ASSERT_EQ(c.part, kMiddleDistalSeg);
  EXPECT_TRUE(c.n_W.isApprox(-Vec3::UnitZ(), 1e-12));
  EXPECT_TRUE(c.u_force_W.isApprox(Vec3::UnitZ(), 1e-12)) << c.u_force_W.transpose();
  EXPECT_EQ(c.side, ContactSide::kPalmar);
}

TEST(ContactList, PalmBecomesAVirtualFingerWhenTheFingersPushTowardIt) {
  World w("sphere");
  // Palm centre 100 above the sphere's top (ray entry 100 <= palmThreshold 125).
  const ContactList list = contact_list(w.model, w.data, one_finger_under(w, 100 - 15, +1));
  ASSERT_EQ(list.count, 2);
  EXPECT_EQ(list.contacts[0].part, kMiddleDistalSeg);
  EXPECT_TRUE(list.contacts[0].u_force_W.isApprox(Vec3::UnitZ(), 1e-12));
  EXPECT_TRUE(list.contacts[0].n_W.isApprox(-Vec3::UnitZ(), 1e-12));
  const Contact& palm = list.contacts[1];
  EXPECT_EQ(palm.part, kPalm);
  EXPECT_TRUE(palm.virtual_palm);
  EXPECT_TRUE(list.palm_contact);
  EXPECT_EQ(list.touching & part_bit(kPalm), 0u);
  // The ray from the palm centre along −z enters the sphere at distance 100.
  const HandPose h = one_finger_under(w, 100 - 15, +1);
  EXPECT_NEAR((palm.p_W - h.palm.p_centre_W).norm(), 100, 1e-9);
  EXPECT_NEAR((palm.p_W - w.o()).norm(), 110, 1e-9);
  EXPECT_TRUE(palm.n_W.isApprox((palm.p_W - w.o()).normalized(), 1e-12));
  EXPECT_TRUE(palm.u_force_W.isApprox(-Vec3::UnitZ()));
}

Config with_palm_rule(const std::string& rule) {
  Config c = config_for("sphere");
  c.palm_rule = rule;
  return c;
}

TEST(ContactList, PalmRulePushAddsNoVirtualPalmWhenFingersPushAway) {
  World w(with_palm_rule("push"));
  const ContactList away = contact_list(w.model, w.data, one_finger_under(w, 100 - 15, -1));
  EXPECT_EQ(away.count, 1);
  EXPECT_FALSE(away.palm_contact);
  // Toward the palm, "push" adds it as the default rule does, pushing back along n_palmar.
  const ContactList toward = contact_list(w.model, w.data, one_finger_under(w, 100 - 15, +1));
  ASSERT_EQ(toward.count, 2);
  EXPECT_TRUE(toward.contacts[1].virtual_palm);
  EXPECT_TRUE(toward.contacts[1].u_force_W.isApprox(-Vec3::UnitZ()));
}

// palm_rule "counteract": a finger pressing the object away from the palm (along n_palmar = −z)
// gets the virtual palm too, its force against that push (+z); nothing else changes.
TEST(ContactList, PalmRuleCounteractHoldsAgainstFingersPushingAway) {
  World w(with_palm_rule("counteract"));
  const HandPose h = one_finger_under(w, 100 - 15, -1);
  const ContactList away = contact_list(w.model, w.data, h);
  ASSERT_EQ(away.count, 2);
  const Contact& finger = away.contacts[0];
  EXPECT_GT(finger.n_W.dot(finger.u_force_W) * finger.n_W.dot(h.palm.n_palmar_W), 0.0);
  EXPECT_NEAR(away.finger_push_along_palm, 1.0, 1e-12);  // (n·u) n·n_palmar = 1 · 1
  EXPECT_NEAR(contact_list(w.model, w.data, one_finger_under(w, 100 - 15, +1)).finger_push_along_palm,
              -1.0, 1e-12);
  const Contact& palm = away.contacts[1];
  EXPECT_EQ(palm.part, kPalm);
  EXPECT_TRUE(palm.virtual_palm);
  EXPECT_TRUE(palm.u_force_W.isApprox(Vec3::UnitZ(), 1e-12));
  EXPECT_NEAR((palm.p_W - h.palm.p_centre_W).norm(), 100, 1e-9);  // the same ray entry
  EXPECT_EQ(palm.min_magnitude, 0.0);
  EXPECT_FALSE(palm.slips);
  // Beyond palmThreshold there is no palm under either rule.
  EXPECT_EQ(contact_list(w.model, w.data, one_finger_under(w, 130 - 15, -1)).count, 1);
  // An unknown rule names its key.
  try {
    make_contact_model(with_palm_rule("pull"));
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("palm_rule"), std::string::npos) << e.what();
  }
}

// palm_rule "geometric" (the original's): the palm joins by distance alone, whichever way the
// fingers push, always pushing the object away from the palm, with magnitude >= palm_min_force.
TEST(ContactList, PalmRuleGeometricJoinsByDistanceAlonePushingAway) {
  Config c = with_palm_rule("geometric");
  c.palm_min_force = 1.0;
  World w(c);
  for (const double axis_sign : {-1.0, +1.0}) {
    const HandPose h = one_finger_under(w, 100 - 15, axis_sign);
    const ContactList list = contact_list(w.model, w.data, h);
    ASSERT_EQ(list.count, 2) << axis_sign;
    const Contact& palm = list.contacts[1];
    EXPECT_EQ(palm.part, kPalm);
    EXPECT_TRUE(palm.virtual_palm);
    EXPECT_TRUE(palm.u_force_W.isApprox(h.palm.n_palmar_W, 1e-12));  // away from the palm
    EXPECT_EQ(palm.min_magnitude, 1.0);
    EXPECT_FALSE(palm.slips);
    // on the line through the object centre along the palm normal, on the palm's side
    EXPECT_LT(((palm.p_W - w.o()).normalized() + h.palm.n_palmar_W).norm(), 1e-9);
    EXPECT_NEAR((palm.p_W - w.o()).norm(), 110, 1e-9);
  }
  // The distance is from the palm centre to that point: moving the hand sideways by 70 keeps
  // the point where it is but puts it sqrt(100² + 70²) = 122 away (still within 125) ...
  HandPose side = one_finger_under(w, 100 - 15, -1);
  const Vec3 shift(0, 70, 0);
  side.palm.p_centre_W += shift;
  side.palm.p_wrist_W += shift;
  side.palm.p_index_knuckle_W += shift;
  side.palm.p_little_knuckle_W += shift;
  EXPECT_EQ(contact_list(w.model, w.data, side).count, 2);
  // ... and by 80, 128 away: no palm. The ray rule of "push" and "counteract" would still see
  // the sphere 8 mu beyond 100 straight along the normal.
  side.palm.p_centre_W += Vec3(0, 10, 0);
  side.palm.p_wrist_W += Vec3(0, 10, 0);
  side.palm.p_index_knuckle_W += Vec3(0, 10, 0);
  side.palm.p_little_knuckle_W += Vec3(0, 10, 0);
  EXPECT_EQ(contact_list(w.model, w.data, side).count, 1);
  // Beyond palmThreshold straight ahead: no palm.
  EXPECT_EQ(contact_list(w.model, w.data, one_finger_under(w, 130 - 15, -1)).count, 1);
}

// palm_min_force bounds the palm's magnitude from below under every rule, and the searches
// honour the bound.
TEST(ContactList, PalmMinForceBoundsThePalmsMagnitude) {
  for (const char* rule : {"counteract", "push", "geometric"}) {
    for (const double bound : {0.0, 1.0, 2.5}) {
      Config c = with_palm_rule(rule);
      c.palm_min_force = bound;
      World w(c);
      const ContactList list = contact_list(w.model, w.data, one_finger_under(w, 100 - 15, +1));
      ASSERT_TRUE(list.palm_contact) << rule;
      const Contact& palm = list.contacts[list.count - 1];
      EXPECT_EQ(palm.part, kPalm);
      EXPECT_EQ(palm.min_magnitude, bound) << rule;
      for (const char* search : {"stochastic", "deterministic"}) {
        Config cs = c;
        cs.force_search = search;
        Rng rng(2);
        const StabilityResult r = minimize_stability_cost(
            make_stability_model(cs), list, w.data.object_pose().p_centre_W, rng);
        EXPECT_GE(r.magnitudes[list.count - 1], bound) << rule << " " << search;
      }
    }
  }
}

TEST(ContactList, NoVirtualPalmWhenTheObjectIsFar) {
  World w("sphere");
  // Ray entry 130 > palmThreshold 125.
  const ContactList far = contact_list(w.model, w.data, one_finger_under(w, 130 - 15, +1));
  EXPECT_EQ(far.count, 1);
  EXPECT_FALSE(far.palm_contact);
  // palmThreshold is a knob: at 150 the same hand gets its virtual palm.
  Config c;
  c.palmThreshold = 150;
  World wide(c);
  EXPECT_EQ(contact_list(wide.model, wide.data, one_finger_under(wide, 130 - 15, +1)).count, 2);
}

}  // namespace
}  // namespace ilgm::sim
