// ilgm/sim/world.hpp — one whole grasp attempt in the simulated world (MODEL.md §4 steps 3–10).
//
// WorldModel is the immutable half: every model of the attempt (arm/hand, object, contacts,
// stability, reward) and the attempt's own parameters (enclosure rates, the Reach2Target point,
// automatic hand orientation, back-off, pre-shaping), built once from a Config and shared
// read-only by any number of learners. GraspWorld is one learner's mutable half, the
// sim::Environment the learner talks to: the placed object, the posture at the via point, the
// contact query state and fixed-size buffers. An attempt allocates nothing.
//
// The attempt (grasp(), after a successful reach_via_point()):
//   wrist     bank, pitch, heading from R, clipped to the wrist limits (or, with
//             auto_hand_orientation, the start wrist and the Appendix 2 orientation on every
//             approach step);
//   reach 2   ReachStepper drives the Reach2Target point toward the object centre o (budget
//             reach2_max_iter); with enclosure_mode "preshape" every approach step also flexes
//             each finger joint by v · preshape_gain · rate_j · enclose_step (§4.7). After every
//             step the hand–object contact is checked (touching_parts). The hand touching at the
//             via point itself (before any step) is the first contact, with nothing to back off to.
//   back-off  at the first contact the posture goes back toward the last contact-free one in
//             backoff_steps blended steps (blend_postures) and stops at the first blended
//             posture that is contact-free (at worst the last free posture itself).
//   no touch  the target reached, or the budget used up, without contact: Outcome::kNoContact,
//             reward negReinforcement.
//   enclose   up to enclose_max_steps steps; every finger joint that is not blocked flexes by its
//             rate · enclose_step (clamped to its limit). A joint is blocked (for good) at its
//             upper limit or when a part of its blocking_mask touches. No contact is missed
//             between steps: a step after which a newly touching segment penetrates the object
//             by more than its radius is undone and done again as two half steps (recursively,
//             down to 1/16 of a step), the touches checked after each part.
//   evaluate  contact list (with the palm as a virtual finger), E minimized by force_search,
//             reward and grasp type (evaluate_grasp, MODEL.md §4.8–4.10).
// regrasp() (the original's re-enclosure, Config key re_enclose) closes the fingers again from
// the last grasp's final posture and evaluates again.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>

#include "ilgm/core/config.hpp"
#include "ilgm/sim/arm_hand_model.hpp"
#include "ilgm/sim/contact.hpp"
#include "ilgm/sim/environment.hpp"
#include "ilgm/sim/kinematics.hpp"
#include "ilgm/sim/object.hpp"
#include "ilgm/sim/reach.hpp"
#include "ilgm/sim/stability.hpp"

namespace ilgm::sim {

/// How V's value acts before contact (key enclosure_mode).
enum class EnclosureMode : std::int8_t {
  kPreshape = 0,  ///< the fingers close during the approach at speed ∝ v
  kNone = 1,      ///< v has no effect on the hand (fingers open until contact)
};

/// The immutable world of one configuration. Shared read-only between learners.
class WorldModel {
 public:
  /// Builds every model from `config` (throws InputError naming the key for bad input, e.g. an
  /// unknown Reach2Target, enclosure_mode or force_search).
  explicit WorldModel(const Config& config);

  const ArmHandModel& arm() const { return arm_; }
  const ContactModel& contact() const { return contact_; }
  const StabilityModel& stability() const { return stability_; }
  const RewardModel& reward() const { return reward_; }
  const ObjectModel& object() const { return contact_.object; }

  /// Per-step flexion of every joint in one enclosure step (rad): rate_j · enclose_step for the
  /// finger joints, 0 for the arm and wrist joints.
  const JointVector& enclose_step_rad() const { return enclose_step_rad_; }
  int enclose_max_steps() const { return enclose_max_steps_; }
  HandPoint reach2_target() const { return reach2_target_; }
  bool auto_hand_orientation() const { return auto_orient_; }
  EnclosureMode enclosure_mode() const { return enclosure_mode_; }
  double preshape_gain() const {
    return preshape_gain_;
  }  ///< enclose steps per approach step at v = 1
  /// Hand inside the object at the via point: retreat outward (true) or fail (via_inside).
  bool via_retreat() const { return via_retreat_; }
  double via_retreat_step_mu() const { return via_retreat_step_mu_; }
  double via_retreat_max_mu() const { return via_retreat_max_mu_; }
  /// Reward of a failed reach 1: reach_fail_factor · negReinforcement (MODEL.md §4.4).
  double reach_fail_reward() const { return reach_fail_reward_; }
  /// The object placement of the configuration's default condition (object_* keys).
  const Condition& default_condition() const { return default_condition_; }

 private:
  ArmHandModel arm_;
  ContactModel contact_;
  StabilityModel stability_;
  RewardModel reward_;
  JointVector enclose_step_rad_ = JointVector::Zero();
  int enclose_max_steps_ = 40;
  HandPoint reach2_target_ = HandPoint::kIndex0;
  bool auto_orient_ = false;
  EnclosureMode enclosure_mode_ = EnclosureMode::kPreshape;
  double preshape_gain_ = 0.1;
  double reach_fail_reward_ = -1.0;
  bool via_retreat_ = true;
  double via_retreat_step_mu_ = 25.0;
  double via_retreat_max_mu_ = 600.0;
  Condition default_condition_;
};

/// What happened in one attempt, for `ilgm attempt` and tests. Filled only when a trace is
/// attached (GraspWorld::set_trace); the hot path does not pay for it otherwise.
struct AttemptTrace {
  // reach 1 (reach_via_point)
  Vec3 p_via_W = Vec3::Zero();  ///< the via point t1, mu
  ReachResult reach1;           ///< converged, residual, iterations
  // wrist (grasp)
  JointVector q_via = JointVector::Zero();  ///< posture at the via point, wrist set, rad
  // reach 2
  int approach_steps = 0;                          ///< IK steps applied
  ReachStatus approach_end = ReachStatus::kMoved;  ///< kMoved: stopped by a contact
  bool contact = false;                            ///< the approach touched the object
  bool contact_at_via_point = false;               ///< touching before the first approach step
  /// At the via point: how far (mu) the hand was inside the object beyond touching (see
  /// Outcome::kHandInObject); > 0 ends the attempt there.
  double via_inside_depth_mu = 0.0;
  int retreat_steps = 0;          ///< retreat steps taken from inside the object (via_inside)
  bool retreat_succeeded = false;  ///< the retreat ended with the hand free
  int first_contact_step = -1;        ///< approach step after which the first contact was seen
  TouchMask first_contact_parts = 0;  ///< parts touching at the first contact
  double approach_residual_mu = 0.0;  ///< Reach2Target point to o, at the end of the approach
  int backoff_steps = 0;              ///< blended back-off steps taken
  JointVector q_stop = JointVector::Zero();  ///< posture where the arm stopped, rad
  // enclosure
  int enclose_steps = 0;     ///< enclosure steps done
  int enclose_substeps = 0;  ///< partial steps done because a step was subdivided
  std::array<int, kNumJoints> blocked_at_step{};  ///< step at which a joint was blocked, −1: never
  std::array<bool, kNumJoints> blocked_by_limit{};  ///< blocked at its limit (else by a touch)
  /// Deepest penetration (mu, >= 0) of any phalanx capsule into the object seen after any
  /// enclosure (sub)step; for the no-missed-contact check.
  double max_enclosure_penetration_mu = 0.0;
  // evaluation
  ContactList contacts;        ///< the contact list of the final posture
  GraspEvaluation evaluation;  ///< E, its parts, outcome, reward, grasp type
};

/// One learner's simulated world: the Environment of MODEL.md §4. Holds a reference to the
/// WorldModel, which must outlive it. Not thread-safe; one per learner.
class GraspWorld final : public Environment {
 public:
  /// Places the object at model.default_condition().
  explicit GraspWorld(const WorldModel& model);

  void set_condition(const Condition& condition) override;
  /// Reach 1 from the start posture to the via point (MODEL.md §4.3–4.4). Deterministic.
  bool reach_via_point(const HandPositionPlan& plan) override;
  /// Steps 5–10 of MODEL.md §4 (see the file comment). Precondition: the last
  /// reach_via_point() succeeded (throws RunError otherwise).
  AttemptResult grasp(const std::optional<WristPlan>& wrist, double v, Rng& rng) override;
  /// Enclosure from the last grasp's final posture, then steps 8–10 (see Environment).
  /// Throws RunError unless the last grasp() touched the object. Where the fingers do not move
  /// (they stopped on the object, or at a limit) the contact list is the last one; if no force
  /// magnitudes make it stable (its global minimum of E, the deterministic search's, is not
  /// below costThreshold) the repeat fails without a search: a stochastic search never goes
  /// below that minimum. E is then that minimum, and no random number is drawn.
  AttemptResult regrasp(Rng& rng) override;

  /// Attach (non-null) or detach (null) a trace filled by the following calls.
  void set_trace(AttemptTrace* trace) { trace_ = trace; }

  const WorldModel& model() const { return *model_; }
  const ObjectPose& object_pose() const { return data_.object_pose(); }
  const Condition& condition() const { return condition_; }
  /// Posture at the via point after the last successful reach 1 (wrist from the start posture).
  const JointVector& via_posture() const { return q_via_; }

 private:
  TouchMask touches(const JointVector& q, const ArmFrames& frames);
  void enclose(JointVector& q, const ArmFrames& frames);
  void enclose_part(JointVector& q, const ArmFrames& frames, double fraction, int depth,
                    TouchMask& touching, std::uint32_t& blocked, int step);
  void update_blocked(const JointVector& q, TouchMask touching, std::uint32_t& blocked, int step);
  double deepest_penetration_mu(TouchMask parts);
  /// Depth (mu, >= 0) by which the hand of pose_ is inside the object beyond what touching
  /// allows: a touching phalanx deeper than its radius, or the palm slab deeper than its half
  /// thickness, by the excess. 0: every touching part has its axis (mid-plane) outside.
  double inside_depth_mu(TouchMask touching);
  /// Steps 8–10 at posture q (arm frames `frames`): contact list, stability, reward, type.
  AttemptResult evaluate(const JointVector& q, const ArmFrames& frames, Rng& rng);
  /// An approach that ended before any grasp (no contact, hand in the object): E not computed,
  /// reward rs_neg to all connections, the posture where it ended.
  AttemptResult failed_approach(Outcome outcome, const JointVector& q) const;
  /// Moves the wrist (arm joints only) outward along the line from the object centre through
  /// it, via_retreat_step at a time, until the hand touches nothing; updates q and frames.
  /// False if it is still touching after via_retreat_max or an IK step failed.
  bool retreat_until_free(JointVector& q, ArmFrames& frames);

  const WorldModel* model_;
  ContactData data_;
  Condition condition_;
  JointVector q_via_ = JointVector::Zero();
  bool via_valid_ = false;
  JointVector q_enclosed_ = JointVector::Zero();  ///< final posture of the last enclosing grasp
  bool enclosed_ = false;                         ///< the last grasp() enclosed the object
  ContactList enclosed_contacts_;  ///< its contact list (regrasp() reuses it while q stays)
  double enclosed_min_E_ = 0.0;    ///< the least E of those contacts at any force magnitudes
  bool min_E_known_ = false;       ///< enclosed_min_E_ computed
  /// Re-enclosing from q_enclosed_ returned q_enclosed_: the enclosure is deterministic, so
  /// every further regrasp() of this grasp would too, and skips it.
  bool enclosure_settled_ = false;
  HandPose pose_;                   ///< scratch: hand pose of the last contact check
  TouchMask initial_touching_ = 0;  ///< segments already touching when the enclosure began
  AttemptTrace* trace_ = nullptr;
};

}  // namespace ilgm::sim
