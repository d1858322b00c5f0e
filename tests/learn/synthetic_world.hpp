// tests/learn/synthetic_world.hpp — a synthetic Environment for testing the learner alone.
//
// The world has no arm: reach 1 succeeds where `reach` says so, and a grasp succeeds with the
// probability `success` gives for (condition, via-point plan, wrist plan, v) — exactly when that
// probability is >= 0.5 in deterministic mode, with that probability in Bernoulli mode (drawn
// from the Rng the learner passes, as the real world's stochastic force search would). A success
// has cost E = success_E and reward 1.5 − E (MODEL.md §4.10); a failure is kUnstable with
// E = failure_E and reward rs_neg. It also counts what the learner asked of it.
#pragma once

#include <functional>
#include <limits>
#include <map>
#include <optional>

#include "ilgm/core/rng.hpp"
#include "ilgm/sim/environment.hpp"

namespace ilgm::learn::testing {

class SyntheticWorld : public sim::Environment {
 public:
  using ReachFn = std::function<bool(const sim::Condition&, const sim::HandPositionPlan&)>;
  using SuccessFn = std::function<double(const sim::Condition&, const sim::HandPositionPlan&,
                                         const std::optional<sim::WristPlan>&, double v)>;

  explicit SyntheticWorld(SuccessFn success, ReachFn reach = {}, bool bernoulli = false)
      : success_(std::move(success)), reach_(std::move(reach)), bernoulli_(bernoulli) {}

  double success_E = 0.25;
  double failure_E = 1.0;
  double rs_neg = -0.1;
  /// A failed grasp is kUnstable (the hand touched) or, when false, kNoContact.
  bool failures_touch = true;
  /// Reward returned on every grasp instead of the rule above (fault injection), if set.
  std::optional<double> forced_reward;

  // What the learner did.
  std::int64_t set_condition_calls = 0, reach_calls = 0, grasp_calls = 0;
  std::int64_t grasps_without_via_point = 0;       ///< grasp() not preceded by a successful reach
  std::map<double, std::int64_t> reaches_by_tilt;  ///< reach calls per placed tilt (rad)
  sim::Condition condition;
  std::optional<sim::HandPositionPlan> via;

  void set_condition(const sim::Condition& c) override {
    ++set_condition_calls;
    condition = c;
    via.reset();  // the arm goes back to the start posture
  }
  bool reach_via_point(const sim::HandPositionPlan& plan) override {
    ++reach_calls;
    ++reaches_by_tilt[condition.tilt_rad];
    const bool ok = !reach_ || reach_(condition, plan);
    via = ok ? std::optional<sim::HandPositionPlan>(plan) : std::nullopt;
    return ok;
  }
  sim::AttemptResult grasp(const std::optional<sim::WristPlan>& wrist, double v,
                           Rng& rng) override {
    ++grasp_calls;
    sim::AttemptResult r;
    if (!via) {
      ++grasps_without_via_point;
      r.outcome = sim::Outcome::kNoContact;
      r.E = std::numeric_limits<double>::quiet_NaN();
      r.reward = rs_neg;
      return r;
    }
    const double p = success_(condition, *via, wrist, v);
    const bool ok = bernoulli_ ? rng.uniform01() < p : p >= 0.5;
    if (ok) {
      r.outcome = sim::Outcome::kSuccess;
      r.E = success_E;
      r.reward = 1.5 - success_E;
      r.n_contacts = 3;
      r.palm_contact = true;
      r.grasp_type = sim::GraspType::kPower;
      r.final_joints.setConstant(v);
      if (wrist) r.final_joints[sim::kWristBank] = wrist->bank_rad;
    } else if (failures_touch) {
      r.outcome = sim::Outcome::kUnstable;
      r.E = failure_E;
      r.reward = rs_neg;
      r.n_contacts = 2;
    } else {
      r.outcome = sim::Outcome::kNoContact;
      r.E = std::numeric_limits<double>::quiet_NaN();
      r.reward = rs_neg;
    }
    if (forced_reward) r.reward = *forced_reward;
    last_ = r;
    return r;
  }
  /// The last grasp's result again (the synthetic world has no hand to close again).
  sim::AttemptResult regrasp(Rng&) override {
    ++regrasp_calls;
    return last_;
  }
  std::int64_t regrasp_calls = 0;

 private:
  SuccessFn success_;
  ReachFn reach_;
  bool bernoulli_;
  sim::AttemptResult last_;
};

}  // namespace ilgm::learn::testing
