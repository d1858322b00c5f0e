#include "ilgm/learn/babble.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "ilgm/core/rng.hpp"
#include "ilgm/learn/circuit.hpp"
#include "ilgm/sim/stability.hpp"
#include "ilgm/sim/world.hpp"

namespace ilgm::learn {
namespace {

int uniform_unit(int n, Rng& rng) {
  return static_cast<int>(rng.uniform_int(static_cast<std::uint32_t>(n)));
}

void count_evaluated(const Config& config, const sim::AttemptTrace& trace, BabbleStats& s) {
  const sim::ContactList& list = trace.contacts;
  const sim::StabilityCost& cost = trace.evaluation.stability.cost;
  const int n = list.count;
  ++s.evaluated;
  s.contacts_per_grasp.push_back(n);
  s.force_part.push_back(cost.force_norm / n);
  s.torque_part.push_back(cost.torque_norm / n);
  s.slip_part.push_back(config.slipCost * cost.slip);
  if (cost.E - config.slipCost * cost.slip < config.costThreshold) ++s.stable_without_slip;
  bool thumb = false;
  for (const sim::Contact& c : list) {
    if (c.part == sim::kPalm) {
      ++(c.virtual_palm ? s.palm_virtual : s.palm_touching);
      continue;
    }
    thumb |= sim::finger_of(static_cast<sim::Segment>(c.part)) == sim::Finger::kThumb;
    const int side = static_cast<int>(c.side);
    ++s.side_contacts[side];
    if (sim::slip_ratio(c) > config.friction_coeff) ++s.side_outside_cone[side];
  }
  s.with_thumb += thumb;
  s.fingers_push_away += list.finger_push_along_palm > 0.0;
  const sim::GraspType type = sim::classify_grasp(list);
  if (type != sim::GraspType::kNone) {
    ++s.evaluated_types[static_cast<int>(type)];
    s.stable_types[static_cast<int>(type)] += trace.evaluation.outcome == sim::Outcome::kSuccess;
  }
}

}  // namespace

BabbleStats babble(const Config& config, std::int64_t attempts, std::uint64_t seed) {
  validate(config);
  const CircuitModel m = build_circuit_model(config);
  const sim::WorldModel model(config);
  sim::GraspWorld world(model);
  sim::AttemptTrace trace;
  world.set_trace(&trace);
  Rng rng(seed);
  BabbleStats s;
  int placed = -1;
  for (std::int64_t k = 0; k < attempts; ++k) {
    ++s.attempts;
    const int condition = uniform_unit(m.conditions.size(), rng);
    if (condition != placed) {
      world.set_condition(m.conditions.placements[condition]);
      placed = condition;
    }
    const int h = uniform_unit(m.H.size(), rng);
    if (!world.reach_via_point(hand_position_plan(m, h))) {
      ++s.outcomes[static_cast<int>(sim::Outcome::kReach1Failed)];
      continue;
    }
    const int v = uniform_unit(m.V.size(), rng);
    std::optional<sim::WristPlan> wrist;
    if (m.has_R) wrist = wrist_plan(m, uniform_unit(m.R.size(), rng));
    const sim::AttemptResult r = world.grasp(wrist, virtual_finger_value(m, v), rng);
    ++s.outcomes[static_cast<int>(r.outcome)];
    if (r.outcome == sim::Outcome::kSuccess || r.outcome == sim::Outcome::kUnstable)
      count_evaluated(config, trace, s);
    if (r.outcome == sim::Outcome::kSuccess && r.grasp_type != sim::GraspType::kNone)
      ++s.grasp_types[static_cast<int>(r.grasp_type)];
  }
  return s;
}

double quantile(std::vector<double> values, double q) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  const auto k = static_cast<std::size_t>(std::lround(q * double(values.size() - 1)));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k), values.end());
  return values[k];
}

}  // namespace ilgm::learn
