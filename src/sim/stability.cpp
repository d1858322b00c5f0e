// Grasp stability E and its minimization, reward and grasp type (MODEL.md §4.9, §4.10, §6).
#include "ilgm/sim/stability.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

#include "ilgm/core/error.hpp"

namespace ilgm::sim {
namespace {

/// A force tangent to the surface would slip infinitely; its ratio is capped here so E stays
/// finite (and far above any costThreshold when slipCost > 0).
constexpr double kMaxSlipRatio = 1e6;

using Mat3N = Eigen::Matrix<double, 3, kNumHandParts>;
using VecN = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kNumHandParts, 1>;
using MatN = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kNumHandParts, kNumHandParts>;

double cost_from(const ForceSystem& s, const Vec3& F, const Vec3& T, double slip_cost) {
  return (F.norm() + T.norm()) / s.n + slip_cost * s.slip;
}

StabilityResult finish(const StabilityModel& model, const ForceSystem& system, const Magnitudes& f,
                       int iterations) {
  StabilityResult r;
  r.enough_contacts = true;
  r.magnitudes = f;
  r.cost = stability_cost(model, system, f);
  r.n_contacts = system.n;
  r.iterations = iterations;
  return r;
}

// ---- the deterministic minimizer ------------------------------------------------------------
//
// Minimize h(f) = |A f| + |B f| over f >= lb (convex). The smoothed cost
// φ(f) = sqrt(|Af|² + ε²) + sqrt(|Bf|² + ε²) is smooth and convex, within 2ε of h. For large ε it
// is ≈ const + (|Af|² + |Bf|²)/(2ε): the first stage is bounded least squares. Each stage runs a
// projected Newton method (Bertsekas 1982: Newton on the free variables, the ε-active bounds
// held, Armijo backtracking along the projection arc), then ε shrinks.

struct Smoothed {
  const Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kNumHandParts>& A;
  const Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kNumHandParts>& B;
  double eps;
  double value(const VecN& f) const {
    return std::sqrt((A * f).squaredNorm() + eps * eps) +
           std::sqrt((B * f).squaredNorm() + eps * eps);
  }
};

double exact_h(const Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kNumHandParts>& A,
               const Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kNumHandParts>& B,
               const VecN& f) {
  return (A * f).norm() + (B * f).norm();
}

/// Projected Newton on φ_ε from f (in place). Returns iterations used.
int projected_newton(const Smoothed& phi, const VecN& lb, VecN& f) {
  const int n = static_cast<int>(f.size());
  int it = 0;
  for (; it < 100; ++it) {
    const Vec3 vA = phi.A * f, vB = phi.B * f;
    const double sA = std::sqrt(vA.squaredNorm() + phi.eps * phi.eps);
    const double sB = std::sqrt(vB.squaredNorm() + phi.eps * phi.eps);
    const VecN g = phi.A.transpose() * (vA / sA) + phi.B.transpose() * (vB / sB);
    // Stationarity: the projected gradient step.
    const VecN pg = f - (f - g).cwiseMax(lb);
    const double pg_norm = pg.cwiseAbs().maxCoeff();
    if (pg_norm <= 1e-13 * (1.0 + g.cwiseAbs().maxCoeff())) break;
    const double active_margin = std::min(1e-9, pg_norm);
    std::array<int, kNumHandParts> free{};
    int n_free = 0;
    for (int i = 0; i < n; ++i)
      if (!(f[i] <= lb[i] + active_margin && g[i] > 0.0)) free[n_free++] = i;
    VecN d = VecN::Zero(n);
    if (n_free > 0) {
      // Hessian of φ: Aᵀ (I/sA − vA vAᵀ/sA³) A + the same for B.
      const Mat3 WA = Mat3::Identity() / sA - vA * vA.transpose() / (sA * sA * sA);
      const Mat3 WB = Mat3::Identity() / sB - vB * vB.transpose() / (sB * sB * sB);
      const MatN H = phi.A.transpose() * WA * phi.A + phi.B.transpose() * WB * phi.B;
      MatN H_ff(n_free, n_free);
      VecN g_f(n_free);
      for (int a = 0; a < n_free; ++a) {
        g_f[a] = g[free[a]];
        for (int b = 0; b < n_free; ++b) H_ff(a, b) = H(free[a], free[b]);
      }
      // A tiny ridge keeps the solve defined where H is singular (more contacts than the six
      // force/torque components); g lies in H's range, so it does not bias the step.
      const double ridge = 1e-12 * std::max(H_ff.diagonal().maxCoeff(), 1e-300);
      H_ff.diagonal().array() += ridge;
      const VecN d_f = -H_ff.ldlt().solve(g_f);
      for (int a = 0; a < n_free; ++a) d[free[a]] = d_f[a];
    }
    const double phi0 = phi.value(f);
    // Newton decrement: the predicted decrease −g·d/2 is at rounding level, and the held
    // variables sit on their bounds: converged.
    bool held_on_bounds = true;
    for (int i = 0, a = 0; i < n; ++i) {
      if (a < n_free && free[a] == i)
        ++a;
      else
        held_on_bounds = held_on_bounds && f[i] == lb[i];
    }
    if (held_on_bounds && -g.dot(d) <= 1e-15 * phi0) break;
    auto try_direction = [&](const VecN& dir, VecN& f_new) {
      double alpha = 1.0;
      for (int k = 0; k < 60; ++k, alpha *= 0.5) {
        f_new = (f + alpha * dir).cwiseMax(lb);
        const double decrease = g.dot(f_new - f);
        if (decrease < 0.0 && phi.value(f_new) <= phi0 + 1e-4 * decrease) return true;
      }
      return false;
    };
    VecN f_new(n);
    const bool ok =
        (n_free > 0 && g.dot(d) < 0.0 && try_direction(d, f_new)) || try_direction(-g, f_new);
    if (!ok) break;
    const double step = (f_new - f).cwiseAbs().maxCoeff();
    f = f_new;
    if (step <= 1e-14 * (1.0 + f.cwiseAbs().maxCoeff())) break;
  }
  return it;
}

}  // namespace

// ---- model ----------------------------------------------------------------------------------

StabilityModel make_stability_model(const Config& config) {
  StabilityModel m;
  m.torque_scale_mu = config.torque_scale;
  m.slip_cost = config.slipCost;
  m.friction_coeff = config.friction_coeff;
  m.search = config_choice<ForceSearch>(
      "force_search", config.force_search,
      {{"stochastic", ForceSearch::kStochastic}, {"deterministic", ForceSearch::kDeterministic}});
  m.max_iterations = config.newton_MAX_IT;
  m.target = config.force_search_target;
  m.init_range = config.force_init_range;
  m.perturb_range = config.force_perturb_range;
  return m;
}

double slip_ratio(const Contact& c) {
  const double un = c.n_W.dot(c.u_force_W);
  const double tangential = (c.u_force_W - un * c.n_W).norm();
  return std::abs(un) * kMaxSlipRatio > tangential ? tangential / std::abs(un) : kMaxSlipRatio;
}

ForceSystem make_force_system(const StabilityModel& model, const ContactList& contacts,
                              const Vec3& p_object_centre_W) {
  ForceSystem s;
  s.n = contacts.count;
  for (int i = 0; i < contacts.count; ++i) {
    const Contact& c = contacts.contacts[i];
    const Vec3& u = c.u_force_W;
    const double un = c.n_W.dot(u);
    s.force_per_unit.col(i) = c.slips ? Vec3(un * c.n_W) : u;
    s.torque_per_unit.col(i) = u.cross(c.p_W - p_object_centre_W) / model.torque_scale_mu;
    s.lower[i] = c.min_magnitude;
    if (c.slips) {
      const double ratio = slip_ratio(c);
      if (ratio > model.friction_coeff) s.slip = std::max(s.slip, ratio);
    }
  }
  return s;
}

StabilityCost stability_cost(const StabilityModel& model, const ForceSystem& system,
                             const Magnitudes& f) {
  ILGM_DEMAND(system.n >= 1, "stability cost of an empty contact list");
  Magnitudes used = Magnitudes::Zero();
  used.head(system.n) = f.head(system.n);
  const Vec3 F = system.force_per_unit * used;
  const Vec3 T = system.torque_per_unit * used;
  StabilityCost c;
  c.force_norm = F.norm();
  c.torque_norm = T.norm();
  c.slip = system.slip;
  c.E = cost_from(system, F, T, model.slip_cost);
  return c;
}

// ---- the searches ---------------------------------------------------------------------------

StabilityResult stochastic_force_search(const StabilityModel& model, const ForceSystem& system,
                                        Rng& rng) {
  ILGM_DEMAND(system.n >= 1, "force search on an empty contact list");
  const int n = system.n;
  Magnitudes f = Magnitudes::Zero();
  // A start below a contact's bound (a palm_min_force above force_init_range) starts at it.
  for (int i = 0; i < n; ++i)
    f[i] = std::max(system.lower[i], rng.uniform(model.init_range[0], model.init_range[1]));
  Vec3 F = system.force_per_unit * f;
  Vec3 T = system.torque_per_unit * f;
  double E = cost_from(system, F, T, model.slip_cost);
  int it = 0;
  for (; it < model.max_iterations && E > model.target; ++it) {
    const int i = static_cast<int>(rng.uniform_int(static_cast<std::uint32_t>(n)));
    double step = rng.uniform(model.perturb_range[0], model.perturb_range[1]);
    if (rng.bernoulli(0.5)) step = -step;
    const double delta = std::max(system.lower[i], f[i] + step) - f[i];
    const Vec3 F_try = F + delta * system.force_per_unit.col(i);
    const Vec3 T_try = T + delta * system.torque_per_unit.col(i);
    const double E_try = cost_from(system, F_try, T_try, model.slip_cost);
    if (E_try > E) continue;  // undo: E rose
    f[i] += delta;
    F = F_try;
    T = T_try;
    E = E_try;
  }
  return finish(model, system, f, it);  // E recomputed from f, free of accumulated rounding
}

StabilityResult deterministic_force_search(const StabilityModel& model, const ForceSystem& system) {
  ILGM_DEMAND(system.n >= 1, "force search on an empty contact list");
  const int n = system.n;
  const Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kNumHandParts> A =
      system.force_per_unit.leftCols(n);
  const Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, kNumHandParts> B =
      system.torque_per_unit.leftCols(n);
  const VecN lb = system.lower.head(n);

  // Deterministic seeds: every magnitude at its bound; every magnitude at the middle of the
  // initial range (the stochastic search's expected start).
  VecN f = lb;
  const double mid = 0.5 * (model.init_range[0] + model.init_range[1]);
  const VecN f_mid = VecN::Constant(n, mid).cwiseMax(lb);
  if (exact_h(A, B, f_mid) < exact_h(A, B, f)) f = f_mid;

  VecN best = f;
  double best_h = exact_h(A, B, f);
  const double scale = std::max({best_h, A.cwiseAbs().maxCoeff(), B.cwiseAbs().maxCoeff(), 1e-300});
  int iterations = 0;
  for (double eps = scale; eps >= 1e-12 * scale && best_h > 1e-15 * scale; eps *= 1e-2) {
    iterations += projected_newton(Smoothed{A, B, eps}, lb, f);
    const double h = exact_h(A, B, f);
    if (h < best_h) {
      best_h = h;
      best = f;
    }
  }
  Magnitudes out = Magnitudes::Zero();
  out.head(n) = best;
  return finish(model, system, out, iterations);
}

StabilityResult minimize_stability_cost(const StabilityModel& model, const ContactList& contacts,
                                        const Vec3& p_object_centre_W, Rng& rng) {
  if (contacts.count < 2) {
    StabilityResult r;
    r.enough_contacts = false;
    r.cost.E = std::numeric_limits<double>::quiet_NaN();
    r.n_contacts = contacts.count;
    return r;
  }
  const ForceSystem system = make_force_system(model, contacts, p_object_centre_W);
  return model.search == ForceSearch::kStochastic ? stochastic_force_search(model, system, rng)
                                                  : deterministic_force_search(model, system);
}

// ---- reward and grasp type ------------------------------------------------------------------

RewardModel make_reward_model(const Config& config) {
  return RewardModel{config.costThreshold, config.reward_base, config.negReinforcement};
}

bool grasp_is_stable(const RewardModel& model, double E) { return E < model.cost_threshold; }

double grasp_reward(const RewardModel& model, double E) {
  return grasp_is_stable(model, E) ? model.reward_base - E : model.neg_reinforcement;
}

GraspType classify_grasp(const ContactList& contacts) {
  if (contacts.count == 0) return GraspType::kNone;
  bool palm = false, thumb = false, thumb_distal = false, index_distal = false,
       middle_distal = false, index_radial = false;
  unsigned fingers = 0;  // bit per Finger
  for (const Contact& c : contacts) {
    if (c.part == kPalm) {
      palm = true;
      continue;
    }
    const auto segment = static_cast<Segment>(c.part);
    const Finger finger = finger_of(segment);
    fingers |= 1u << static_cast<int>(finger);
    thumb |= finger == Finger::kThumb;
    thumb_distal |= segment == kThumbDistal;
    index_distal |= segment == kIndexDistalSeg;
    middle_distal |= segment == kMiddleDistalSeg;
    index_radial |= finger == Finger::kIndex && c.side == ContactSide::kRadial;
  }
  int n_fingers = 0;
  for (unsigned b = fingers; b != 0; b &= b - 1) ++n_fingers;
  if (palm && n_fingers >= 3) return GraspType::kPower;
  if (!palm && thumb && index_radial) return GraspType::kSide;
  if (!palm && thumb_distal && (index_distal || middle_distal)) return GraspType::kPrecision;
  return GraspType::kOther;
}

GraspEvaluation evaluate_grasp(const StabilityModel& stability, const RewardModel& reward,
                               const ContactList& contacts, const Vec3& p_object_centre_W,
                               Rng& rng) {
  GraspEvaluation g;
  g.n_contacts = contacts.count;
  g.palm_contact = contacts.palm_contact;
  g.E = std::numeric_limits<double>::quiet_NaN();
  g.reward = reward.neg_reinforcement;
  if (contacts.object_behind_palm) {
    g.outcome = Outcome::kObjectBehindPalm;
    return g;
  }
  g.stability = minimize_stability_cost(stability, contacts, p_object_centre_W, rng);
  if (!g.stability.enough_contacts) {
    g.outcome = Outcome::kTooFewContacts;
    return g;
  }
  g.E = g.stability.cost.E;
  g.reward = grasp_reward(reward, g.E);
  if (grasp_is_stable(reward, g.E)) {
    g.outcome = Outcome::kSuccess;
    g.grasp_type = classify_grasp(contacts);
  } else {
    g.outcome = Outcome::kUnstable;
  }
  return g;
}

}  // namespace ilgm::sim
