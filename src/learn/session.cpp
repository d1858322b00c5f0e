#include "ilgm/learn/session.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "ilgm/core/error.hpp"

namespace ilgm::learn {


namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void count_grasp(GraspCounts& counts, sim::GraspType type) {
  const int index = static_cast<int>(type);
  if (index >= 0 && index < sim::kNumGraspTypes) ++counts[index];
}

/// Sums of one learning-curve block.
struct BlockAccumulator {
  std::int64_t attempts = 0, successes = 0, reach1_failures = 0, no_contact = 0,
               hand_in_object = 0, n_E = 0;
  double reward_sum = 0.0, E_sum = 0.0;
  GraspCounts grasp_counts{};

  void add(sim::Outcome outcome, double E, double reward, sim::GraspType type) {
    ++attempts;
    reward_sum += reward;
    if (std::isfinite(E)) {
      E_sum += E;
      ++n_E;
    }
    if (outcome == sim::Outcome::kSuccess) {
      ++successes;
      count_grasp(grasp_counts, type);
    } else if (outcome == sim::Outcome::kReach1Failed) {
      ++reach1_failures;
    } else if (outcome == sim::Outcome::kNoContact) {
      ++no_contact;
    } else if (outcome == sim::Outcome::kHandInObject) {
      ++hand_in_object;
    }
  }
  BlockStats stats(std::int64_t block, std::int64_t first_attempt) const {
    BlockStats s;
    s.block = block;
    s.first_attempt = first_attempt;
    s.attempts = attempts;
    s.successes = successes;
    s.success_rate = attempts > 0 ? double(successes) / double(attempts) : 0.0;
    s.mean_reward = attempts > 0 ? reward_sum / double(attempts) : 0.0;
    s.mean_E = n_E > 0 ? E_sum / double(n_E) : kNaN;
    s.reach1_failures = reach1_failures;
    s.no_contact = no_contact;
    s.hand_in_object = hand_in_object;
    s.grasp_counts = grasp_counts;
    return s;
  }
};

std::string at_attempt(std::int64_t attempt) { return "attempt " + std::to_string(attempt) + ": "; }

}  // namespace

namespace {

/// Runs `trials` test trials over tests[first, first + n) of `m.conditions` (trial t on
/// condition first + floor(t · n / trials), placed when it changes), adding each trial to its
/// condition's entry of `out` and to the totals. Returns the E sum and count for the mean.
struct SetTotals {
  std::int64_t trials = 0, successes = 0, n_E = 0;
  double E_sum = 0.0;
  GraspCounts grasp_counts{};
};

SetTotals run_test_trials(const CircuitModel& m, const CircuitWeights& w, sim::Environment& world,
                          int first, int n, std::int64_t trials, Rng& rng, CircuitBuffers& b,
                          std::vector<ConditionResult>& out, std::vector<double>& E_sums,
                          std::vector<std::int64_t>& E_counts) {
  SetTotals totals;
  if (n <= 0) return totals;
  int placed = -1;
  for (std::int64_t t = 0; t < trials; ++t) {
    const int c = first + static_cast<int>(t * n / trials);
    const TestCondition& tc = m.conditions.tests[c];
    if (c != placed) {
      world.set_condition(tc.placement);
      placed = c;
    }
    ConditionResult& r = out[c];
    ++r.trials;
    ++totals.trials;
    const SparseCode& a = tc.affordance_code;
    hand_position_distribution(m, w, a, b);
    const int h =
        pick_unit(b.p_H.data(), m.H.size(), 0.0, m.sampler, m.firing_max_tries, rng, b.fired);
    if (!world.reach_via_point(hand_position_plan(m, h))) {
      ++r.outcomes[static_cast<int>(sim::Outcome::kReach1Failed)];
      continue;
    }
    virtual_finger_distribution(m, w, a, b);
    const int v =
        pick_unit(b.p_V.data(), m.V.size(), 0.0, m.sampler, m.firing_max_tries, rng, b.fired);
    std::optional<sim::WristPlan> wrist;
    if (m.has_R) {
      wrist_rotation_distribution(m, w, a, h, v, b);
      const int rr =
          pick_unit(b.p_R.data(), m.R.size(), 0.0, m.sampler, m.firing_max_tries, rng, b.fired);
      wrist = wrist_plan(m, rr);
    }
    const sim::AttemptResult result = world.grasp(wrist, virtual_finger_value(m, v), rng);
    ++r.outcomes[static_cast<int>(result.outcome)];
    if (std::isfinite(result.E)) {
      totals.E_sum += result.E;
      ++totals.n_E;
      E_sums[c] += result.E;
      ++E_counts[c];
    }
    if (result.outcome == sim::Outcome::kSuccess) {
      ++totals.successes;
      ++r.successes;
      count_grasp(totals.grasp_counts, result.grasp_type);
      count_grasp(r.grasp_counts, result.grasp_type);
    }
  }
  return totals;
}

double ratio(std::int64_t num, std::int64_t den) {
  return den > 0 ? double(num) / double(den) : kNaN;
}

}  // namespace

TestPoint evaluate_weights(const CircuitModel& m, const CircuitWeights& w, sim::Environment& world,
                           std::int64_t trials, Rng& rng, Rng& offgrid_rng, CircuitBuffers& b) {
  ILGM_DEMAND(trials >= 1, "test mode needs at least one trial");
  const ConditionSet& set = m.conditions;
  const std::size_t n = set.tests.size();
  TestPoint tp;
  tp.conditions.resize(n);
  for (std::size_t c = 0; c < n; ++c) {
    ConditionResult& r = tp.conditions[c];
    r.placement = set.tests[c].placement;
    r.on_grid = set.tests[c].on_grid;
    r.grid_position = set.tests[c].grid_position;
  }
  std::vector<double> E_sums(n, 0.0);
  std::vector<std::int64_t> E_counts(n, 0);
  const SetTotals on = run_test_trials(m, w, world, 0, set.training_tests, trials, rng, b,
                                       tp.conditions, E_sums, E_counts);
  const SetTotals off = run_test_trials(m, w, world, set.training_tests, set.offgrid_tests(),
                                        trials, offgrid_rng, b, tp.conditions, E_sums, E_counts);
  tp.trials = on.trials;
  tp.successes = on.successes;
  tp.success_rate = ratio(on.successes, on.trials);
  tp.mean_E = on.n_E > 0 ? on.E_sum / double(on.n_E) : kNaN;
  tp.grasp_counts = on.grasp_counts;
  tp.offgrid_trials = off.trials;
  tp.offgrid_successes = off.successes;
  tp.offgrid_success_rate = ratio(off.successes, off.trials);
  for (std::size_t c = 0; c < n; ++c) {
    ConditionResult& r = tp.conditions[c];
    r.success_rate = ratio(r.successes, r.trials);
    r.mean_E = E_counts[c] > 0 ? E_sums[c] / double(E_counts[c]) : kNaN;
    r.modes = learned_modes(m, w, set.tests[c].affordance_code, b);
  }
  return tp;
}

Learner::Learner(const Config& config, std::uint64_t seed)
    : Learner(
          [&config] {
            validate(config);
            return std::make_shared<const CircuitModel>(build_circuit_model(config));
          }(),
          config, seed) {}

Learner::Learner(std::shared_ptr<const CircuitModel> model, const Config& config,
                 std::uint64_t seed)
    : model_(std::move(model)),
      config_(config),
      seed_(seed),
      rng_(seed),
      posture_rng_(derive_seed({seed, kPostureStreamTag})),
      weights_(initial_weights(*model_)),
      buffers_(*model_) {
  ILGM_DEMAND(config_.MAXBABBLE >= 1 && config_.MAXROTATE >= 1 && config_.MAXREACH >= 1,
              "session counts must be positive");
  ILGM_DEMAND(
      config_.snapshot_every >= 1 && config_.curve_block >= 1 && config_.test_attempts >= 1,
      "snapshot_every, curve_block and test_attempts must be positive");
  ILGM_DEMAND(config_.posture_samples >= 0, "posture_samples must not be negative");
}

SessionSummary Learner::run(sim::Environment& world, ResultSink& sink,
                            const std::atomic<bool>* stop, const ProgressFn& progress) {
  ILGM_DEMAND(!ran_, "a Learner runs one session");
  ran_ = true;
  const CircuitModel& m = *model_;
  const Config& s = config_;
  // Extra evaluations and reinforcements of a touched grasp (docs/MODEL.md §7).
  const std::int64_t re_enclose_repeats = s.re_enclose ? s.re_enclose_repeats : 0;
  SessionSummary summary;

  std::int64_t attempt = 0;         // attempts done
  std::int64_t snapshot_index = 0;  // snapshots reported
  std::int64_t block_index = 0;
  BlockAccumulator block;
  int condition = -1;                                 // current learning condition
  std::int64_t approaches_in_condition = s.MAXREACH;  // forces a draw before the first approach
  bool via_point_lost = false;  // a test moved the arm away from the via point
  std::vector<PostureSample> reservoir;
  reservoir.reserve(static_cast<std::size_t>(std::min<std::int64_t>(s.posture_samples, 1024)));
  std::int64_t successes_seen = 0;

  auto snapshot_and_test = [&] {
    WeightSnapshot snap;
    snap.attempt = attempt;
    snap.W_AH = weights_.W_AH;
    snap.W_AV = weights_.W_AV;
    snap.W_AR = weights_.W_AR;
    snap.W_HR = weights_.W_HR;
    snap.W_VR = weights_.W_VR;
    sink.on_snapshot(snap);
    const auto k = static_cast<std::uint64_t>(snapshot_index);
    Rng test_rng(derive_seed({seed_, kTestStreamTag, k}));
    Rng offgrid_rng(derive_seed({seed_, kOffgridTestStreamTag, k}));
    TestPoint tp =
        evaluate_weights(m, weights_, world, s.test_attempts, test_rng, offgrid_rng, buffers_);
    tp.attempt = attempt;
    sink.on_test(tp);
    ++snapshot_index;
    if (condition >= 0) world.set_condition(m.conditions.placements[condition]);
    via_point_lost = true;
  };
  auto stop_requested = [&] { return stop && stop->load(std::memory_order_relaxed); };
  auto begin_attempt = [&] {
    if (attempt == s.fail_at_attempt) {
      throw RunError(at_attempt(attempt) + "fault switch fail_at_attempt");
    }
  };
  // Everything that follows one attempt: stats, records, curve blocks, snapshots, progress.
  auto finish_attempt = [&](AttemptRecord& rec, const sim::AttemptResult* result) {
    block.add(rec.outcome, rec.E, rec.reward, rec.grasp_type);
    if (s.record_attempts) sink.on_attempt(rec);
    if (rec.outcome == sim::Outcome::kSuccess) {
      ++summary.successes;
      ++successes_seen;
      if (s.posture_samples > 0 && result) {  // reservoir sampling (Algorithm R)
        std::int64_t slot = -1;
        if (static_cast<std::int64_t>(reservoir.size()) < s.posture_samples) {
          slot = static_cast<std::int64_t>(reservoir.size());
          reservoir.emplace_back();
        } else {
          const auto j = static_cast<std::int64_t>(posture_rng_.uniform_int(
              static_cast<std::uint32_t>(std::min<std::int64_t>(successes_seen, 0xffffffffLL))));
          if (j < s.posture_samples) slot = j;
        }
        if (slot >= 0) {
          PostureSample& ps = reservoir[static_cast<std::size_t>(slot)];
          ps.attempt = rec.attempt;
          ps.condition = rec.condition;
          ps.placement = m.conditions.placements[rec.condition];
          ps.joints = result->final_joints;
          ps.E = result->E;
          ps.grasp_type = result->grasp_type;
        }
      }
    }
    ++attempt;
    if (attempt % s.curve_block == 0) {
      sink.on_block(block.stats(block_index, attempt - block.attempts));
      ++block_index;
      block = BlockAccumulator{};
    }
    if (attempt % s.snapshot_every == 0) snapshot_and_test();
    if (progress && attempt % kProgressEvery == 0) progress(attempt);
  };

  snapshot_and_test();  // attempt 0: the untrained network and its random-baseline test

  while (attempt < s.MAXBABBLE) {
    if (stop_requested()) {
      summary.stopped = true;
      break;
    }
    begin_attempt();
    if (approaches_in_condition >= s.MAXREACH) {
      condition =
          static_cast<int>(rng_.uniform_int(static_cast<std::uint32_t>(m.conditions.size())));
      world.set_condition(m.conditions.placements[condition]);
      approaches_in_condition = 0;
    }
    ++approaches_in_condition;
    const SparseCode& a = m.conditions.affordance_codes[condition];

    hand_position_distribution(m, weights_, a, buffers_);
    const int h = pick_unit(buffers_.p_H.data(), m.H.size(), m.alpha, m.sampler, m.firing_max_tries,
                            rng_, buffers_.fired);
    const sim::HandPositionPlan plan = hand_position_plan(m, h);
    AttemptRecord rec;
    rec.condition = condition;
    rec.h_unit = h;

    if (!world.reach_via_point(plan)) {
      if (!learn_reach_failure(m, a, h, weights_)) {
        throw RunError(at_attempt(attempt) + "a weight of W_AH is no longer finite");
      }
      rec.attempt = attempt;
      rec.outcome = sim::Outcome::kReach1Failed;
      rec.E = kNaN;
      rec.reward = m.reach_fail_reward;
      finish_attempt(rec, nullptr);
      continue;
    }
    via_point_lost = false;

    for (std::int64_t trial = 0; trial < s.MAXROTATE && attempt < s.MAXBABBLE; ++trial) {
      if (trial > 0) {
        if (stop_requested()) break;
        begin_attempt();
      }
      if (via_point_lost) {  // a test ran since reach 1: bring the arm back to the via point
        via_point_lost = false;
        if (!world.reach_via_point(plan)) break;
      }
      virtual_finger_distribution(m, weights_, a, buffers_);
      const int v = pick_unit(buffers_.p_V.data(), m.V.size(), 0.0, m.sampler, m.firing_max_tries,
                              rng_, buffers_.fired);
      std::optional<sim::WristPlan> wrist;
      int r = -1;
      if (m.has_R) {
        wrist_rotation_distribution(m, weights_, a, h, v, buffers_);
        r = pick_unit(buffers_.p_R.data(), m.R.size(), m.alpha, m.sampler, m.firing_max_tries, rng_,
                      buffers_.fired);
        wrist_output_code(m, r, buffers_, buffers_.y_R);
        wrist = wrist_plan(m, r);
      }
      const sim::AttemptResult result = world.grasp(wrist, virtual_finger_value(m, v), rng_);
      if (!std::isfinite(result.reward)) {
        throw RunError(at_attempt(attempt) + "the reward is not finite (" +
                       std::to_string(result.reward) + ")");
      }
      // The re-enclosures depend on the posture, not on the weights: their rewards are taken
      // first and learned with the grasp's own in one pass, in the order they came.
      rewards_.assign(1, result.reward);
      if (re_enclose_repeats > 0 && sim::touched(result.outcome)) {
        for (std::int64_t k = 0; k < re_enclose_repeats; ++k) {
          const sim::AttemptResult again = world.regrasp(rng_);
          if (!std::isfinite(again.reward)) {
            throw RunError(at_attempt(attempt) + "re-enclosure " + std::to_string(k + 1) +
                           ": the reward is not finite (" + std::to_string(again.reward) + ")");
          }
          rewards_.push_back(again.reward);
        }
      }
      if (!learn_grasp_repeated(m, a, h, v, buffers_.y_R, rewards_.data(), rewards_.size(),
                                weights_)) {
        throw RunError(at_attempt(attempt) + "a connection weight is no longer finite");
      }
      rec.attempt = attempt;
      rec.v_unit = v;
      rec.r_unit = r;
      rec.outcome = result.outcome;
      rec.E = result.E;
      rec.reward = result.reward;
      rec.n_contacts = result.n_contacts;
      rec.grasp_type = result.grasp_type;
      finish_attempt(rec, &result);
    }
  }

  summary.attempts = attempt;
  if (!summary.stopped) {
    if (block.attempts > 0) sink.on_block(block.stats(block_index, attempt - block.attempts));
    if (attempt % s.snapshot_every != 0) snapshot_and_test();
    std::sort(reservoir.begin(), reservoir.end(),
              [](const PostureSample& x, const PostureSample& y) { return x.attempt < y.attempt; });
    for (const auto& ps : reservoir) sink.on_posture(ps);
  }
  summary.snapshots = snapshot_index;
  if (progress) progress(attempt);
  return summary;
}

}  // namespace ilgm::learn
