// tests/learn/reward_maps.hpp — synthetic reward maps over (bank, pitch) and (azimuth, elevation)
// and the helpers that compare a learned distribution with them.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <functional>
#include <string>

#include "ilgm/core/config.hpp"
#include "ilgm/learn/circuit.hpp"
#include "ilgm/learn/session.hpp"

namespace ilgm::learn::testing {

/// A map from normalized coordinates (x, y) in [0, 1]² to a success probability in [0, 1].
struct RewardMap {
  std::string name;
  std::function<double(double x, double y)> m;
};

inline const std::vector<RewardMap>& reward_maps() {
  static const std::vector<RewardMap> maps{
      {"disk",
       [](double x, double y) {
         return (x - 0.3) * (x - 0.3) + (y - 0.6) * (y - 0.6) < 0.25 * 0.25 ? 1.0 : 0.0;
       }},
      {"gaussian",
       [](double x, double y) {
         return std::exp(-((x - 0.7) * (x - 0.7) + (y - 0.3) * (y - 0.3)) / (2 * 0.15 * 0.15));
       }},
      {"xor", [](double x, double y) { return (x < 0.5) != (y < 0.5) ? 1.0 : 0.0; }},
      {"band", [](double x, double y) { return std::abs(x - y) < 0.15 ? 1.0 : 0.0; }},
  };
  return maps;
}

/// (value − first) / (last − first) of a Config range in degrees, value in radians.
inline double normalized(double value_rad, const std::array<double, 2>& range_deg) {
  const double a = deg_to_rad(range_deg[0]), b = deg_to_rad(range_deg[1]);
  return (value_rad - a) / (b - a);
}

/// The learned wrist distribution at α = 0 for condition 0: Σ_h Σ_v p_H(h) p_V(v) p_R(·|h, v).
inline Eigen::VectorXd marginal_p_R(const CircuitModel& m, const CircuitWeights& w) {
  CircuitBuffers b(m);
  const SparseCode& a = m.conditions.affordance_codes[0];
  hand_position_distribution(m, w, a, b);
  virtual_finger_distribution(m, w, a, b);
  const Eigen::VectorXd p_H = b.p_H, p_V = b.p_V;
  Eigen::VectorXd out = Eigen::VectorXd::Zero(m.R.size());
  for (int h = 0; h < m.H.size(); ++h) {
    for (int v = 0; v < m.V.size(); ++v) {
      if (p_H[h] * p_V[v] == 0.0) continue;
      wrist_rotation_distribution(m, w, a, h, v, b);
      out += p_H[h] * p_V[v] * b.p_R;
    }
  }
  return out;
}

inline double pearson(const Eigen::VectorXd& x, const Eigen::VectorXd& y) {
  const Eigen::ArrayXd dx = x.array() - x.mean(), dy = y.array() - y.mean();
  return (dx * dy).sum() / std::sqrt((dx * dx).sum() * (dy * dy).sum());
}

}  // namespace ilgm::learn::testing
