// Cost of the kinematics and reach building blocks of one grasp attempt (MODEL.md §4 steps
// 3–7): the attempt budget is 150 us on one core.
#include <benchmark/benchmark.h>

#include <array>
#include <cmath>

#include "ilgm/core/rng.hpp"
#include "ilgm/core/units.hpp"
#include "ilgm/sim/reach.hpp"

namespace {

using namespace ilgm::sim;
constexpr double kDeg = ilgm::kRadPerDeg;

// A few in-limit postures to cycle through, so no result can be folded away.
std::array<JointVector, 16> postures(const ArmHandModel& model) {
  ilgm::Rng rng(3);
  std::array<JointVector, 16> qs;
  for (auto& q : qs) {
    for (int j = 0; j < kNumJoints; ++j) {
      q[j] = rng.uniform(model.lower_limits_rad()[j], model.upper_limits_rad()[j]);
    }
  }
  return qs;
}

const ArmHandModel& default_model() {
  static const ArmHandModel model{ilgm::Config{}};
  return model;
}

// Reach 1 needs: the arm chain, the wrist and its Jacobian.
void BM_ArmChainWristJacobian(benchmark::State& state) {
  const ArmHandModel& model = default_model();
  const auto qs = postures(model);
  ArmFrames f;
  std::size_t i = 0;
  for (auto _ : state) {
    compute_arm_chain(model, qs[i++ & 15], f);
    ArmJacobian J = arm_point_jacobian_W(f, f.p_wrist_W);
    benchmark::DoNotOptimize(J);
  }
}
BENCHMARK(BM_ArmChainWristJacobian);

// Reach 2 needs: arm chain and hand frame, a finger point (index tip) and its Jacobian.
void BM_ArmFramesHandPointJacobian(benchmark::State& state) {
  const ArmHandModel& model = default_model();
  const auto qs = postures(model);
  ArmFrames f;
  std::size_t i = 0;
  for (auto _ : state) {
    const JointVector& q = qs[i++ & 15];
    compute_arm_frames(model, q, f);
    const Vec3 p = hand_point_W(model, f, q, HandPoint::kIndex2);
    ArmJacobian J = arm_point_jacobian_W(f, p);
    benchmark::DoNotOptimize(J);
  }
}
BENCHMARK(BM_ArmFramesHandPointJacobian);

// Contact checks need: every phalanx capsule and the palm.
void BM_FullHandPose(benchmark::State& state) {
  const ArmHandModel& model = default_model();
  const auto qs = postures(model);
  ArmFrames f;
  HandPose pose;
  std::size_t i = 0;
  for (auto _ : state) {
    const JointVector& q = qs[i++ & 15];
    compute_arm_frames(model, q, f);
    compute_hand_pose(model, f, q, pose);
    benchmark::DoNotOptimize(pose);
  }
}
BENCHMARK(BM_FullHandPose);

// Reach 1 from the start posture to the default via point: object at azimuth 0, elevation
// −20°, 1300 from the shoulder; α = β = 0, radius 400. Arg 0: Jacobian transpose, 1: DLS.
void BM_Reach1DefaultViaPoint(benchmark::State& state) {
  ilgm::Config config;
  if (state.range(0) == 1) config.ik_method = "dls";
  const ArmHandModel model(config);
  const Vec3 o = spherical_point_W(0.0, -20 * kDeg, 1300.0);
  const Vec3 via = via_point_W(o, 0.0, 0.0, 400.0);
  int iterations = 0;
  for (auto _ : state) {
    JointVector q = model.start_posture();
    const ReachResult r = reach_wrist_to(model, via, q);
    iterations = r.iterations;
    benchmark::DoNotOptimize(q);
  }
  state.counters["ik_iterations"] = iterations;
}
BENCHMARK(BM_Reach1DefaultViaPoint)->Arg(0)->Arg(1);

// Reach 2 at its full budget: 80 IK steps of the index knuckle toward the object centre with
// automatic hand orientation and the full hand pose after every step (what a contact check
// reads), from the default via point. Contact checks themselves are not included.
void BM_Reach2FullBudgetWithHandPoses(benchmark::State& state) {
  const ArmHandModel& model = default_model();
  const Vec3 o = spherical_point_W(0.0, -20 * kDeg, 1300.0);
  JointVector q_via = model.start_posture();
  reach_wrist_to(model, via_point_W(o, 0.0, 0.0, 400.0), q_via);
  ReachGoal goal;
  goal.point = HandPoint::kIndex0;
  goal.p_target_W = o + Vec3(0, 0, 1000);  // never reached within the budget: all 80 steps run
  goal.auto_orient = true;
  goal.p_object_W = o;
  HandPose pose;
  for (auto _ : state) {
    JointVector q = q_via;
    ReachStepper stepper(model, goal, model.reach().reach2_max_iter);
    while (stepper.step(q).status == ReachStatus::kMoved) {
      compute_hand_pose(model, stepper.frames(), q, pose);  // the stepper's frames of the new q
      benchmark::DoNotOptimize(pose);
    }
  }
}
BENCHMARK(BM_Reach2FullBudgetWithHandPoses);

}  // namespace

namespace {

// Reach 1 over the via points of an H layer grid around the default object (MODEL.md §5.1:
// azimuth −30…90°, elevation −60…60°, radius 100…400 or 400 with one RAD unit; unit values
// evenly spaced with the range ends included). Args: azimuth units, elevation units, radius
// units, IK method (0 Jacobian transpose, 1 DLS). Counters: the fraction of via points reached
// within reach1_max_iter and the mean iterations of the successful reaches.
void BM_Reach1ViaPointGrid(benchmark::State& state) {
  ilgm::Config config;
  if (state.range(3) == 1) config.ik_method = "dls";
  const ArmHandModel model(config);
  const int n_az = static_cast<int>(state.range(0));
  const int n_el = static_cast<int>(state.range(1));
  const int n_rad = static_cast<int>(state.range(2));
  auto unit_value = [](const std::array<double, 2>& range, int i, int n) {
    return n == 1 ? 0.5 * (range[0] + range[1]) : range[0] + (range[1] - range[0]) * i / (n - 1);
  };
  const Vec3 o = spherical_point_W(config.object_azimuth_deg * kDeg,
                                   config.object_elevation_deg * kDeg, config.object_distance);
  int reached = 0, total = 0;
  long iterations = 0;
  for (auto _ : state) {
    reached = 0;
    total = 0;
    iterations = 0;
    for (int a = 0; a < n_az; ++a) {
      for (int e = 0; e < n_el; ++e) {
        for (int r = 0; r < n_rad; ++r) {
          const double radius = n_rad == 1 ? config.hand_locRAD_single
                                           : unit_value(config.hand_locRAD_range, r, n_rad);
          const Vec3 via =
              via_point_W(o, unit_value(config.hand_locMER_range_deg, a, n_az) * kDeg,
                          unit_value(config.hand_locPAR_range_deg, e, n_el) * kDeg, radius);
          JointVector q = model.start_posture();
          const ReachResult result = reach_wrist_to(model, via, q);
          ++total;
          if (result.converged) {
            ++reached;
            iterations += result.iterations;
          }
        }
      }
    }
  }
  state.counters["reached_fraction"] = static_cast<double>(reached) / total;
  state.counters["via_points"] = total;
  state.counters["mean_iterations"] = reached > 0 ? static_cast<double>(iterations) / reached : 0.0;
}
BENCHMARK(BM_Reach1ViaPointGrid)
    ->Args({7, 7, 1, 0})
    ->Args({7, 7, 1, 1})
    ->Args({6, 6, 1, 0})
    ->Args({10, 10, 1, 0})
    ->Args({10, 10, 10, 0})
    ->Args({5, 5, 5, 0})
    ->Args({25, 25, 1, 0})
    ->Unit(benchmark::kMicrosecond);

}  // namespace
