// Tests of the learning circuit alone: layers and codes, activations, samplers, learning rule,
// initial weights (MODEL.md §5.1–5.4).
#include "ilgm/learn/circuit.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "ilgm/core/config.hpp"
#include "ilgm/learn/layers.hpp"

namespace ilgm::learn {
namespace {

constexpr double kTol = 1e-12;

// ---- layers and codes ---------------------------------------------------------------------

TEST(Layers, EvenlySpacedCoversTheRangeAndOneUnitTakesTheGivenValue) {
  const auto v = evenly_spaced(5, -30.0, 90.0, 7.0);
  ASSERT_EQ(v.size(), 5u);
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(v[i], -30.0 + 30.0 * i, kTol);
  const auto down = evenly_spaced(3, 10.0, -180.0, 0.0);  // bank runs downward
  EXPECT_DOUBLE_EQ(down[0], 10.0);
  EXPECT_DOUBLE_EQ(down[1], -85.0);
  EXPECT_DOUBLE_EQ(down[2], -180.0);
  EXPECT_EQ(evenly_spaced(1, -30.0, 90.0, 7.0), std::vector<double>{7.0});
}

TEST(Layers, SE1bLayerSizesAndPreferredValues) {
  const Config c = preset("SE1b");
  const CircuitModel m = build_circuit_model(c);
  EXPECT_EQ(m.A_size(), 1);
  EXPECT_EQ(m.H.size(), 6 * 6 * 1);
  EXPECT_EQ(m.R.size(), 11 * 11 * 6);
  EXPECT_EQ(m.V.size(), 10);
  // H: azimuth −30..90 in 6 units, elevation −60..60, one radius unit -> hand_locRAD_single.
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(m.H.axis(0)[i], deg_to_rad(-30.0 + 24.0 * i), kTol);
    EXPECT_NEAR(m.H.axis(1)[i], deg_to_rad(-60.0 + 24.0 * i), kTol);
  }
  EXPECT_EQ(m.H.axis(2), std::vector<double>{c.hand_locRAD_single});
  // R: bank 10 -> −180, pitch −90..90, heading −45..45 in 6 units.
  EXPECT_NEAR(m.R.axis(0).front(), deg_to_rad(10.0), kTol);
  EXPECT_NEAR(m.R.axis(0).back(), deg_to_rad(-180.0), kTol);
  EXPECT_NEAR(m.R.axis(1)[5], 0.0, kTol);
  EXPECT_NEAR(m.R.axis(2)[0], deg_to_rad(-45.0), kTol);
  EXPECT_NEAR(m.R.axis(2)[5], deg_to_rad(45.0), kTol);
  // V over 0..1.
  for (int i = 0; i < 10; ++i) EXPECT_NEAR(m.V.axis(0)[i], i / 9.0, kTol);
  // Rates (Appendix 3): η_AR = η_HR = η_VR = η, η_AH = η_AV = η / MAXROTATE.
  EXPECT_DOUBLE_EQ(m.eta.AR, c.eta);
  EXPECT_DOUBLE_EQ(m.eta.HR, c.eta);
  EXPECT_DOUBLE_EQ(m.eta.VR, c.eta);
  EXPECT_DOUBLE_EQ(m.eta.AV, c.eta / c.MAXROTATE);
  EXPECT_DOUBLE_EQ(m.eta.AH, c.eta / c.MAXROTATE * c.eta_AH_factor);
  EXPECT_DOUBLE_EQ(m.reach_fail_reward, c.reach_fail_factor * c.negReinforcement);
}

TEST(Layers, SingleUnitsTakeCentreOrTheirFixedDefault) {
  Config c;
  c.hand_locMER_code_len = c.hand_locPAR_code_len = c.hand_locRAD_code_len = 1;
  c.hand_rotBANK_code_len = c.hand_rotPITCH_code_len = c.hand_rotHEADING_code_len = 1;
  c.virtual_finger_code_len = 1;
  c.hand_rotHEADING_range_deg = {-10.0, 40.0};  // centre 15, but one heading unit means 0
  const CircuitModel m = build_circuit_model(c);
  EXPECT_NEAR(m.H.axis(0)[0], deg_to_rad(30.0), kTol);  // centre of −30..90
  EXPECT_NEAR(m.H.axis(1)[0], 0.0, kTol);               // centre of −60..60
  EXPECT_DOUBLE_EQ(m.H.axis(2)[0], c.hand_locRAD_single);
  EXPECT_NEAR(m.R.axis(0)[0], deg_to_rad(-85.0), kTol);  // centre of 10..−180
  EXPECT_NEAR(m.R.axis(1)[0], 0.0, kTol);
  EXPECT_DOUBLE_EQ(m.R.axis(2)[0], 0.0);
  EXPECT_DOUBLE_EQ(m.V.axis(0)[0], 0.5);
}

TEST(Layers, UnitNumberingFirstDimensionSlowestAndRoundTrips) {
  const GridLayer g({{0, 1, 2}, {0, 1, 2, 3}, {0, 1}});
  EXPECT_EQ(g.size(), 24);
  EXPECT_EQ(g.unit({1, 0, 0}), 4 * 2);
  EXPECT_EQ(g.unit({0, 1, 0}), 2);
  EXPECT_EQ(g.unit({0, 0, 1}), 1);
  for (int u = 0; u < g.size(); ++u) {
    EXPECT_EQ(g.unit(g.coords(u)), u);
    const auto c = g.coords(u);
    for (int d = 0; d < 3; ++d) EXPECT_EQ(g.preferred(u, d), double(c[d]));
  }
  EXPECT_EQ(g.grid_distance2(g.unit({0, 0, 0}), g.unit({2, 3, 1})), 4 + 9 + 1);
}

TEST(Layers, SE1aHasNoWristRotationLayer) {
  const CircuitModel m = build_circuit_model(preset("SE1a"));
  EXPECT_FALSE(m.has_R);
  EXPECT_EQ(m.R.size(), 0);
  EXPECT_EQ(m.H.size(), 1000);
  const CircuitWeights w = initial_weights(m);
  EXPECT_EQ(w.W_AR.rows(), 0);
  EXPECT_EQ(w.W_HR.rows(), 0);
  EXPECT_EQ(w.W_HR.cols(), 1000);
  EXPECT_EQ(w.W_VR.rows(), 0);
}

TEST(Conditions, TiltGridSeenAndUnseen) {
  for (const char* name : {"SE3a", "SE3b"}) {
    const Config c = preset(name);
    const ConditionSet set = build_conditions(c);
    ASSERT_EQ(set.kind, ConditionKind::kTilt);
    ASSERT_EQ(set.size(), c.tilt_code_len);
    for (int u = 0; u < set.size(); ++u) {
      const double tilt_deg = c.minTILT + (c.maxTILT - c.minTILT) * u / (c.tilt_code_len - 1.0);
      EXPECT_NEAR(set.placements[u].tilt_rad, deg_to_rad(tilt_deg), kTol);
      EXPECT_NEAR(set.placements[u].azimuth_rad, deg_to_rad(c.object_azimuth_deg), kTol);
      EXPECT_NEAR(set.placements[u].elevation_rad, deg_to_rad(c.object_elevation_deg), kTol);
      EXPECT_DOUBLE_EQ(set.placements[u].distance_mu, c.object_distance);
      const SparseCode& a = set.affordance_codes[u];
      ASSERT_EQ(a.units.size(), 1u);
      EXPECT_EQ(a.values[0], 1.0);
      EXPECT_EQ(a.units[0], c.affordance_sees_condition ? u : 0);  // SE3a: existence only
    }
    EXPECT_EQ(set.affordance.size(), c.affordance_sees_condition ? c.tilt_code_len : 1);
  }
}

TEST(Conditions, OffGridTiltIsCodedAtTheNearestUnit) {
  const Config c = preset("SE3b");  // 0..90 deg in 10 units: 10 deg steps
  const ConditionSet set = build_conditions(c);
  sim::Condition p = set.placements[0];
  p.tilt_rad = deg_to_rad(14.0);
  EXPECT_EQ(encode_affordance(set, p).units, std::vector<int>{1});
  p.tilt_rad = deg_to_rad(16.0);
  EXPECT_EQ(encode_affordance(set, p).units, std::vector<int>{2});
  p.tilt_rad = deg_to_rad(200.0);
  EXPECT_EQ(encode_affordance(set, p).units, std::vector<int>{9});
}

TEST(Conditions, LocationBumpIsAGaussianOfGridDistance) {
  Config c = preset("SE4");
  c.obj_encode_var = 1.5;
  const ConditionSet set = build_conditions(c);
  ASSERT_EQ(set.size(), 100);
  ASSERT_EQ(set.affordance.size(), 100);
  for (int u : {0, 37, 99}) {
    EXPECT_NEAR(set.placements[u].azimuth_rad, set.grid.preferred(u, 0), kTol);
    EXPECT_NEAR(set.placements[u].elevation_rad, set.grid.preferred(u, 1), kTol);
    EXPECT_DOUBLE_EQ(set.placements[u].distance_mu,
                     0.5 * (c.obj_locRAD_range[0] + c.obj_locRAD_range[1]));
    const SparseCode& a = set.affordance_codes[u];
    ASSERT_EQ(a.units.size(), 100u);  // no entry underflows on a 10 x 10 grid
    for (std::size_t k = 0; k < a.units.size(); ++k) {
      const double expected = std::exp(-set.grid.grid_distance2(u, a.units[k]) / (2 * 1.5));
      EXPECT_NEAR(a.values[k], expected, kTol);
    }
  }
  c.obj_encode_var = 0.0;  // degenerate bump: one-hot
  const ConditionSet one_hot = build_conditions(c);
  EXPECT_EQ(one_hot.affordance_codes[37].units, std::vector<int>{37});
}

TEST(Conditions, NoneIsTheDefaultPlacement) {
  Config c;
  c.object_azimuth_deg = 12.0;
  c.object_elevation_deg = -7.0;
  c.object_distance = 1111.0;
  c.object_tilt_deg = 30.0;
  const ConditionSet set = build_conditions(c);
  ASSERT_EQ(set.size(), 1);
  EXPECT_NEAR(set.placements[0].azimuth_rad, deg_to_rad(12.0), kTol);
  EXPECT_NEAR(set.placements[0].elevation_rad, deg_to_rad(-7.0), kTol);
  EXPECT_DOUBLE_EQ(set.placements[0].distance_mu, 1111.0);
  EXPECT_NEAR(set.placements[0].tilt_rad, deg_to_rad(30.0), kTol);
}

TEST(Codes, WristBallIsTheNormalizedGaussianOfGridDistance) {
  Config c = preset("SE1b");
  c.rot_gaussian_var = 0.75;
  const CircuitModel m = build_circuit_model(c);
  CircuitBuffers b(m);
  Eigen::VectorXd y(m.R.size());
  for (int r : {0, 5, 400, m.R.size() - 1}) {
    wrist_output_code(m, r, b, y);
    double z = 0.0;
    for (int j = 0; j < m.R.size(); ++j) z += std::exp(-m.R.grid_distance2(j, r) / (2 * 0.75));
    for (int j = 0; j < m.R.size(); ++j) {
      EXPECT_NEAR(y[j], std::exp(-m.R.grid_distance2(j, r) / (2 * 0.75)) / z, 1e-15);
    }
    EXPECT_NEAR(y.sum(), 1.0, 1e-12);
    Eigen::Index argmax;
    y.maxCoeff(&argmax);
    EXPECT_EQ(argmax, r);
  }
}

TEST(Codes, DecodersReturnThePreferredValues) {
  const CircuitModel m = build_circuit_model(preset("SE3b"));  // 5 x 5 x 5 H
  const int h = m.H.unit({1, 3, 4});
  const auto plan = hand_position_plan(m, h);
  EXPECT_DOUBLE_EQ(plan.azimuth_rad, m.H.axis(0)[1]);
  EXPECT_DOUBLE_EQ(plan.elevation_rad, m.H.axis(1)[3]);
  EXPECT_DOUBLE_EQ(plan.radius_mu, 400.0);  // last of 100..400
  const int r = m.R.unit({11, 2, 0});
  const auto wrist = wrist_plan(m, r);
  EXPECT_NEAR(wrist.bank_rad, deg_to_rad(-180.0), kTol);
  EXPECT_NEAR(wrist.pitch_rad, deg_to_rad(-30.0), kTol);
  EXPECT_DOUBLE_EQ(wrist.heading_rad, 0.0);
  EXPECT_NEAR(virtual_finger_value(m, 3), 3.0 / 9.0, kTol);
}

// ---- activations (MODEL.md §5.2) ----------------------------------------------------------

TEST(Activations, RectifiedNormalization) {
  const double x[4] = {1.0, -2.0, 3.0, 0.0};
  double out[4];
  EXPECT_TRUE(rectified_normalize(x, 4, out));
  EXPECT_DOUBLE_EQ(out[0], 0.25);
  EXPECT_DOUBLE_EQ(out[1], 0.0);
  EXPECT_DOUBLE_EQ(out[2], 0.75);
  EXPECT_DOUBLE_EQ(out[3], 0.0);
  const double negative[3] = {-1.0, 0.0, -0.5};
  EXPECT_FALSE(rectified_normalize(negative, 3, out));
  for (int i = 0; i < 3; ++i) EXPECT_DOUBLE_EQ(out[i], 1.0 / 3.0);
}

/// A tiny circuit: A 1 unit, H 2 units, V 2 units, R 3 bank units.
CircuitModel tiny_model(bool use_VR) {
  Config c;
  c.hand_locMER_code_len = 2;
  c.hand_locPAR_code_len = c.hand_locRAD_code_len = 1;
  c.virtual_finger_code_len = 2;
  c.hand_rotBANK_code_len = 3;
  c.hand_rotPITCH_code_len = c.hand_rotHEADING_code_len = 1;
  c.use_VR = use_VR;
  return build_circuit_model(c);
}

TEST(Activations, HandComputedDistributions) {
  const CircuitModel m = tiny_model(true);
  CircuitWeights w = initial_weights(m);
  CircuitBuffers b(m);
  const SparseCode a{{0}, {1.0}};
  w.W_AH << 2.0, -1.0;
  w.W_AV << 1.0, 3.0;
  w.W_AR << 1.0, 2.0, -1.0;        // N: (1/3, 2/3, 0)
  w.W_HR.col(0) << 1.0, 3.0, 2.0;  // N: (1/6, 1/2, 1/3)
  w.W_VR.col(1) << 3.0, 1.0, 1.0;  // N: (3/5, 1/5, 1/5)
  hand_position_distribution(m, w, a, b);
  EXPECT_NEAR(b.p_H[0], 1.0, kTol);
  EXPECT_NEAR(b.p_H[1], 0.0, kTol);
  virtual_finger_distribution(m, w, a, b);
  EXPECT_NEAR(b.p_V[0], 0.25, kTol);
  EXPECT_NEAR(b.p_V[1], 0.75, kTol);
  // Product (1/3·1/6·3/5, 2/3·1/2·1/5, 0) = (1/30, 1/15, 0) -> (1/3, 2/3, 0).
  wrist_rotation_distribution(m, w, a, 0, 1, b);
  EXPECT_NEAR(b.p_R[0], 1.0 / 3.0, kTol);
  EXPECT_NEAR(b.p_R[1], 2.0 / 3.0, kTol);
  EXPECT_NEAR(b.p_R[2], 0.0, kTol);
  // A factor with every entry <= 0 is uniform: (1/3·3/5, 2/3·1/5, 0) -> (3/5, 2/5, 0).
  w.W_HR.col(0) << -1.0, 0.0, -2.0;
  wrist_rotation_distribution(m, w, a, 0, 1, b);
  EXPECT_NEAR(b.p_R[0], 0.6, kTol);
  EXPECT_NEAR(b.p_R[1], 0.4, kTol);
  EXPECT_NEAR(b.p_R[2], 0.0, kTol);
  // Disjoint supports: the product is all zero, so R picks uniformly.
  w.W_HR.col(0) << 1.0, 3.0, 2.0;
  w.W_VR.col(1) << 0.0, 0.0, 1.0;
  wrist_rotation_distribution(m, w, a, 0, 1, b);
  for (int j = 0; j < 3; ++j) EXPECT_NEAR(b.p_R[j], 1.0 / 3.0, kTol);
}

TEST(Activations, WithoutVRTheVFactorIsIgnored) {
  const CircuitModel m = tiny_model(false);
  CircuitWeights w = initial_weights(m);
  CircuitBuffers b(m);
  const SparseCode a{{0}, {1.0}};
  w.W_AR << 1.0, 2.0, -1.0;
  w.W_HR.col(1) << 1.0, 3.0, 2.0;
  w.W_VR.col(0) << 100.0, 0.0, 0.0;  // would dominate if it were used
  // (1/3·1/6, 2/3·1/2, 0) = (1/18, 6/18, 0) -> (1/7, 6/7, 0).
  wrist_rotation_distribution(m, w, a, 1, 0, b);
  EXPECT_NEAR(b.p_R[0], 1.0 / 7.0, kTol);
  EXPECT_NEAR(b.p_R[1], 6.0 / 7.0, kTol);
  EXPECT_NEAR(b.p_R[2], 0.0, kTol);
}

TEST(Activations, SparseInputDriveEqualsTheDenseProduct) {
  Config c = preset("SE4");
  c.obj_locMER_code_len = c.obj_locPAR_code_len = 4;
  c.hand_rotBANK_code_len = 3;
  c.hand_rotPITCH_code_len = 2;
  c.hand_rotHEADING_code_len = 2;
  const CircuitModel m = build_circuit_model(c);
  CircuitWeights w = initial_weights(m);
  Rng rng(5);
  for (auto* W : {&w.W_AH, &w.W_AV, &w.W_AR, &w.W_HR, &w.W_VR}) {
    for (Eigen::Index i = 0; i < W->size(); ++i) W->data()[i] = rng.uniform(-0.2, 1.0);
  }
  CircuitBuffers b(m);
  const SparseCode& a = m.conditions.affordance_codes[6];
  Eigen::VectorXd dense = Eigen::VectorXd::Zero(m.A_size());
  for (std::size_t k = 0; k < a.units.size(); ++k) dense[a.units[k]] = a.values[k];
  auto N = [](const Eigen::VectorXd& x) {
    Eigen::VectorXd out(x.size());
    rectified_normalize(x.data(), int(x.size()), out.data());
    return out;
  };
  hand_position_distribution(m, w, a, b);
  EXPECT_LT((b.p_H - N(w.W_AH * dense)).cwiseAbs().maxCoeff(), kTol);
  virtual_finger_distribution(m, w, a, b);
  EXPECT_LT((b.p_V - N(w.W_AV * dense)).cwiseAbs().maxCoeff(), kTol);
  const int h = 2, v = 7;
  wrist_rotation_distribution(m, w, a, h, v, b);
  const Eigen::VectorXd expected =
      N(N(w.W_AR * dense).cwiseProduct(N(w.W_HR.col(h))).cwiseProduct(N(w.W_VR.col(v))));
  EXPECT_LT((b.p_R - expected).cwiseAbs().maxCoeff(), kTol);
}

TEST(Activations, InitialWeightsAreUniformRowsAndGiveUniformDistributions) {
  for (const char* name : {"SE1b", "SE3b", "SE4"})
    for (const char* init : {"fan_out", "fan_in"}) {
      Config c = preset(name);
      c.initial_weights = init;
      const CircuitModel m = build_circuit_model(c);
      const CircuitWeights w = initial_weights(m);
      const bool fan_out = std::string(init) == "fan_out";
      for (const auto* W : {&w.W_AH, &w.W_AV, &w.W_AR, &w.W_HR, &w.W_VR}) {
        // fan_out: each pre-synaptic unit's weights onto the layer (a column of post x pre W)
        // have norm 1; fan_in: each post-synaptic unit's incoming row.
        const Eigen::Index n = fan_out ? W->cols() : W->rows();
        for (Eigen::Index i = 0; i < n; ++i) {
          const Eigen::VectorXd v =
              fan_out ? Eigen::VectorXd(W->col(i)) : Eigen::VectorXd(W->row(i).transpose());
          EXPECT_NEAR(v.norm(), 1.0, kTol);
          EXPECT_EQ(v.maxCoeff(), v.minCoeff());
        }
      }
      CircuitBuffers b(m);
      for (int cond : {0, m.conditions.size() - 1}) {
        const SparseCode& a = m.conditions.affordance_codes[cond];
        hand_position_distribution(m, w, a, b);
        EXPECT_LT((b.p_H.array() - 1.0 / m.H.size()).abs().maxCoeff(), kTol) << name;
        virtual_finger_distribution(m, w, a, b);
        EXPECT_LT((b.p_V.array() - 1.0 / m.V.size()).abs().maxCoeff(), kTol) << name;
        for (int h : {0, m.H.size() - 1}) {
          wrist_rotation_distribution(m, w, a, h, m.V.size() / 2, b);
          EXPECT_LT((b.p_R.array() - 1.0 / m.R.size()).abs().maxCoeff(), kTol) << name;
        }
      }
    }
}

// ---- picking (MODEL.md §5.3) ---------------------------------------------------------------

/// Pearson chi-square of observed counts against expected probabilities (categories with
/// probability 0 must be empty: a draw there is a failure, reported as infinity).
double chi_square(const std::vector<std::int64_t>& counts, const std::vector<double>& p,
                  std::int64_t n, int* dof) {
  double chi2 = 0.0;
  *dof = -1;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p[i] == 0.0) {
      if (counts[i] != 0) return INFINITY;
      continue;
    }
    const double e = p[i] * double(n);
    chi2 += (counts[i] - e) * (counts[i] - e) / e;
    ++*dof;
  }
  return chi2;
}
/// Upper 0.1 % points of chi-square (dof 1..9).
double chi2_critical_0001(int dof) {
  static const double table[] = {0, 10.83, 13.82, 16.27, 18.47, 20.52, 22.46, 24.32, 26.12, 27.88};
  return table[dof];
}

std::vector<double> normalized(std::vector<double> w) {
  double s = 0;
  for (double x : w) s += x;
  for (double& x : w) x /= s;
  return w;
}

std::vector<std::int64_t> draw_counts(const std::vector<double>& p, double alpha, Sampler sampler,
                                      std::int64_t n, std::uint64_t seed) {
  Rng rng(seed);
  std::vector<int> scratch;
  std::vector<std::int64_t> counts(p.size(), 0);
  for (std::int64_t i = 0; i < n; ++i) {
    ++counts[pick_unit(p.data(), int(p.size()), alpha, sampler, 5, rng, scratch)];
  }
  return counts;
}

/// The exact winner distribution of the "firing" sampler: unit i fires with q_i = p_i / max p
/// independently; the winner is uniform among those that fired, so
/// P(i) = q_i · E[1 / (1 + K_i)], K_i the number of other units that fired (Poisson-binomial).
/// The unit with the largest p always fires, so the uniform fallback never happens.
std::vector<double> firing_winner_distribution(const std::vector<double>& p) {
  double max_p = 0;
  for (double x : p) max_p = std::max(max_p, x);
  const std::size_t n = p.size();
  std::vector<double> out(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    std::vector<double> k_dist{1.0};  // distribution of K_i
    for (std::size_t j = 0; j < n; ++j) {
      if (j == i) continue;
      const double q = p[j] / max_p;
      std::vector<double> next(k_dist.size() + 1, 0.0);
      for (std::size_t k = 0; k < k_dist.size(); ++k) {
        next[k] += k_dist[k] * (1 - q);
        next[k + 1] += k_dist[k] * q;
      }
      k_dist = next;
    }
    double e = 0;
    for (std::size_t k = 0; k < k_dist.size(); ++k) e += k_dist[k] / double(k + 1);
    out[i] = p[i] / max_p * e;
  }
  return out;
}

TEST(Picking, CategoricalFrequenciesMatchTheDistribution) {
  const auto p = normalized({1, 2, 3, 4, 0, 5, 1, 8});
  const std::int64_t n = 80000;
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    const auto counts = draw_counts(p, 0.0, Sampler::kCategorical, n, seed);
    int dof = 0;
    const double chi2 = chi_square(counts, p, n, &dof);
    EXPECT_LT(chi2, chi2_critical_0001(dof)) << "seed " << seed;
  }
}

TEST(Picking, FiringFrequenciesMatchItsExactWinnerDistribution) {
  const auto p = normalized({1, 2, 3, 4, 0, 5, 1, 8});
  const auto expected = firing_winner_distribution(p);
  double total = 0;
  for (double x : expected) total += x;
  EXPECT_NEAR(total, 1.0, 1e-12);  // identity: some unit always wins in the first round
  const std::int64_t n = 80000;
  for (std::uint64_t seed : {4u, 5u}) {
    const auto counts = draw_counts(p, 0.0, Sampler::kFiring, n, seed);
    int dof = 0;
    const double chi2 = chi_square(counts, expected, n, &dof);
    EXPECT_LT(chi2, chi2_critical_0001(dof)) << "seed " << seed;
    // The firing winner distribution is not p itself (it flattens p), and the test sees that.
    const double chi2_vs_p = chi_square(counts, p, n, &dof);
    EXPECT_GT(chi2_vs_p, 10 * chi2_critical_0001(dof)) << "seed " << seed;
  }
  // Two units of equal probability always both fire: the firing sampler is then exact.
  const auto two = firing_winner_distribution({0.5, 0.5});
  EXPECT_NEAR(two[0], 0.5, 1e-15);
}

TEST(Picking, RandomnessMixesUniformAndSampled) {
  const auto p = normalized({1, 0, 3, 6});
  const double alpha = 0.3;
  std::vector<double> expected(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) expected[i] = alpha / p.size() + (1 - alpha) * p[i];
  const std::int64_t n = 60000;
  int dof = 0;
  const auto counts = draw_counts(p, alpha, Sampler::kCategorical, n, 9);
  const double chi2 = chi_square(counts, expected, n, &dof);
  EXPECT_LT(chi2, chi2_critical_0001(dof));
  const auto uniform = draw_counts(p, 1.0, Sampler::kCategorical, n, 10);
  const double chi2_uniform = chi_square(uniform, {0.25, 0.25, 0.25, 0.25}, n, &dof);
  EXPECT_LT(chi2_uniform, chi2_critical_0001(dof));
}

// ---- learning rule (MODEL.md §5.4) ---------------------------------------------------------

/// A location-conditioned circuit (sparse, non-one-hot A) with random non-uniform weights.
struct LearningFixture {
  Config c;
  CircuitModel m;
  CircuitWeights w;
  LearningFixture(bool use_VR = true) {
    c = preset("SE4");
    c.obj_locMER_code_len = c.obj_locPAR_code_len = 3;
    c.hand_locMER_code_len = c.hand_locPAR_code_len = 2;
    c.virtual_finger_code_len = 3;
    c.hand_rotBANK_code_len = 3;
    c.hand_rotPITCH_code_len = c.hand_rotHEADING_code_len = 2;
    c.MAXROTATE = 4;
    c.eta = 0.5;
    c.eta_AH_factor = 5.0;
    c.use_VR = use_VR;
    m = build_circuit_model(c);
    w = initial_weights(m);
    Rng rng(77);
    for (auto* W : {&w.W_AH, &w.W_AV, &w.W_AR, &w.W_HR, &w.W_VR}) {
      for (Eigen::Index i = 0; i < W->size(); ++i) W->data()[i] = rng.uniform(-1.0, 1.0);
    }
  }
  Eigen::VectorXd dense_a(int condition) const {
    const SparseCode& a = m.conditions.affordance_codes[condition];
    Eigen::VectorXd x = Eigen::VectorXd::Zero(m.A_size());
    for (std::size_t k = 0; k < a.units.size(); ++k) x[a.units[k]] = a.values[k];
    return x;
  }
};

Eigen::VectorXd one_hot(int n, int i) {
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
  x[i] = 1.0;
  return x;
}

TEST(LearningRule, GraspUpdateIsEtaRewardOuterProductOnAllFiveConnections) {
  for (bool use_VR : {true, false}) {
    LearningFixture f(use_VR);
    const CircuitModel& m = f.m;
    EXPECT_DOUBLE_EQ(m.eta.AH, 0.5 / 4 * 5);
    EXPECT_DOUBLE_EQ(m.eta.AV, 0.5 / 4);
    const int condition = 4, h = 3, v = 1, r = 7;
    const double rs = 0.7;
    CircuitBuffers b(m);
    Eigen::VectorXd y(m.R.size());
    wrist_output_code(m, r, b, y);
    const CircuitWeights before = f.w;
    ASSERT_TRUE(learn_grasp(m, m.conditions.affordance_codes[condition], h, v, y, rs, f.w));
    const Eigen::VectorXd a = f.dense_a(condition);
    const Eigen::VectorXd hh = one_hot(m.H.size(), h), vv = one_hot(m.V.size(), v);
    auto max_diff = [](const Eigen::MatrixXd& x, const Eigen::MatrixXd& y) {
      return (x - y).cwiseAbs().maxCoeff();
    };
    EXPECT_LT(max_diff(f.w.W_AH, before.W_AH + 0.5 / 4 * 5 * rs * hh * a.transpose()), kTol);
    EXPECT_LT(max_diff(f.w.W_AV, before.W_AV + 0.5 / 4 * rs * vv * a.transpose()), kTol);
    EXPECT_LT(max_diff(f.w.W_AR, before.W_AR + 0.5 * rs * y * a.transpose()), kTol);
    EXPECT_LT(max_diff(f.w.W_HR, before.W_HR + 0.5 * rs * y * hh.transpose()), kTol);
    if (use_VR) {
      EXPECT_LT(max_diff(f.w.W_VR, before.W_VR + 0.5 * rs * y * vv.transpose()), kTol);
    } else {
      EXPECT_EQ(f.w.W_VR, before.W_VR);  // switched off: not learned
    }
  }
}

// A grasp and its re-enclosures are learned in one pass (session.cpp); each weight must end with
// the bits of the same updates applied one reward at a time, in order, as the rule is written.
TEST(LearningRule, RepeatedGraspUpdateEqualsTheUpdatesOneByOneBitForBit) {
  LearningFixture f;
  f.c.hand_rotPITCH_code_len = 3;  // R of 3·3·2 = 18 units: not a multiple of four
  f.m = build_circuit_model(f.c);
  f.w = initial_weights(f.m);
  Rng rng(5);
  for (auto* W : {&f.w.W_AH, &f.w.W_AV, &f.w.W_AR, &f.w.W_HR, &f.w.W_VR}) {
    for (Eigen::Index i = 0; i < W->size(); ++i) W->data()[i] = rng.uniform(-1.0, 1.0);
  }
  const CircuitModel& m = f.m;
  ASSERT_EQ(m.R.size() % 4, 2);
  const int condition = 5, h = 2, v = 2, r = 11;
  CircuitBuffers b(m);
  Eigen::VectorXd y(m.R.size());
  wrist_output_code(m, r, b, y);
  std::vector<double> rewards;
  for (int k = 0; k < 30; ++k) rewards.push_back(rng.uniform(-1.0, 1.5));
  const SparseCode& a = m.conditions.affordance_codes[condition];

  CircuitWeights one_by_one = f.w;
  for (double rs : rewards) {
    for (std::size_t k = 0; k < a.units.size(); ++k) {
      one_by_one.W_AH(h, a.units[k]) += (m.eta.AH * rs) * a.values[k];
      one_by_one.W_AV(v, a.units[k]) += (m.eta.AV * rs) * a.values[k];
      one_by_one.W_AR.col(a.units[k]) += (m.eta.AR * rs * a.values[k]) * y;
    }
    one_by_one.W_HR.col(h) += (m.eta.HR * rs) * y;
    one_by_one.W_VR.col(v) += (m.eta.VR * rs) * y;
  }
  CircuitWeights repeated = f.w;
  ASSERT_TRUE(learn_grasp_repeated(m, a, h, v, y, rewards.data(), rewards.size(), repeated));
  EXPECT_EQ(repeated.W_AH, one_by_one.W_AH);
  EXPECT_EQ(repeated.W_AV, one_by_one.W_AV);
  EXPECT_EQ(repeated.W_AR, one_by_one.W_AR);
  EXPECT_EQ(repeated.W_HR, one_by_one.W_HR);
  EXPECT_EQ(repeated.W_VR, one_by_one.W_VR);
  EXPECT_NE(repeated.W_AR, f.w.W_AR);

  CircuitWeights singly = f.w;
  for (double rs : rewards) ASSERT_TRUE(learn_grasp(m, a, h, v, y, rs, singly));
  EXPECT_EQ(singly.W_AR, one_by_one.W_AR);
  EXPECT_EQ(singly.W_HR, one_by_one.W_HR);
}

TEST(LearningRule, ReachFailureTeachesAToHOnly) {
  LearningFixture f;
  const CircuitModel& m = f.m;
  const CircuitWeights before = f.w;
  const int condition = 2, h = 1;
  ASSERT_TRUE(learn_reach_failure(m, m.conditions.affordance_codes[condition], h, f.w));
  const double rs = f.c.reach_fail_factor * f.c.negReinforcement;
  const Eigen::MatrixXd expected =
      before.W_AH + m.eta.AH * rs * one_hot(m.H.size(), h) * f.dense_a(condition).transpose();
  EXPECT_LT((f.w.W_AH - expected).cwiseAbs().maxCoeff(), kTol);
  EXPECT_EQ(f.w.W_AV, before.W_AV);
  EXPECT_EQ(f.w.W_AR, before.W_AR);
  EXPECT_EQ(f.w.W_HR, before.W_HR);
  EXPECT_EQ(f.w.W_VR, before.W_VR);
}

TEST(LearningRule, WithoutRLayerOnlyAHAndAVLearn) {
  const CircuitModel m = build_circuit_model(preset("SE1a"));
  CircuitWeights w = initial_weights(m);
  const CircuitWeights before = w;
  const Eigen::VectorXd no_code;
  ASSERT_TRUE(learn_grasp(m, m.conditions.affordance_codes[0], 17, 4, no_code, 1.25, w));
  Eigen::MatrixXd expected_AH = before.W_AH, expected_AV = before.W_AV;
  expected_AH(17, 0) += m.eta.AH * 1.25;
  expected_AV(4, 0) += m.eta.AV * 1.25;
  EXPECT_EQ(w.W_AH, expected_AH);
  EXPECT_EQ(w.W_AV, expected_AV);
  EXPECT_EQ(w.W_AR.size(), 0);
  EXPECT_EQ(w.W_HR.size(), 0);
  EXPECT_EQ(w.W_VR.size(), 0);
}

TEST(LearningRule, NonFiniteResultIsReported) {
  LearningFixture f;
  CircuitBuffers b(f.m);
  Eigen::VectorXd y(f.m.R.size());
  wrist_output_code(f.m, 0, b, y);
  EXPECT_FALSE(learn_grasp(f.m, f.m.conditions.affordance_codes[0], 0, 0, y,
                           std::numeric_limits<double>::infinity(), f.w));
  EXPECT_FALSE(all_finite(f.w));
}

// ---- the memory bound ------------------------------------------------------------------------

/// What the built circuit of `c` actually holds: the five matrices' entries, and the affordance
/// code entries of its conditions and tests.
struct Built {
  std::uint64_t weights = 0, code_entries = 0, tests = 0;
};
Built built(const Config& c) {
  const CircuitModel m = build_circuit_model(c);
  const CircuitWeights w = initial_weights(m);
  Built b;
  for (const auto* W : {&w.W_AH, &w.W_AV, &w.W_AR, &w.W_HR, &w.W_VR}) b.weights += W->size();
  for (const auto& code : m.conditions.affordance_codes) b.code_entries += code.units.size();
  for (const auto& t : m.conditions.tests) b.code_entries += t.affordance_code.units.size();
  b.tests = m.conditions.tests.size();
  return b;
}

TEST(MemoryBound, TheEstimateCountsTheMatricesTheCircuitBuilds) {
  std::vector<Config> configs;
  for (const auto& name : preset_names()) configs.push_back(preset(name));
  Config location = preset("SE4");  // a Gaussian bump over a 5 x 4 x 3 location grid
  location.obj_locMER_code_len = 5, location.obj_locPAR_code_len = 4;
  location.obj_locRAD_code_len = 3, location.obj_encode_var = 2.0;
  location.test_conditions = "both";
  configs.push_back(location);
  Config tilt = preset("SE3b");
  tilt.tilt_code_len = 17, tilt.hand_locRAD_code_len = 3, tilt.virtual_finger_code_len = 7;
  configs.push_back(tilt);
  for (const Config& c : configs) {
    SCOPED_TRACE(c.condition + " " + std::to_string(c.hand_locMER_code_len));
    const Built b = built(c);
    const std::uint64_t estimate = learner_memory_bytes(c);
    // five copies of every weight; codes and tests on top; no more than 64 KiB besides
    EXPECT_GE(estimate, 5 * 8 * b.weights + 12 * b.code_entries);
    EXPECT_LE(estimate, 5 * 8 * b.weights + 12 * b.code_entries + 2048 * (b.tests + 1) + 65536);
    EXPECT_LT(estimate, std::uint64_t{4} << 20);  // the paper's layouts: at most 3.6 MiB
    EXPECT_NO_THROW(check_learner_memory(c));
  }
}

TEST(MemoryBound, TooLargeLayersNameTheirKeysAndWhatTheyNeed) {
  Config c = preset("SE1a");  // no R layer: W_AH [H x 1] dominates
  c.hand_locMER_code_len = c.hand_locPAR_code_len = 1000;
  c.hand_locRAD_code_len = 20;  // 2 * 10^7 H units: 5 * 8 * 2e7 = 763 MiB of W_AH, fits
  EXPECT_NO_THROW(check_learner_memory(c));
  EXPECT_LE(learner_memory_bytes(c), kMaxLearnerBytes);
  c.hand_locRAD_code_len = 60;  // 6 * 10^7: 2.2 GiB of W_AH alone
  EXPECT_GT(learner_memory_bytes(c), kMaxLearnerBytes);
  try {
    check_learner_memory(c);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.where().key, "hand_locMER_code_len");
    const std::string msg = e.what();
    EXPECT_NE(msg.find("more than the limit of 2.0 GiB per learner"), std::string::npos) << msg;
    EXPECT_NE(msg.find("W_AH [H x A = 60000000 x 1] alone needs 2.2 GiB, from "
                       "hand_locMER_code_len = 1000, hand_locPAR_code_len = 1000, "
                       "hand_locRAD_code_len = 60"),
              std::string::npos)
        << msg;
  }
  // The largest key values saturate instead of wrapping around.
  Config huge = preset("SE4");
  for (auto* len :
       {&huge.hand_locMER_code_len, &huge.hand_locPAR_code_len, &huge.hand_locRAD_code_len,
        &huge.hand_rotBANK_code_len, &huge.hand_rotPITCH_code_len, &huge.hand_rotHEADING_code_len,
        &huge.obj_locMER_code_len, &huge.obj_locPAR_code_len, &huge.obj_locRAD_code_len}) {
    *len = 1000;
  }
  huge.affordance_sees_condition = true;
  EXPECT_EQ(learner_memory_bytes(huge), std::numeric_limits<std::uint64_t>::max());
  // A location grid seen by A: the conditions' Gaussian codes (O(conditions²)) are counted.
  Config grid = preset("SE4");
  grid.affordance_sees_condition = true;
  grid.obj_locMER_code_len = grid.obj_locPAR_code_len = grid.obj_locRAD_code_len = 50;
  try {
    check_learner_memory(grid);
    FAIL() << "no error";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("the input conditions and their tests (125000 conditions"),
              std::string::npos)
        << msg;
    EXPECT_NE(msg.find("obj_locMER_code_len = 50"), std::string::npos) << msg;
  }
}

}  // namespace
}  // namespace ilgm::learn
