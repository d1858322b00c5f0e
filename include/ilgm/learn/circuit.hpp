// ilgm/learn/circuit.hpp — the ILGM learning circuit: activations, picking, output codes and the
// reward-modulated Hebbian rule (MODEL.md §5.2–5.4, paper Appendix 1 steps 2–3 and 7, Appendix 3).
//
// Pinocchio-style split: CircuitModel is built once from a Config and shared read-only;
// CircuitWeights (the five connection matrices) and CircuitBuffers (scratch vectors) belong to
// one learner. The functions below are free functions f(const CircuitModel&, ..., data) and
// allocate nothing once the buffers exist, so the attempt loop is allocation-free.
//
// Layers: A (Affordance, input), H (Hand position), V (Virtual finger), R (wrist Rotation).
// Connections, each a matrix [post units × pre units] (Eigen column-major, so the column of one
// pre-synaptic unit is contiguous): W_AH [H×A], W_AV [V×A], W_AR [R×A], W_HR [R×H], W_VR [R×V].
// Activations (§5.2): p_H = N(W_AH a), p_V = N(W_AV a),
//   p_R = N( N(W_AR a) ⊙ N(W_HR h) ⊙ N(W_VR v) ) (the V factor only when use_VR),
// with N(x)_i = max(0, x_i) / Σ_j max(0, x_j), uniform when every x_i <= 0.
// Output codes (§5.3): h and v one-hot at the chosen unit; R a Gaussian ball
//   y_j = exp(−D²(j, r)/(2·GVAR)) / Σ_k exp(−D²(k, r)/(2·GVAR)), D² the squared grid distance
// (normalized to unit sum, so every output code has total activity 1).
// Learning (§5.4): ΔW_XY = η_XY · rs · y ⊗ x for every connection, with η_AR = η_HR = η_VR = η,
// η_AV = η / MAXROTATE, η_AH = eta_AH_factor · η / MAXROTATE.
//
// In SE1a (auto_hand_orientation) there is no R layer: R has 0 units, W_AR, W_HR and W_VR have
// 0 rows, and only A→H and A→V learn. With use_VR off, W_VR is neither used nor learned (it keeps
// its initial value).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "ilgm/core/config.hpp"
#include "ilgm/core/rng.hpp"
#include "ilgm/learn/layers.hpp"
#include "ilgm/learn/results.hpp"
#include "ilgm/sim/environment.hpp"

namespace ilgm::learn {

/// How a unit is drawn from a layer's distribution (Config `sampler`, MODEL.md §5.3).
enum class Sampler {
  kCategorical,  ///< inverse CDF of p
  kFiring,       ///< the original's: unit i fires with probability p_i / max p; winner uniform
                 ///< among the units that fired; up to firing_max_tries rounds, then uniform
};

/// Learning rates of the five connections (MODEL.md §5.4, paper Appendix 3).
struct LearningRates {
  double AH = 0.0, AV = 0.0, AR = 0.0, HR = 0.0, VR = 0.0;
};

/// The immutable circuit: layer grids, rates, picking and coding parameters.
struct CircuitModel {
  ConditionSet conditions;  ///< input conditions and the A layer
  GridLayer H;        ///< (azimuth rad, elevation rad, radius mu) of the via-point offset (§4.3)
  GridLayer V;        ///< (v), v in [0, 1]
  GridLayer R;        ///< (bank rad, pitch rad, heading rad); no unit when !has_R
  bool has_R = true;  ///< false with auto_hand_orientation (SE1a)
  bool use_VR = true;
  double alpha = 0.0;  ///< Randomness α of H and R picks during babbling
  Sampler sampler = Sampler::kCategorical;
  int firing_max_tries = 5;
  bool init_fan_out = true;        ///< initial_weights: "fan_out" (1/sqrt(post)) or "fan_in"
  double rot_gaussian_var = 0.75;  ///< GVAR, grid steps²
  LearningRates eta;
  double reach_fail_reward = -1.0;  ///< reach_fail_factor · negReinforcement, to A→H only
  /// exp(−k²/(2·GVAR)) for k = 0 .. length−1 along each R dimension (the ball is separable).
  std::array<std::vector<double>, 3> ball_profile;

  int A_size() const { return conditions.affordance.size(); }
};

/// Builds the circuit from `config` (MODEL.md §5.1–5.4 keys). Throws InputError on a bad value
/// that the key registry cannot catch (unknown sampler or condition name).
CircuitModel build_circuit_model(const Config& config);

/// The five connection matrices [post × pre] of one learner.
struct CircuitWeights {
  Eigen::MatrixXd W_AH, W_AV, W_AR, W_HR, W_VR;
};

/// Initial weights (MODEL.md §5.4): uniform and L2-normalized, so every layer's distribution
/// starts uniform. initial_weights "fan_out" (default): each pre-synaptic unit's weights onto the
/// layer have norm 1, each entry 1/sqrt(post units); "fan_in": each post-synaptic unit's
/// incoming weights have norm 1, each entry 1/sqrt(pre units). See the key's note in config.cpp.
CircuitWeights initial_weights(const CircuitModel& model);

/// Scratch of one learner, sized once for `model`.
struct CircuitBuffers {
  explicit CircuitBuffers(const CircuitModel& model);
  Eigen::VectorXd p_H, p_V, p_R;  ///< the layers' distributions (last computed)
  Eigen::VectorXd y_R;            ///< R's output code of the last wrist_output_code()
  Eigen::VectorXd drive;          ///< W·a when a is not a unit one-hot code
  std::vector<int> fired;         ///< "firing" sampler: units that fired in a round
  std::array<std::vector<double>, 3> ball_axis;  ///< per-dimension factors of the ball
};

/// N(x) of `n` entries into `out` (may alias x). Returns false when every x_i <= 0 and the
/// uniform distribution was written instead.
bool rectified_normalize(const double* x, int n, double* out);

/// p_H = N(W_AH a) into buffers.p_H.
void hand_position_distribution(const CircuitModel& model, const CircuitWeights& weights,
                                const SparseCode& a, CircuitBuffers& buffers);
/// p_V = N(W_AV a) into buffers.p_V.
void virtual_finger_distribution(const CircuitModel& model, const CircuitWeights& weights,
                                 const SparseCode& a, CircuitBuffers& buffers);
/// p_R given the chosen H unit (one-hot h) and V unit (one-hot v) into buffers.p_R.
/// Precondition: model.has_R; h_unit, v_unit in range (v_unit ignored without use_VR).
void wrist_rotation_distribution(const CircuitModel& model, const CircuitWeights& weights,
                                 const SparseCode& a, int h_unit, int v_unit,
                                 CircuitBuffers& buffers);

/// Draws a unit from the distribution `p` (n >= 1 entries, non-negative, sum 1) with `sampler`.
/// `scratch` is used by the firing sampler (capacity n avoids allocation).
int sample_unit(const double* p, int n, Sampler sampler, int firing_max_tries, Rng& rng,
                std::vector<int>& scratch);
/// MODEL.md §5.3: with probability `alpha` a uniform unit, else sample_unit(). α = 0 draws no
/// uniform decision; α >= 1 always picks uniformly.
int pick_unit(const double* p, int n, double alpha, Sampler sampler, int firing_max_tries, Rng& rng,
              std::vector<int>& scratch);

/// R's output code for the chosen unit (the normalized Gaussian ball) into `y` (size |R|).
void wrist_output_code(const CircuitModel& model, int r_unit, CircuitBuffers& buffers,
                       Eigen::VectorXd& y);

/// Decoders: the chosen unit's preferred values as motor parameters (MODEL.md §5.3).
sim::HandPositionPlan hand_position_plan(const CircuitModel& model, int h_unit);
sim::WristPlan wrist_plan(const CircuitModel& model, int r_unit);
double virtual_finger_value(const CircuitModel& model, int v_unit);

/// One learning step after a grasp attempt with reward `rs` (MODEL.md §5.4) on all connections:
/// the chosen one-hot h, v, R's output code `y_R` (ignored without R) and the input code `a`.
/// Returns false if a weight it changed is no longer finite.
bool learn_grasp(const CircuitModel& model, const SparseCode& a, int h_unit, int v_unit,
                 const Eigen::VectorXd& y_R, double rs, CircuitWeights& weights);
/// learn_grasp() once for each of rewards[0..count) in that order, with the same a, h, v and
/// y_R (a grasp and its re-enclosures): bit for bit the same weights as `count` calls, faster
/// because each weight takes all its updates while it is in cache and is checked once.
/// Returns false if a weight it changed is no longer finite afterwards.
bool learn_grasp_repeated(const CircuitModel& model, const SparseCode& a, int h_unit, int v_unit,
                          const Eigen::VectorXd& y_R, const double* rewards, std::size_t count,
                          CircuitWeights& weights);
/// The reach-1 failure step (MODEL.md §4.4): ΔW_AH = η_AH · reach_fail_reward · h ⊗ a only.
/// Returns false if a weight it changed is no longer finite.
bool learn_reach_failure(const CircuitModel& model, const SparseCode& a, int h_unit,
                         CircuitWeights& weights);

/// The plan the circuit would make for input `a` at α = 0 (see LearnedModes): H's and V's
/// modes and means from p_H and p_V, R's from p_R given those two modes. Uses `buffers` as
/// scratch (it overwrites p_H, p_V and p_R).
LearnedModes learned_modes(const CircuitModel& model, const CircuitWeights& weights,
                           const SparseCode& a, CircuitBuffers& buffers);

/// True when every weight of every matrix is finite.
bool all_finite(const CircuitWeights& weights);

/// The most memory one learner may need (docs/SWEEPS.md, "Limits"): 2 GiB. A sweep runs one
/// learner per thread, so a few threads of learners at the bound still fit a workstation, while
/// the paper's layouts need at most 3.6 MiB (SE4; SE1b 1.3 MiB): a configuration near the bound
/// is a typo (1000 x 1000 x 1000 H units), not an experiment.
constexpr std::uint64_t kMaxLearnerBytes = std::uint64_t{2} << 30;

/// An estimate of the peak memory of one learner of `config`, in bytes (saturating at
/// UINT64_MAX), computed from the key values alone (nothing is allocated). It counts five
/// copies of the five weight matrices W_AH [H×A], W_AV [V×A], W_AR [R×A], W_HR [R×H] and W_VR
/// [R×V] (the learner's; the snapshot it takes; the writer queue's copy of that snapshot, made
/// while the snapshot still exists; the run file's buffered chunk of it and its compressed
/// copy — counted whether or not the weights are written), the layers' scratch vectors, and the
/// input conditions with their affordance codes and test results. Layer sizes as built by
/// build_circuit_model(): H = hand_locMER × hand_locPAR × hand_locRAD code lengths,
/// V = virtual_finger_code_len, R = hand_rotBANK × PITCH × HEADING (0 with
/// auto_hand_orientation), A = the condition grid (tilt_code_len, or the obj_loc code lengths)
/// when affordance_sees_condition, else 1.
std::uint64_t learner_memory_bytes(const Config& config);

/// Throws InputError when learner_memory_bytes(config) exceeds kMaxLearnerBytes. The error's
/// key is the largest code length behind the largest term, and its message names every key
/// behind that term with its value and what the learner and that term would need.
void check_learner_memory(const Config& config);

}  // namespace ilgm::learn
