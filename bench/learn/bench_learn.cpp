// bench_learn — cost of the ILGM learning circuit per attempt (pick + learn), with the SE1b layer
// sizes (A 1, H 6x6x1 = 36, V 10, R 11x11x6 = 726), and of a whole Learner session against a
// trivial synthetic world (so the world costs next to nothing and the learner's own overhead
// shows). Run:
//   build/bench/learn/bench_learn --benchmark_repetitions=10
//   --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include "ilgm/core/config.hpp"
#include "ilgm/learn/circuit.hpp"
#include "ilgm/learn/session.hpp"

namespace {

using namespace ilgm;
using namespace ilgm::learn;

/// Reach always succeeds; a grasp succeeds when the bank is below −1 rad.
class TrivialWorld final : public sim::Environment {
 public:
  void set_condition(const sim::Condition&) override {}
  bool reach_via_point(const sim::HandPositionPlan&) override { return true; }
  sim::AttemptResult grasp(const std::optional<sim::WristPlan>& wrist, double, Rng&) override {
    sim::AttemptResult r;
    const bool ok = wrist && wrist->bank_rad < -1.0;
    r.outcome = ok ? sim::Outcome::kSuccess : sim::Outcome::kUnstable;
    r.E = ok ? 0.3 : 1.0;
    r.reward = ok ? 1.2 : -0.1;
    r.grasp_type = ok ? sim::GraspType::kPower : sim::GraspType::kNone;
    last_ = r;
    return r;
  }
  sim::AttemptResult regrasp(Rng&) override { return last_; }

 private:
  sim::AttemptResult last_;
};

class NullSink final : public ResultSink {
 public:
  void on_block(const BlockStats&) override {}
  void on_test(const TestPoint&) override {}
  void on_snapshot(const WeightSnapshot&) override {}
  void on_attempt(const AttemptRecord&) override {}
  void on_posture(const PostureSample&) override {}
};

/// One attempt's circuit work: every MAXROTATE attempts an H pick, then p_V and a V sample,
/// p_R and an R pick, R's output code, and the learning step on all five connections.
void circuit_attempts(benchmark::State& state, const char* preset_name, const char* sampler,
                      double alpha) {
  Config c = preset(preset_name);
  c.sampler = sampler;
  c.Randomness = alpha;
  const CircuitModel m = build_circuit_model(c);
  CircuitWeights w = initial_weights(m);
  CircuitBuffers b(m);
  Rng rng(1);
  const SparseCode& a = m.conditions.affordance_codes[0];
  std::int64_t i = 0;
  int h = 0;
  for (auto _ : state) {
    if (i++ % c.MAXROTATE == 0) {
      hand_position_distribution(m, w, a, b);
      h = pick_unit(b.p_H.data(), m.H.size(), m.alpha, m.sampler, m.firing_max_tries, rng, b.fired);
    }
    virtual_finger_distribution(m, w, a, b);
    const int v =
        pick_unit(b.p_V.data(), m.V.size(), 0.0, m.sampler, m.firing_max_tries, rng, b.fired);
    wrist_rotation_distribution(m, w, a, h, v, b);
    const int r =
        pick_unit(b.p_R.data(), m.R.size(), m.alpha, m.sampler, m.firing_max_tries, rng, b.fired);
    wrist_output_code(m, r, b, b.y_R);
    const double rs = wrist_plan(m, r).bank_rad < -1.0 ? 1.2 : -0.1;
    benchmark::DoNotOptimize(learn_grasp(m, a, h, v, b.y_R, rs, w));
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_CircuitAttempt_SE1b_Babbling(benchmark::State& s) {
  circuit_attempts(s, "SE1b", "categorical", 0.95);
}
void BM_CircuitAttempt_SE1b_Exploiting(benchmark::State& s) {
  circuit_attempts(s, "SE1b", "categorical", 0.0);
}
void BM_CircuitAttempt_SE1b_FiringExploiting(benchmark::State& s) {
  circuit_attempts(s, "SE1b", "firing", 0.0);
}
void BM_CircuitAttempt_SE4_Babbling(benchmark::State& s) {
  circuit_attempts(s, "SE4", "categorical", 1.0);
}
BENCHMARK(BM_CircuitAttempt_SE1b_Babbling);
BENCHMARK(BM_CircuitAttempt_SE1b_Exploiting);
BENCHMARK(BM_CircuitAttempt_SE1b_FiringExploiting);
BENCHMARK(BM_CircuitAttempt_SE4_Babbling);

/// A whole SE1b session of 20,000 attempts (one test at the start and one at the end, 100
/// trials each; weight snapshots copied at both) against TrivialWorld: the learner's own cost.
void BM_LearnerSession_SE1b_TrivialWorld(benchmark::State& state) {
  Config c = preset("SE1b");
  c.MAXBABBLE = 20000;
  c.snapshot_every = 20000;
  c.curve_block = 500;
  std::uint64_t seed = 1;
  for (auto _ : state) {
    TrivialWorld world;
    NullSink sink;
    Learner learner(c, seed++);
    benchmark::DoNotOptimize(learner.run(world, sink).attempts);
  }
  state.SetItemsProcessed(state.iterations() * c.MAXBABBLE);
  state.counters["time_per_attempt"] =
      benchmark::Counter(double(c.MAXBABBLE), benchmark::Counter::kIsIterationInvariantRate |
                                                  benchmark::Counter::kInvert);
}
BENCHMARK(BM_LearnerSession_SE1b_TrivialWorld)->Unit(benchmark::kMillisecond);

}  // namespace
