// ilgm/sim/stability.hpp — grasp stability cost E, its minimization over the contact forces,
// the reward and the grasp type (MODEL.md §4.9, §4.10, §6).
//
// Each contact i of a ContactList pushes with magnitude f_i >= min_magnitude along u_i
// (F_i = f_i u_i). With the object centre o:
//   normal part   F_i,n = (n_i·F_i) n_i,  tangential part F_i,t = F_i − F_i,n
//   net force     F = Σ_phalanges F_i,n + F_palm   (the palm force is not split)
//   net torque    T = Σ_all F_i × (p_i − o) / torque_scale
//   slip          s = max over phalanges of |F_i,t| / |F_i,n|, counting only ratios above
//                 friction_coeff (s = 0 if none); the ratio does not depend on f_i. A force
//                 tangent to the surface (n_i·u_i = 0, e.g. a contact on the rounded proximal
//                 cap of a phalanx, right over its own joint) has its ratio capped at 1e6, so
//                 E stays finite but far above any costThreshold
//   E             = (|F| + |T|) / N_contacts + slipCost · s
// The palm (virtual finger) is a contact with a free magnitude f_palm >= 0 along n_palmar; it is
// one more variable of the minimization, exactly like the phalanges except for its bound 0 (and,
// in the stochastic search, it starts in force_init_range like the others). It takes no part in
// the slip term. E is minimized over f:
//   "stochastic"    the original's random local search (one f_i at a time), needs the Rng;
//   "deterministic" the global minimum of this convex problem (|Af| + |Bf| over a box), by
//                   projected Newton on a smoothed cost with continuation from bounded least
//                   squares; never above the stochastic result on the same contacts (the
//                   tests check it on random contact sets).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>

#include "ilgm/core/config.hpp"
#include "ilgm/core/rng.hpp"
#include "ilgm/sim/contact.hpp"
#include "ilgm/sim/types.hpp"

namespace ilgm::sim {

enum class ForceSearch : std::int8_t { kStochastic = 0, kDeterministic = 1 };

/// Immutable parameters of E and of its minimization (MODEL.md §4.9).
struct StabilityModel {
  double torque_scale_mu = 100.0;                   ///< torque_scale
  double slip_cost = 0.1;                           ///< slipCost
  double friction_coeff = 1.0;                      ///< friction_coeff
  ForceSearch search = ForceSearch::kStochastic;    ///< force_search
  std::int64_t max_iterations = 1000;               ///< newton_MAX_IT (stochastic)
  double target = 0.5;                              ///< force_search_target (stochastic)
  std::array<double, 2> init_range{1.0, 2.0};       ///< force_init_range
  std::array<double, 2> perturb_range{0.01, 0.11};  ///< force_perturb_range
};

/// Reads the stability keys of `config`. Throws InputError for an unknown force_search.
StabilityModel make_stability_model(const Config& config);

/// Force magnitudes, one per contact (entries >= the list's count are unused and zero).
using Magnitudes = Eigen::Matrix<double, kNumHandParts, 1>;

/// The linear map from magnitudes to net force and torque of one contact list.
struct ForceSystem {
  int n = 0;  ///< contacts, palm included
  /// Column i: net-force contribution per unit f_i ((n_i·u_i) n_i, or u_palm for the palm).
  Eigen::Matrix<double, 3, kNumHandParts> force_per_unit =
      Eigen::Matrix<double, 3, kNumHandParts>::Zero();
  /// Column i: torque per unit f_i, u_i × (p_i − o) / torque_scale.
  Eigen::Matrix<double, 3, kNumHandParts> torque_per_unit =
      Eigen::Matrix<double, 3, kNumHandParts>::Zero();
  Magnitudes lower = Magnitudes::Zero();  ///< f_i >= lower_i
  double slip = 0.0;                      ///< s (independent of the magnitudes)
};

/// Tangential / normal part of contact `c`'s force direction u (|u − (n·u)n| / |n·u|), capped
/// at 10^6 where u is tangent to the surface: the contact's slip ratio of MODEL.md §4.9, which
/// counts where it exceeds the friction coefficient.
double slip_ratio(const Contact& c);

/// Builds the force system of `contacts` about the object centre p_object_centre_W (mu).
ForceSystem make_force_system(const StabilityModel& model, const ContactList& contacts,
                              const Vec3& p_object_centre_W);

/// E at given magnitudes, with its parts.
struct StabilityCost {
  double E = 0.0;
  double force_norm = 0.0;   ///< |F|
  double torque_norm = 0.0;  ///< |T| (already divided by torque_scale)
  double slip = 0.0;         ///< s
};
/// E for magnitudes `f` (precondition: system.n >= 1).
StabilityCost stability_cost(const StabilityModel& model, const ForceSystem& system,
                             const Magnitudes& f);

/// Result of a minimization.
struct StabilityResult {
  bool enough_contacts = false;  ///< false: fewer than 2 contacts (Outcome::kTooFewContacts), E NaN
  StabilityCost cost;            ///< at the magnitudes found; cost.E is the minimized E
  Magnitudes magnitudes = Magnitudes::Zero();
  int n_contacts = 0;
  int iterations = 0;  ///< search iterations used
};

/// The original random local search: f_i ~ U[init_range) (raised to the contact's lower bound
/// where that is higher), then repeatedly pick one contact
/// uniformly, add ±U[perturb_range) (clamped at its lower bound), keep the change unless E
/// rises; stop when E <= target or after max_iterations. Draws from `rng`.
StabilityResult stochastic_force_search(const StabilityModel& model, const ForceSystem& system,
                                        Rng& rng);

/// The minimum of E over f >= lower (to ~1e-10): starts from the best of the deterministic seeds
/// (all magnitudes at their bound; all at the middle of init_range), solves the smoothed
/// problem sqrt(|Af|² + ε²) + sqrt(|Bf|² + ε²) by projected Newton while ε shrinks from the
/// cost's scale (≈ bounded least squares) to 1e-13 of it, and returns the best point seen.
StabilityResult deterministic_force_search(const StabilityModel& model, const ForceSystem& system);

/// E of a contact list minimized by model.search (the Rng is used by the stochastic search
/// only). Fewer than 2 contacts (palm included): enough_contacts = false.
StabilityResult minimize_stability_cost(const StabilityModel& model, const ContactList& contacts,
                                        const Vec3& p_object_centre_W, Rng& rng);

// ---- reward and grasp type -------------------------------------------------------------------

/// Parameters of the reward (MODEL.md §4.10).
struct RewardModel {
  double cost_threshold = 0.75;     ///< costThreshold
  double reward_base = 1.5;         ///< reward_base
  double neg_reinforcement = -0.1;  ///< negReinforcement
};
RewardModel make_reward_model(const Config& config);

/// A grasp is stable when E < costThreshold (E NaN: not stable).
bool grasp_is_stable(const RewardModel& model, double E);
/// rs = reward_base − E for a stable grasp, negReinforcement otherwise.
double grasp_reward(const RewardModel& model, double E);

/// Grasp type of a contact list (MODEL.md §6), tried in this order:
///   power      palm contact and >= 3 fingers (thumb included) touching;
///   side       no palm, a thumb segment touches and an index segment touches on its radial
///              side (ContactSide::kRadial): the thumb against the radial side of the index;
///   precision  no palm, the thumb distal segment and the index or middle distal segment touch;
///   other      anything else.
/// An empty list gives GraspType::kNone.
GraspType classify_grasp(const ContactList& contacts);

/// Steps 9–10 of MODEL.md §4 on one contact list, with the outcome of the attempt.
struct GraspEvaluation {
  Outcome outcome = Outcome::kTooFewContacts;  ///< kSuccess, kUnstable, kTooFewContacts or
                                               ///< kObjectBehindPalm
  double E = 0.0;       ///< minimized E; NaN when not computed (behind palm, too few contacts)
  double reward = 0.0;  ///< grasp_reward(E): reward_base − E on success, else negReinforcement
  int n_contacts = 0;   ///< palm included
  bool palm_contact = false;
  GraspType grasp_type = GraspType::kNone;  ///< classify_grasp() for successful grasps only
  StabilityResult stability;                ///< the search's result (magnitudes, parts of E)
};

/// Evaluates a contact list: object behind the palm -> kObjectBehindPalm; fewer than 2
/// contacts -> kTooFewContacts; otherwise E minimized by stability.search and kSuccess when
/// E < costThreshold, kUnstable otherwise. Uses `rng` only in the stochastic search.
GraspEvaluation evaluate_grasp(const StabilityModel& stability, const RewardModel& reward,
                               const ContactList& contacts, const Vec3& p_object_centre_W,
                               Rng& rng);

}  // namespace ilgm::sim
