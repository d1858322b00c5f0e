// ArmHandModel: built from Config with unit conversion, validated with the offending key named.
#include "ilgm/sim/arm_hand_model.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <string>

namespace ilgm::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;

TEST(ArmHandModel, DefaultsConvertDegreesAndHandCoordinates) {
  const Config c;
  const ArmHandModel m(c);
  EXPECT_EQ(m.upper_arm_mu(), c.upper_arm_length);
  EXPECT_EQ(m.forearm_mu(), c.forearm_length);
  // MODEL.md writes knuckles as (r, d); H stores (d, r, 0).
  EXPECT_EQ(m.finger(Finger::kIndex).p_knuckle_H,
            Vec3(c.knuckle_index_rd[1], c.knuckle_index_rd[0], 0));
  EXPECT_EQ(m.finger(Finger::kLittle).p_knuckle_H,
            Vec3(c.knuckle_little_rd[1], c.knuckle_little_rd[0], 0));
  EXPECT_EQ(m.finger(Finger::kMiddle).proximal_mu, c.phalanges_middle[0]);
  EXPECT_EQ(m.finger(Finger::kRing).distal_mu, c.phalanges_ring[1]);
  EXPECT_EQ(m.thumb().p_base_H, Vec3(c.thumb_base_rd[1], c.thumb_base_rd[0], 0));
  EXPECT_EQ(m.thumb().lengths_mu[2], c.phalanges_thumb[2]);
  EXPECT_DOUBLE_EQ(m.lower_limits_rad()[kWristBank], c.wrist_bank_limits_deg[0] * kDeg);
  EXPECT_DOUBLE_EQ(m.upper_limits_rad()[kWristHeading], c.wrist_heading_limits_deg[1] * kDeg);
  EXPECT_DOUBLE_EQ(m.upper_limits_rad()[kLittleDistal], c.finger_limits_deg[1] * kDeg);
  EXPECT_DOUBLE_EQ(m.upper_limits_rad()[kThumbCmcAbd], c.thumb_cmc_abd_limits_deg[1] * kDeg);
  EXPECT_DOUBLE_EQ(m.start_posture()[kElbow], c.start_arm_deg[3] * kDeg);
  EXPECT_TRUE(m.within_limits(m.start_posture()));
  for (int j = kThumbCmcFlex; j < kNumJoints; ++j) EXPECT_EQ(m.start_posture()[j], 0.0) << j;
  EXPECT_EQ(m.reach().method, IkMethod::kJacobianTranspose);
  EXPECT_EQ(m.reach().reach1_max_iter, c.reach1_max_iter);
  EXPECT_EQ(m.reach().reach2_max_iter, c.reach2_max_iter);
  EXPECT_EQ(m.reach().gain_rad_per_mu2, c.ik_gain);
}

TEST(ArmHandModel, FingersStartOpenWithinTheirLimits) {
  Config c;
  c.finger_limits_deg = {5.0, 108.0};  // "open" is then the lower limit, not 0
  const ArmHandModel m(c);
  EXPECT_DOUBLE_EQ(m.start_posture()[kIndexMcp], 5.0 * kDeg);
  EXPECT_TRUE(m.within_limits(m.start_posture()));
}

TEST(ArmHandModel, ClampKeepsEveryJointWithinLimits) {
  const ArmHandModel m{Config{}};
  JointVector q = JointVector::Constant(10.0);
  m.clamp_to_limits(q);
  EXPECT_EQ(q, m.upper_limits_rad());
  q = JointVector::Constant(-10.0);
  EXPECT_FALSE(m.within_limits(q));
  m.clamp_joint(q, kElbow);
  EXPECT_EQ(q[kElbow], m.lower_limits_rad()[kElbow]);
  EXPECT_EQ(q[kShoulderFlex], -10.0);
}

// Every impossible input throws InputError naming its key.
TEST(ArmHandModel, ImpossibleGeometryNamesTheKey) {
  struct Case {
    std::string key;
    std::function<void(Config&)> spoil;
  };
  const Case cases[] = {
      {"upper_arm_length", [](Config& c) { c.upper_arm_length = 0.0; }},
      {"forearm_length", [](Config& c) { c.forearm_length = -5.0; }},
      {"phalanges_index", [](Config& c) { c.phalanges_index[1] = 0.0; }},
      {"phalanges_thumb", [](Config& c) { c.phalanges_thumb[0] = std::nan(""); }},
      {"phalanx_radius", [](Config& c) { c.phalanx_radius = 0.0; }},
      {"elbow_limits_deg",
       [](Config& c) {
         c.elbow_limits_deg = {90.0, 10.0};
       }},
      {"finger_limits_deg",
       [](Config& c) {
         c.finger_limits_deg = {10.0, 0.0};
       }},
      {"start_arm_deg", [](Config& c) { c.start_arm_deg[3] = 0.0; }},        // elbow limit is 10°
      {"start_wrist_deg", [](Config& c) { c.start_wrist_deg[2] = 100.0; }},  // bank up to 80°
      {"knuckle_middle_rd", [](Config& c) { c.knuckle_middle_rd[1] = -10.0; }},
      {"knuckle_index_rd", [](Config& c) { c.knuckle_index_rd[0] = -100.0; }},  // ulnar of little
      {"knuckle_little_rd",
       [](Config& c) {  // little knuckle halfway on the wrist–index line
         c.knuckle_little_rd = {c.knuckle_index_rd[0] * 0.5, c.knuckle_index_rd[1] * 0.5};
       }},
      {"ik_gain", [](Config& c) { c.ik_gain = 0.0; }},
      {"ik_dls_damping",
       [](Config& c) {
         c.ik_method = "dls";
         c.ik_dls_damping = 0.0;
       }},
      {"ik_method", [](Config& c) { c.ik_method = "newton"; }},
  };
  for (const Case& tc : cases) {
    Config c;
    tc.spoil(c);
    try {
      const ArmHandModel m(c);
      ADD_FAILURE() << "no error for " << tc.key;
    } catch (const InputError& e) {
      EXPECT_EQ(e.where().key, tc.key) << e.what();
    }
  }
}

}  // namespace
}  // namespace ilgm::sim
