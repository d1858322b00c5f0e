// Benchmarks of one whole grasp attempt (MODEL.md §4 steps 3–10) and of a whole learner.
//
//   bench_sim_attempt --benchmark_repetitions=10 --benchmark_report_aggregates_only=true
//
// Attempt/<preset>/grasp: GraspWorld::grasp() from the via point (wrist, approach with contact
// checks, back-off, enclosure, contact list, E, reward), averaged over a fixed list of 256 plans
// drawn by a seeded Rng over the ranges of the H, R and V layers (plans whose reach 1 fails are
// dropped from the list). Attempt/<preset>/reach1: reach_via_point() over the same plans.
// Learner/<preset>: a whole learning session (CI-sized MAXBABBLE, tests included) per iteration,
// reported as attempts per second (babbling attempts + test trials).
#include <benchmark/benchmark.h>

#include <cmath>
#include <optional>
#include <vector>

#include "ilgm/core/units.hpp"
#include "ilgm/learn/memory_sink.hpp"
#include "ilgm/learn/session.hpp"
#include "ilgm/sim/world.hpp"

namespace ilgm::sim {
namespace {

constexpr double kDeg = kRadPerDeg;

struct PlannedAttempt {
  HandPositionPlan h;
  WristPlan r;
  double v = 0.5;
};

std::vector<PlannedAttempt> sample_plans(const Config& c, GraspWorld& world, int n) {
  Rng rng(2004);
  std::vector<PlannedAttempt> plans;
  while (static_cast<int>(plans.size()) < n) {
    PlannedAttempt p;
    p.h.azimuth_rad = rng.uniform(c.hand_locMER_range_deg[0], c.hand_locMER_range_deg[1]) * kDeg;
    p.h.elevation_rad = rng.uniform(c.hand_locPAR_range_deg[0], c.hand_locPAR_range_deg[1]) * kDeg;
    p.h.radius_mu = c.hand_locRAD_single;
    p.r.bank_rad = rng.uniform(c.hand_rotBANK_range_deg[1], c.hand_rotBANK_range_deg[0]) * kDeg;
    p.r.pitch_rad = rng.uniform(c.hand_rotPITCH_range_deg[0], c.hand_rotPITCH_range_deg[1]) * kDeg;
    p.v = rng.uniform01();
    if (world.reach_via_point(p.h)) plans.push_back(p);
  }
  return plans;
}

void BM_Grasp(benchmark::State& state, const char* preset_name) {
  const Config c = preset(preset_name);
  const WorldModel model(c);
  GraspWorld world(model);
  const auto plans = sample_plans(c, world, 256);
  Rng rng(7);
  std::size_t i = 0;
  int successes = 0;
  for (auto _ : state) {
    state.PauseTiming();
    const PlannedAttempt& p = plans[i++ % plans.size()];
    world.reach_via_point(p.h);
    state.ResumeTiming();
    std::optional<WristPlan> wrist;
    if (!c.auto_hand_orientation) wrist = p.r;
    const AttemptResult r = world.grasp(wrist, p.v, rng);
    successes += r.outcome == Outcome::kSuccess;
    benchmark::DoNotOptimize(r);
  }
  state.counters["success_rate"] =
      benchmark::Counter(successes, benchmark::Counter::kAvgIterations);
}

void BM_Reach1(benchmark::State& state, const char* preset_name) {
  const Config c = preset(preset_name);
  const WorldModel model(c);
  GraspWorld world(model);
  const auto plans = sample_plans(c, world, 256);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(world.reach_via_point(plans[i++ % plans.size()].h));
  }
}

// Attempt plus reach 1 without pausing the timer (PauseTiming has its own overhead).
void BM_ReachAndGrasp(benchmark::State& state, const char* preset_name) {
  const Config c = preset(preset_name);
  const WorldModel model(c);
  GraspWorld world(model);
  const auto plans = sample_plans(c, world, 256);
  Rng rng(7);
  std::size_t i = 0;
  for (auto _ : state) {
    const PlannedAttempt& p = plans[i++ % plans.size()];
    world.reach_via_point(p.h);
    std::optional<WristPlan> wrist;
    if (!c.auto_hand_orientation) wrist = p.r;
    benchmark::DoNotOptimize(world.grasp(wrist, p.v, rng));
  }
}

// re_enclose = false is the model without the original's 29 re-enclosures of every touching
// grasp (docs/MODEL.md §8): the benchmark reports what the default costs beside it.
void BM_Learner(benchmark::State& state, const char* preset_name, bool re_enclose = true) {
  Config c = preset(preset_name);
  c.re_enclose = re_enclose;
  c.MAXBABBLE = 4000;
  c.snapshot_every = 2000;
  c.curve_block = std::min<std::int64_t>(c.curve_block, 2000);
  const WorldModel model(c);
  std::int64_t attempts = 0;
  std::uint64_t seed = 1;
  for (auto _ : state) {
    GraspWorld world(model);
    learn::Learner learner(c, seed++);
    learn::MemorySink sink;
    const auto summary = learner.run(world, sink);
    attempts += summary.attempts;
    for (const auto& t : sink.tests) attempts += t.trials;
  }
  state.counters["attempts_per_s"] =
      benchmark::Counter(static_cast<double>(attempts), benchmark::Counter::kIsRate);
}

BENCHMARK_CAPTURE(BM_Grasp, SE1b_sphere, "SE1b")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Grasp, SE3a_cylinder, "SE3a")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Reach1, SE1b_sphere, "SE1b")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Reach1, SE3a_cylinder, "SE3a")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_ReachAndGrasp, SE1b_sphere, "SE1b")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_ReachAndGrasp, SE3a_cylinder, "SE3a")->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Learner, SE1a, "SE1a")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Learner, SE1b, "SE1b")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Learner, SE2, "SE2")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Learner, SE3a, "SE3a")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Learner, SE3b, "SE3b")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Learner, SE4, "SE4")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Learner, SE1b_no_re_enclose, "SE1b", false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Learner, SE3b_no_re_enclose, "SE3b", false)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace ilgm::sim
