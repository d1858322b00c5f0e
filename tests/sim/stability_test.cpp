// Stability cost E (MODEL.md §4.9): hand-computed values, grasps whose answer is known, the two
// force searches against each other, the reward (§4.10) and the grasp types (§6).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>

#include "hand_fixture.hpp"
#include "ilgm/core/rng.hpp"
#include "ilgm/sim/stability.hpp"

namespace ilgm::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double R = 110;  // sphere radius

Contact finger_contact(int part, const Vec3& n, const Vec3& u,
                       ContactSide side = ContactSide::kPalmar) {
  Contact c;
  c.part = part;
  c.n_W = n.normalized();
  c.p_W = R * c.n_W;  // on a sphere of radius R about the origin
  c.u_force_W = u.normalized();
  c.min_magnitude = 1.0;
  c.slips = true;
  c.side = side;
  return c;
}

Contact palm_contact(const Vec3& n_palmar) {
  Contact c;
  c.part = kPalm;
  c.n_W = -n_palmar.normalized();
  c.p_W = R * c.n_W;
  c.u_force_W = n_palmar.normalized();
  c.min_magnitude = 0.0;
  c.slips = false;
  return c;
}

ContactList list_of(std::initializer_list<Contact> contacts) {
  ContactList l;
  for (const Contact& c : contacts) {
    l.contacts[l.count++] = c;
    if (c.part == kPalm) l.palm_contact = true;
  }
  return l;
}

StabilityModel model_with(ForceSearch search) {
  StabilityModel m = make_stability_model(Config{});
  m.search = search;
  return m;
}

Magnitudes magnitudes(std::initializer_list<double> values) {
  Magnitudes f = Magnitudes::Zero();
  int i = 0;
  for (double v : values) f[i++] = v;
  return f;
}

TEST(Stability, ModelReadsConfig) {
  Config c;
  c.torque_scale = 50;
  c.slipCost = 0.3;
  c.force_search = "deterministic";
  c.newton_MAX_IT = 77;
  const StabilityModel m = make_stability_model(c);
  EXPECT_EQ(m.torque_scale_mu, 50);
  EXPECT_EQ(m.slip_cost, 0.3);
  EXPECT_EQ(m.search, ForceSearch::kDeterministic);
  EXPECT_EQ(m.max_iterations, 77);
  c.force_search = "newton";
  EXPECT_THROW(make_stability_model(c), InputError);
}

// E by hand: contact 1 at R·x pushing along (−1, 2, 0)/√5 (slip ratio 2 > 1), contact 2 at R·y
// pushing straight in.
TEST(Stability, CostMatchesHandComputation) {
  const StabilityModel m = model_with(ForceSearch::kStochastic);
  const ContactList l = list_of({finger_contact(kIndexDistalSeg, Vec3::UnitX(), Vec3(-1, 2, 0)),
                                 finger_contact(kThumbDistal, Vec3::UnitY(), -Vec3::UnitY())});
  const ForceSystem s = make_force_system(m, l, Vec3::Zero());
  EXPECT_NEAR(s.slip, 2.0, 1e-12);
  const double f1 = 1.5, f2 = 1.2;
  // Normal parts: f1 (n1·u1) n1 = f1 (−1/√5) x, f2 (−1) y.
  const Vec3 F(-f1 / std::sqrt(5.0), -f2, 0);
  // Torques F_i × (p_i − o) / 100: contact 2 is radial (0); contact 1: f1 (−1, 2, 0)/√5 × (R, 0,
  // 0).
  const Vec3 T = f1 * Vec3(-1, 2, 0).cross(Vec3(R, 0, 0)) / std::sqrt(5.0) / 100;
  const StabilityCost c = stability_cost(m, s, magnitudes({f1, f2}));
  EXPECT_NEAR(c.force_norm, F.norm(), 1e-12);
  EXPECT_NEAR(c.torque_norm, T.norm(), 1e-12);
  EXPECT_NEAR(c.E, (F.norm() + T.norm()) / 2 + 0.1 * 2.0, 1e-12);
  // Below the friction coefficient the slip does not count.
  const ContactList gentle =
      list_of({finger_contact(kIndexDistalSeg, Vec3::UnitX(), Vec3(-1, 0.5, 0)),
               finger_contact(kThumbDistal, Vec3::UnitY(), -Vec3::UnitY())});
  EXPECT_EQ(make_force_system(m, gentle, Vec3::Zero()).slip, 0.0);
  // Per contact: tangential/normal of u; a tangent u has the capped ratio.
  EXPECT_NEAR(slip_ratio(l.contacts[0]), 2.0, 1e-12);
  EXPECT_NEAR(slip_ratio(gentle.contacts[0]), 0.5, 1e-12);
  EXPECT_NEAR(slip_ratio(l.contacts[1]), 0.0, 1e-12);
  EXPECT_EQ(slip_ratio(finger_contact(kIndexDistalSeg, Vec3::UnitX(), Vec3::UnitY())), 1e6);
  // torque_scale divides the torque.
  StabilityModel m2 = m;
  m2.torque_scale_mu = 200;
  EXPECT_NEAR(
      stability_cost(m2, make_force_system(m2, l, Vec3::Zero()), magnitudes({f1, f2})).torque_norm,
      T.norm() / 2, 1e-12);
}

TEST(Stability, OpposingFingertipsThroughTheCentreAreStable) {
  const ContactList l = list_of({finger_contact(kThumbDistal, Vec3::UnitX(), -Vec3::UnitX()),
                                 finger_contact(kIndexDistalSeg, -Vec3::UnitX(), Vec3::UnitX())});
  Rng rng(1);
  const StabilityResult det =
      minimize_stability_cost(model_with(ForceSearch::kDeterministic), l, Vec3::Zero(), rng);
  ASSERT_TRUE(det.enough_contacts);
  EXPECT_LT(det.cost.E, 1e-9);
  EXPECT_NEAR(det.magnitudes[0], det.magnitudes[1], 1e-9);
  const StabilityModel sm = model_with(ForceSearch::kStochastic);
  const StabilityResult sto = minimize_stability_cost(sm, l, Vec3::Zero(), rng);
  EXPECT_LE(sto.cost.E, sm.target);
  EXPECT_TRUE(grasp_is_stable(make_reward_model(Config{}), sto.cost.E));
}

TEST(Stability, FewerThanTwoContactsFail) {
  Rng rng(2);
  const StabilityModel m = model_with(ForceSearch::kStochastic);
  const StabilityResult one = minimize_stability_cost(
      m, list_of({finger_contact(kThumbDistal, Vec3::UnitX(), -Vec3::UnitX())}), Vec3::Zero(), rng);
  EXPECT_FALSE(one.enough_contacts);
  EXPECT_TRUE(std::isnan(one.cost.E));
  EXPECT_FALSE(minimize_stability_cost(m, ContactList{}, Vec3::Zero(), rng).enough_contacts);
  // A palm alone is one contact too.
  EXPECT_FALSE(
      minimize_stability_cost(m, list_of({palm_contact(-Vec3::UnitZ())}), Vec3::Zero(), rng)
          .enough_contacts);
}

// Every contact pushes with a positive component along −x: |F| >= Σ f_i (−a_i·x) >= Σ (−a_i·x)
// because f_i >= 1, so E cannot fall below that bound / N whatever the search does.
TEST(Stability, AllForcesOnOneSideAreUnstable) {
  const ContactList l =
      list_of({finger_contact(kIndexDistalSeg, Vec3(1, 0.3, 0), -Vec3(1, 0.3, 0)),
               finger_contact(kMiddleDistalSeg, Vec3(1, -0.4, 0.2), -Vec3(1, -0.4, 0.2)),
               finger_contact(kRingDistalSeg, Vec3(1, 0, -0.5), -Vec3(1, 0, -0.5))});
  const StabilityModel m = model_with(ForceSearch::kDeterministic);
  const ForceSystem s = make_force_system(m, l, Vec3::Zero());
  double bound = 0;
  for (int i = 0; i < 3; ++i) bound += -s.force_per_unit.col(i).dot(Vec3::UnitX());
  Rng rng(3);
  for (ForceSearch search : {ForceSearch::kDeterministic, ForceSearch::kStochastic}) {
    const StabilityResult r = minimize_stability_cost(model_with(search), l, Vec3::Zero(), rng);
    EXPECT_GE(r.cost.E, bound / 3 - 1e-12);
    EXPECT_FALSE(grasp_is_stable(make_reward_model(Config{}), r.cost.E));
  }
  // The deterministic search reaches the bound: all forces at their minimum.
  const StabilityResult d = deterministic_force_search(m, s);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(d.magnitudes[i], 1.0, 1e-9);
}

// Three fingers below the sphere's equator, 120° apart, pushing toward its centre, and the palm
// on top pushing down: E = 0 with f_k = 1 and f_palm = 3 cos(40°).
TEST(Stability, PalmSupportedThreeFingerGraspIsStable) {
  const double a = 40 * kPi / 180;
  std::vector<Contact> contacts;
  const Segment fingers[3] = {kIndexDistalSeg, kMiddleDistalSeg, kThumbDistal};
  ContactList l;
  for (int k = 0; k < 3; ++k) {
    const double phi = 2 * kPi * k / 3;
    const Vec3 n(std::sin(a) * std::cos(phi), std::sin(a) * std::sin(phi), -std::cos(a));
    l.contacts[l.count++] = finger_contact(fingers[k], n, -n);
  }
  l.contacts[l.count++] = palm_contact(-Vec3::UnitZ());
  l.palm_contact = true;
  Rng rng(4);
  const StabilityResult det =
      minimize_stability_cost(model_with(ForceSearch::kDeterministic), l, Vec3::Zero(), rng);
  EXPECT_LT(det.cost.E, 1e-9);
  const double scale = det.magnitudes[0];  // E is homogeneous: any common scale of the solution
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(det.magnitudes[k], scale, 1e-6);
  EXPECT_NEAR(det.magnitudes[3], 3 * std::cos(a) * scale, 1e-6);
  const StabilityResult sto =
      minimize_stability_cost(model_with(ForceSearch::kStochastic), l, Vec3::Zero(), rng);
  EXPECT_TRUE(grasp_is_stable(make_reward_model(Config{}), sto.cost.E));
  EXPECT_EQ(classify_grasp(l), GraspType::kPower);
  // Without the palm the fingers alone push the sphere up: unstable.
  ContactList no_palm = l;
  no_palm.count = 3;
  no_palm.palm_contact = false;
  EXPECT_GT(
      minimize_stability_cost(model_with(ForceSearch::kDeterministic), no_palm, Vec3::Zero(), rng)
          .cost.E,
      make_reward_model(Config{}).cost_threshold);
}

TEST(Stability, PalmMagnitudeIsFreeButNotNegative) {
  // The palm pushes along +x, a finger along +x too: the palm can only hurt, so it gets 0.
  const ContactList l = list_of({finger_contact(kIndexDistalSeg, -Vec3::UnitX(), Vec3::UnitX()),
                                 palm_contact(Vec3::UnitX())});
  const StabilityResult r = deterministic_force_search(
      model_with(ForceSearch::kDeterministic),
      make_force_system(model_with(ForceSearch::kDeterministic), l, Vec3::Zero()));
  EXPECT_NEAR(r.magnitudes[1], 0.0, 1e-12);
  EXPECT_NEAR(r.magnitudes[0], 1.0, 1e-12);
  EXPECT_NEAR(r.cost.E, 1.0 / 2, 1e-9);
}

/// Random contact sets: 2..8 contacts on a sphere, normals radial, forces mostly into the
/// object, sometimes a palm; some slip.
ContactList random_contacts(Rng& rng) {
  auto unit = [&] {
    Vec3 v;
    do v = Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    while (v.norm() < 0.1 || v.norm() > 1);
    return Vec3(v.normalized());
  };
  ContactList l;
  const int n = 2 + static_cast<int>(rng.uniform_int(7));
  const bool palm = rng.bernoulli(0.4);
  for (int i = 0; i < n - (palm ? 1 : 0); ++i) {
    const Vec3 nrm = unit();
    const Vec3 u = (-nrm + rng.uniform(0, 1.2) * unit()).normalized();
    l.contacts[l.count++] = finger_contact(i % kNumSegments, nrm, u);
  }
  if (palm) {
    l.contacts[l.count++] = palm_contact(unit());
    l.palm_contact = true;
  }
  return l;
}

// The deterministic search never returns a higher E than the stochastic one, on the default
// settings and against a long stochastic run with no early stop.
TEST(Stability, DeterministicNeverAboveStochastic) {
  Rng rng(5);
  const StabilityModel det = model_with(ForceSearch::kDeterministic);
  StabilityModel sto = model_with(ForceSearch::kStochastic);
  StabilityModel long_sto = sto;
  long_sto.target = 0.0;
  long_sto.max_iterations = 20000;
  int below_target = 0;
  for (int k = 0; k < 300; ++k) {
    const ContactList l = random_contacts(rng);
    const Vec3 o = Vec3::Zero();
    const ForceSystem s = make_force_system(det, l, o);
    const double e_det = deterministic_force_search(det, s).cost.E;
    const double e_sto = stochastic_force_search(sto, s, rng).cost.E;
    const double e_long = stochastic_force_search(long_sto, s, rng).cost.E;
    EXPECT_LE(e_det, e_sto + 1e-9) << k;
    EXPECT_LE(e_det, e_long + 1e-9) << k;
    below_target += e_sto <= sto.target;
  }
  EXPECT_GT(below_target, 10);  // the sets include easy ones and hard ones
  EXPECT_LT(below_target, 290);
}

// Optimality of the deterministic result: no small feasible move lowers E (E is convex, so a
// local minimum is the global one).
TEST(Stability, DeterministicResultIsAMinimum) {
  Rng rng(6);
  const StabilityModel m = model_with(ForceSearch::kDeterministic);
  for (int k = 0; k < 60; ++k) {
    const ContactList l = random_contacts(rng);
    const ForceSystem s = make_force_system(m, l, Vec3::Zero());
    const StabilityResult r = deterministic_force_search(m, s);
    for (int i = 0; i < s.n; ++i) EXPECT_GE(r.magnitudes[i], s.lower[i]);
    for (int j = 0; j < 200; ++j) {
      Magnitudes f = r.magnitudes;
      for (int i = 0; i < s.n; ++i)
        f[i] = std::max(s.lower[i], f[i] + rng.uniform(-1, 1) * (j < 100 ? 1e-3 : 1e-1));
      EXPECT_GE(stability_cost(m, s, f).E, r.cost.E - 1e-10) << k << " " << j;
    }
  }
}

TEST(Stability, StochasticSearchIsReproducibleAndRespectsItsRules) {
  const StabilityModel m = model_with(ForceSearch::kStochastic);
  Rng draw(7);
  for (int k = 0; k < 50; ++k) {
    const ContactList l = random_contacts(draw);
    const ForceSystem s = make_force_system(m, l, Vec3::Zero());
    Rng a(100 + k), b(100 + k);
    const StabilityResult ra = stochastic_force_search(m, s, a);
    const StabilityResult rb = stochastic_force_search(m, s, b);
    EXPECT_EQ(ra.cost.E, rb.cost.E);
    EXPECT_EQ(ra.magnitudes, rb.magnitudes);
    for (int i = 0; i < s.n; ++i) EXPECT_GE(ra.magnitudes[i], s.lower[i]);
    EXPECT_LE(ra.iterations, m.max_iterations);
    if (ra.cost.E > m.target) {
      EXPECT_EQ(ra.iterations, m.max_iterations);
    }
    // The search only accepts steps that do not raise E: never above its own start.
    Rng c(100 + k);
    Magnitudes start = Magnitudes::Zero();
    for (int i = 0; i < s.n; ++i) start[i] = c.uniform(m.init_range[0], m.init_range[1]);
    EXPECT_LE(ra.cost.E, stability_cost(m, s, start).E + 1e-12);
  }
}

TEST(Stability, EvaluateGraspGivesTheOutcomeOfSteps9And10) {
  const StabilityModel sm = model_with(ForceSearch::kDeterministic);
  const RewardModel rm = make_reward_model(Config{});
  Rng rng(9);
  ContactList behind;
  behind.object_behind_palm = true;
  GraspEvaluation g = evaluate_grasp(sm, rm, behind, Vec3::Zero(), rng);
  EXPECT_EQ(g.outcome, Outcome::kObjectBehindPalm);
  EXPECT_TRUE(std::isnan(g.E));
  EXPECT_EQ(g.reward, rm.neg_reinforcement);
  g = evaluate_grasp(sm, rm, list_of({finger_contact(kThumbDistal, Vec3::UnitX(), -Vec3::UnitX())}),
                     Vec3::Zero(), rng);
  EXPECT_EQ(g.outcome, Outcome::kTooFewContacts);
  EXPECT_EQ(g.n_contacts, 1);
  EXPECT_EQ(g.reward, rm.neg_reinforcement);
  const ContactList pinch =
      list_of({finger_contact(kThumbDistal, Vec3::UnitX(), -Vec3::UnitX()),
               finger_contact(kIndexDistalSeg, -Vec3::UnitX(), Vec3::UnitX())});
  g = evaluate_grasp(sm, rm, pinch, Vec3::Zero(), rng);
  EXPECT_EQ(g.outcome, Outcome::kSuccess);
  EXPECT_NEAR(g.reward, rm.reward_base - g.E, 1e-15);
  EXPECT_EQ(g.grasp_type, GraspType::kPrecision);
  EXPECT_FALSE(g.palm_contact);
  const ContactList one_side =
      list_of({finger_contact(kThumbDistal, Vec3::UnitX(), -Vec3::UnitX()),
               finger_contact(kIndexDistalSeg, Vec3(1, 0.2, 0), -Vec3(1, 0.2, 0))});
  g = evaluate_grasp(sm, rm, one_side, Vec3::Zero(), rng);
  EXPECT_EQ(g.outcome, Outcome::kUnstable);
  EXPECT_EQ(g.grasp_type, GraspType::kNone);
  EXPECT_EQ(g.reward, rm.neg_reinforcement);
}

// ---- reward and grasp types -----------------------------------------------------------------

TEST(Reward, StableGraspsEarnBaseMinusE) {
  Config c;
  const RewardModel m = make_reward_model(c);
  EXPECT_DOUBLE_EQ(grasp_reward(m, 0.2), 1.5 - 0.2);
  EXPECT_DOUBLE_EQ(grasp_reward(m, 0.0), 1.5);
  EXPECT_DOUBLE_EQ(grasp_reward(m, c.costThreshold), c.negReinforcement);  // E < threshold only
  EXPECT_DOUBLE_EQ(grasp_reward(m, 3.0), c.negReinforcement);
  EXPECT_DOUBLE_EQ(grasp_reward(m, std::nan("")), c.negReinforcement);
  c.reward_base = 2.0;
  c.costThreshold = 0.5;
  c.negReinforcement = -0.05;
  const RewardModel m2 = make_reward_model(c);
  EXPECT_DOUBLE_EQ(grasp_reward(m2, 0.4), 1.6);
  EXPECT_DOUBLE_EQ(grasp_reward(m2, 0.6), -0.05);
}

TEST(GraspType, HandBuiltContactSets) {
  const Vec3 n = Vec3::UnitX(), u = -Vec3::UnitX();
  auto f = [&](int part, ContactSide side = ContactSide::kPalmar) {
    return finger_contact(part, n, u, side);
  };
  const Contact palm = palm_contact(Vec3::UnitZ());
  EXPECT_EQ(classify_grasp(ContactList{}), GraspType::kNone);
  EXPECT_EQ(
      classify_grasp(list_of({palm, f(kThumbDistal), f(kIndexDistalSeg), f(kMiddleDistalSeg)})),
      GraspType::kPower);
  EXPECT_EQ(classify_grasp(list_of({palm, f(kIndexProximal), f(kMiddleDistalSeg), f(kRingDistalSeg),
                                    f(kLittleDistalSeg)})),
            GraspType::kPower);
  // Two segments of one finger count once: palm + index + middle is not power.
  EXPECT_EQ(
      classify_grasp(list_of({palm, f(kIndexProximal), f(kIndexDistalSeg), f(kMiddleDistalSeg)})),
      GraspType::kOther);
  EXPECT_EQ(classify_grasp(list_of({f(kThumbDistal), f(kIndexDistalSeg)})), GraspType::kPrecision);
  EXPECT_EQ(classify_grasp(list_of({f(kThumbDistal), f(kMiddleDistalSeg), f(kRingDistalSeg)})),
            GraspType::kPrecision);
  EXPECT_EQ(classify_grasp(list_of({palm, f(kThumbDistal), f(kIndexDistalSeg)})),
            GraspType::kOther);
  EXPECT_EQ(classify_grasp(list_of({f(kThumbProximal), f(kIndexDistalSeg)})), GraspType::kOther);
  EXPECT_EQ(classify_grasp(list_of({f(kThumbDistal), f(kIndexProximal, ContactSide::kRadial)})),
            GraspType::kSide);
  EXPECT_EQ(classify_grasp(list_of({f(kThumbDistal), f(kIndexDistalSeg, ContactSide::kRadial)})),
            GraspType::kSide);
  EXPECT_EQ(
      classify_grasp(list_of({palm, f(kThumbDistal), f(kIndexProximal, ContactSide::kRadial)})),
      GraspType::kOther);
  EXPECT_EQ(classify_grasp(list_of({f(kIndexDistalSeg), f(kMiddleDistalSeg)})), GraspType::kOther);
}

// End to end on the fixture hand: the palm on top of the sphere, the fingers closed on it by
// the reflex, then the contact list, both searches and the grasp type. The fingers touch the
// sphere's upper half and press it away from the palm: under palm_rule "push" the palm takes no
// force; under "counteract" (the default) it holds against that push and E drops. The test
// asserts the reward's consistency with E, not whether E passes costThreshold: E here (≈ 0.70
// with the force lever on the phalanx axis) sits close to the threshold, and which side of it
// it falls on depends on modelling details that are not identities.
double enclosed_sphere_end_to_end(const std::string& palm_rule) {
  Config c;
  c.palm_rule = palm_rule;
  const ContactModel cm = make_contact_model(c);
  ContactData data(cm);
  data.set_object_pose(ObjectPose{Vec3(900, 0, -300), Mat3::Identity()});
  const Vec3 o = data.object_pose().p_centre_W;
  const Vec3 palm_offset = test::make_hand(c, Vec3::Zero(), test::palm_down()).palm.p_centre_W;
  const Vec3 wrist = o + Vec3(0, 0, R + cm.palm_half_thickness_mu + 0.5) - palm_offset;
  test::FingerAngles q;
  HandPose h = test::make_hand(c, wrist, test::palm_down(), q);
  const double limit = c.finger_limits_deg[1] * kPi / 180;
  for (int it = 0; it < c.enclose_max_steps; ++it) {
    const TouchMask touching = touching_parts(cm, data, h);
    auto flex = [&](double& angle, Joint j, double rate) {
      if ((touching & blocking_mask(j)) == 0)
        angle = std::min(limit, angle + rate * c.enclose_step);
    };
    flex(q.thumb[0], kThumbCmcFlex, c.enclose_rates_thumb[0]);
    flex(q.thumb[1], kThumbMcp, c.enclose_rates_thumb[2]);
    flex(q.fingers[0][0], kIndexMcp, c.enclose_rates_index[0]);
    flex(q.fingers[0][1], kIndexDistal, c.enclose_rates_index[1]);
    for (int f = 1; f < 4; ++f) {
      flex(q.fingers[f][0], static_cast<Joint>(kIndexMcp + 2 * f), c.enclose_rates_other[0]);
      flex(q.fingers[f][1], static_cast<Joint>(kIndexDistal + 2 * f), c.enclose_rates_other[1]);
    }
    h = test::make_hand(c, wrist, test::palm_down(), q);
  }
  const ContactList l = contact_list(cm, data, h);
  if (!l.palm_contact) {
    ADD_FAILURE() << "no palm contact";
    return std::numeric_limits<double>::quiet_NaN();
  }
  EXPECT_EQ(classify_grasp(l), GraspType::kPower);
  const StabilityModel m = model_with(ForceSearch::kDeterministic);
  const ForceSystem s = make_force_system(m, l, o);
  // Most finger forces press the sphere away from the palm (along n_palmar).
  int pressing_away = 0;
  for (int i = 0; i < l.count; ++i)
    if (l.contacts[i].part != kPalm)
      pressing_away += s.force_per_unit.col(i).dot(h.palm.n_palmar_W) > 0;
  EXPECT_GE(pressing_away, l.count - 2);
  const StabilityResult det = deterministic_force_search(m, s);
  const Vec3& palm_u = l.contacts[l.count - 1].u_force_W;
  if (palm_rule == "push") {
    EXPECT_TRUE(palm_u.isApprox(h.palm.n_palmar_W));
    EXPECT_NEAR(det.magnitudes[l.count - 1], 0.0, 1e-9);  // the palm force would only add
  } else {
    EXPECT_TRUE(palm_u.isApprox(-h.palm.n_palmar_W));
    EXPECT_GT(det.magnitudes[l.count - 1], 0.5);  // it carries the fingers' push
  }
  Rng rng(8);
  const StabilityResult sto = stochastic_force_search(model_with(ForceSearch::kStochastic), s, rng);
  EXPECT_LE(det.cost.E, sto.cost.E + 1e-9);
  const RewardModel rm = make_reward_model(c);
  for (double E : {det.cost.E, sto.cost.E}) {
    EXPECT_EQ(grasp_is_stable(rm, E), E < c.costThreshold);
    EXPECT_EQ(grasp_reward(rm, E), E < c.costThreshold ? c.reward_base - E : c.negReinforcement);
  }
  return det.cost.E;
}

TEST(GraspType, EnclosedSphereEndToEnd) {
  const double E_push = enclosed_sphere_end_to_end("push");
  const double E_counteract = enclosed_sphere_end_to_end("counteract");
  EXPECT_LT(E_counteract, E_push - 0.05) << E_push << " vs " << E_counteract;
}

}  // namespace
}  // namespace ilgm::sim
