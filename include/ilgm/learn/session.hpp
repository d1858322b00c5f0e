// ilgm/learn/session.hpp — one ILGM learning session and test mode (MODEL.md §5.5, §4 steps 2,
// 4, 10–11; paper Appendix 1 and 3).
//
// A Learner owns everything mutable of one run: its weights, buffers and random generators
// (no shared mutable state, so learners run concurrently, one per thread). It talks to the world
// only through sim::Environment and reports only through a ResultSink (no file I/O).
//
// The session (run()):
//   * Every MAXREACH approaches a new input condition: a uniformly drawn condition (a grid value
//     of tilt / location, MODEL.md §5.5), placed with Environment::set_condition(); also when A
//     does not see it (SE3a). Every approach counts toward MAXREACH, including those whose reach 1
//     failed, so a condition whose via points are mostly unreachable cannot hold the session.
//   * An approach: pick H (α-uniform or sampled), reach 1 (Environment::reach_via_point).
//     - Reach 1 fails: A→H learns with reach_fail_factor · negReinforcement; this counts as ONE
//       attempt (it is a trial the infant made and was "rewarded" for), V and R are not picked.
//     - Otherwise MAXROTATE wrist trials, each one attempt: re-pick V (always sampled) and R
//       (α-uniform or sampled) from the current weights, Environment::grasp(), learn all five
//       connections with the attempt's reward; with re_enclose, a grasp that touched the object
//       is then re-enclosed and evaluated again (Environment::regrasp) and every connection
//       learns again with each new reward, re_enclose_repeats times, within the same attempt
//       (its record and curve entries are those of the first evaluation).
//   * MAXBABBLE attempts in all (the last approach may be cut short).
//   * Learning curve: one BlockStats per `curve_block` attempts (the last may be shorter).
//   * Weight snapshot and test point at attempt 0 (the untrained network: its test is the
//     random baseline), every `snapshot_every` attempts and at the end. Snapshot k's test runs
//     `test_attempts` attempts with α = 0 and learning off, on its own generator
//     Rng(derive_seed({seed, kTestStreamTag, k})) (the off-grid conditions' on
//     Rng(derive_seed({seed, kOffgridTestStreamTag, k}))), so testing never changes the learning
//     sequence. Afterwards the learner places the learning condition again and, in the middle
//     of an approach, repeats reach 1 with the same plan (this assumes, as the Environment
//     contract says, that reach 1 is deterministic given the condition and the plan; should
//     it fail all the same, that approach ends there).
//   * Per-attempt records (record_attempts) as they happen; up to `posture_samples` final
//     postures of successful grasps, chosen by reservoir sampling (a uniform sample of all the
//     session's successes, on a generator of its own so the knob does not change learning),
//     reported at the end ordered by attempt.
//   * `fail_at_attempt` >= 0 throws RunError when that attempt (0-based) is about to start; a
//     non-finite reward or weight throws RunError too.
// Order of sink calls: on_attempt as attempts finish; at a block boundary on_block; at a
// snapshot moment on_snapshot then on_test; at the end the last partial block, the final
// snapshot and test (if the end is not already a snapshot moment), then on_posture.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>

#include "ilgm/core/config.hpp"
#include "ilgm/core/rng.hpp"
#include "ilgm/learn/circuit.hpp"
#include "ilgm/learn/results.hpp"
#include "ilgm/sim/environment.hpp"

namespace ilgm::learn {

/// Tags of the generator streams derived from a learner's seed.
inline constexpr std::uint64_t kTestStreamTag = 0x7465737400000001ULL;     // "test"
inline constexpr std::uint64_t kPostureStreamTag = 0x706f737400000002ULL;  // "post"
inline constexpr std::uint64_t kOffgridTestStreamTag = 0x6f66666700000003ULL;  // "offg"

/// Called with the number of attempts done, every kProgressEvery attempts and at the end.
using ProgressFn = std::function<void(std::int64_t attempts_done)>;
inline constexpr std::int64_t kProgressEvery = 256;

/// How run() ended.
struct SessionSummary {
  std::int64_t attempts = 0;   ///< attempts done
  std::int64_t successes = 0;  ///< successful babbling grasps
  std::int64_t snapshots = 0;  ///< snapshots (= test points) reported
  bool stopped = false;        ///< the stop flag ended the run early (results incomplete)
};

/// Test mode (MODEL.md §5.5) on model.conditions.tests (Config key test_conditions), from
/// `weights` with α = 0 and learning off: `trials` attempts over the training conditions (when
/// evaluated) drawing from `rng`, and `trials` more over the off-grid ones (when evaluated)
/// drawing from `offgrid_rng`. Within each set trial t uses condition floor(t · n / trials), so
/// its n conditions are covered evenly (placed with set_condition when it changes). Each trial
/// is a fresh approach: pick H, reach 1 (a failed reach is a failed trial), then one grasp with
/// V and R picked. Every condition's entry also gets the learned modes (learned_modes). Uses
/// `buffers` as scratch. The returned TestPoint has attempt = 0.
TestPoint evaluate_weights(const CircuitModel& model, const CircuitWeights& weights,
                           sim::Environment& world, std::int64_t trials, Rng& rng,
                           Rng& offgrid_rng, CircuitBuffers& buffers);

class Learner {
 public:
  /// A learner for `config` (validated with ilgm::validate, may throw InputError) whose
  /// learning generator is Rng(seed).
  Learner(const Config& config, std::uint64_t seed);
  /// A learner of `config` sharing an already built model of it.
  Learner(std::shared_ptr<const CircuitModel> model, const Config& config, std::uint64_t seed);

  /// Runs the whole session against `world`, reporting to `sink` (see the header comment).
  /// `stop` (may be null) is read between attempts; when it is true the run returns at once
  /// with stopped = true and without the end-of-run results. May be called once.
  /// Throws RunError on a fault (fail_at_attempt, non-finite reward or weight).
  SessionSummary run(sim::Environment& world, ResultSink& sink,
                     const std::atomic<bool>* stop = nullptr, const ProgressFn& progress = {});

  const CircuitModel& model() const { return *model_; }
  const Config& config() const { return config_; }
  const CircuitWeights& weights() const { return weights_; }
  std::uint64_t seed() const { return seed_; }

 private:
  std::shared_ptr<const CircuitModel> model_;
  Config config_;  ///< the session's counts, schedule and what it records
  std::uint64_t seed_;
  Rng rng_;          ///< learning: picks, condition draws, the world's own randomness
  Rng posture_rng_;  ///< reservoir sampling of postures only
  CircuitWeights weights_;
  CircuitBuffers buffers_;
  std::vector<double> rewards_;  ///< scratch: a grasp's reward, then its re-enclosures'
  bool ran_ = false;
};

}  // namespace ilgm::learn
