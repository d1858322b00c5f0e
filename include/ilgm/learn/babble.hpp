// ilgm/learn/babble.hpp — what random babbling attempts end in, and why (`ilgm babble`).
//
// Runs attempts whose every plan value is drawn uniformly over its layer's units (as with
// Randomness 1: H, V and R uniform; the condition uniform over the preset's conditions), with no
// learning, and counts how they end: the outcome mix, and for the grasps that reached the
// stability evaluation the parts of E, the palm's role and the contacts whose force direction
// lies outside the friction cone. These numbers say where a preset's random success goes; the
// learner can only reinforce what babbling finds.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "ilgm/core/config.hpp"
#include "ilgm/sim/contact.hpp"
#include "ilgm/sim/types.hpp"

namespace ilgm::learn {

/// Contact sides in ContactSide order (palmar, dorsal, radial, ulnar, tip).
inline constexpr int kNumContactSides = 5;

struct BabbleStats {
  std::int64_t attempts = 0;
  std::array<std::int64_t, sim::kNumOutcomes> outcomes{};  ///< by sim::Outcome
  /// Grasps whose E was computed (outcome success or unstable).
  std::int64_t evaluated = 0;
  std::int64_t with_thumb = 0;     ///< evaluated grasps with a thumb contact
  std::int64_t palm_touching = 0;  ///< evaluated grasps whose palm slab touches
  std::int64_t palm_virtual = 0;   ///< evaluated grasps with the palm as a virtual finger
  /// Evaluated grasps whose fingers' net normal force at unit magnitudes, sum of (n_i·u_i) n_i,
  /// points away from the palm (its component along the palm normal is > 0).
  std::int64_t fingers_push_away = 0;
  /// Evaluated grasps that E minus its slip term would have made stable (E − slipCost·s <
  /// costThreshold): what the slip term alone costs.
  std::int64_t stable_without_slip = 0;
  std::vector<int> contacts_per_grasp;  ///< contact count of each evaluated grasp (palm included)
  /// Per evaluated grasp: |F|/N, |T|/N and slipCost·s, the three parts of E.
  std::vector<double> force_part, torque_part, slip_part;
  /// Finger contacts of evaluated grasps by side, and those whose force direction u lies outside
  /// the friction cone (tangential/normal > friction_coeff, so the contact slips).
  std::array<std::int64_t, kNumContactSides> side_contacts{}, side_outside_cone{};
  std::array<std::int64_t, sim::kNumGraspTypes> grasp_types{};  ///< of the successes
  /// Evaluated grasps by the grasp type of their contact list (sim::classify_grasp, as if they
  /// were stable), and how many of those were stable: each type's stability rate.
  std::array<std::int64_t, sim::kNumGraspTypes> evaluated_types{}, stable_types{};
};

/// `attempts` random babbling attempts of `config`'s learner world (see the file comment),
/// every draw from Rng(seed). Deterministic. Throws InputError for an invalid configuration.
BabbleStats babble(const Config& config, std::int64_t attempts, std::uint64_t seed);

/// The q-quantile (0..1, nearest rank) of `values`; NaN when empty.
double quantile(std::vector<double> values, double q);

}  // namespace ilgm::learn
