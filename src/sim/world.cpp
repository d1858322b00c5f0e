#include "ilgm/sim/world.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "ilgm/core/error.hpp"
#include "ilgm/core/units.hpp"

namespace ilgm::sim {
namespace {


/// A step is subdivided at most this many times (down to 1/16 of an enclosure step).
constexpr int kMaxSubdivision = 4;

constexpr std::uint32_t joint_bit(int j) { return std::uint32_t{1} << j; }
/// Bits of every finger joint (kThumbCmcFlex .. kLittleDistal).
constexpr std::uint32_t kAllFingerJoints =
    ((std::uint32_t{1} << kNumJoints) - 1) & ~((std::uint32_t{1} << kThumbCmcFlex) - 1);

}  // namespace

// ---- WorldModel -----------------------------------------------------------------------------

WorldModel::WorldModel(const Config& config)
    : arm_(config),
      contact_(make_contact_model(config)),
      stability_(make_stability_model(config)),
      reward_(make_reward_model(config)) {
  const double step = config.enclose_step;
  const auto& t = config.enclose_rates_thumb;
  const auto& ix = config.enclose_rates_index;
  const auto& o = config.enclose_rates_other;
  enclose_step_rad_[kThumbCmcFlex] = t[0] * step;
  enclose_step_rad_[kThumbCmcAbd] = t[1] * step;
  enclose_step_rad_[kThumbMcp] = t[2] * step;
  enclose_step_rad_[kIndexMcp] = ix[0] * step;
  enclose_step_rad_[kIndexDistal] = ix[1] * step;
  for (int mcp : {kMiddleMcp, kRingMcp, kLittleMcp}) {
    enclose_step_rad_[mcp] = o[0] * step;
    enclose_step_rad_[mcp + 1] = o[1] * step;
  }
  enclose_max_steps_ = static_cast<int>(config.enclose_max_steps);
  reach2_target_ = parse_hand_point(config.Reach2Target);
  auto_orient_ = config.auto_hand_orientation;
  enclosure_mode_ = config_choice<EnclosureMode>(
      "enclosure_mode", config.enclosure_mode,
      {{"preshape", EnclosureMode::kPreshape}, {"none", EnclosureMode::kNone}});
  preshape_gain_ = config.preshape_gain;
  reach_fail_reward_ = config.reach_fail_factor * config.negReinforcement;
  via_retreat_ =
      config_choice<bool>("via_inside", config.via_inside, {{"retreat", true}, {"fail", false}});
  via_retreat_step_mu_ = config.via_retreat_step;
  via_retreat_max_mu_ = config.via_retreat_max;
  default_condition_.tilt_rad = deg_to_rad_muldiv(config.object_tilt_deg);
  default_condition_.azimuth_rad = deg_to_rad_muldiv(config.object_azimuth_deg);
  default_condition_.elevation_rad = deg_to_rad_muldiv(config.object_elevation_deg);
  default_condition_.distance_mu = config.object_distance;
}

// ---- GraspWorld -----------------------------------------------------------------------------

GraspWorld::GraspWorld(const WorldModel& model) : model_(&model), data_(model.contact()) {
  set_condition(model.default_condition());
}

void GraspWorld::set_condition(const Condition& condition) {
  condition_ = condition;
  data_.set_object_pose(place_object(model_->object(), condition));
  via_valid_ = false;
  enclosed_ = false;
}

bool GraspWorld::reach_via_point(const HandPositionPlan& plan) {
  const ArmHandModel& arm = model_->arm();
  const Vec3 p_via_W = via_point_W(data_.object_pose().p_centre_W, plan.azimuth_rad,
                                   plan.elevation_rad, plan.radius_mu);
  q_via_ = arm.start_posture();
  const ReachResult r = reach_wrist_to(arm, p_via_W, q_via_);
  via_valid_ = r.converged;
  if (trace_ != nullptr) {
    trace_->p_via_W = p_via_W;
    trace_->reach1 = r;
  }
  return r.converged;
}

TouchMask GraspWorld::touches(const JointVector& q, const ArmFrames& frames) {
  compute_hand_pose(model_->arm(), frames, q, pose_);
  return touching_parts(model_->contact(), data_, pose_);
}

double GraspWorld::deepest_penetration_mu(TouchMask parts) {
  double deepest = 0.0;
  for (int s = 0; s < kNumSegments; ++s) {
    if ((parts & part_bit(s)) == 0) continue;
    const PartProximity p =
        capsule_proximity(model_->contact(), data_, static_cast<Segment>(s), pose_.segments[s]);
    deepest = std::max(deepest, -p.distance_mu);
  }
  return deepest;
}

AttemptResult GraspWorld::failed_approach(Outcome outcome, const JointVector& q) const {
  AttemptResult result;
  result.outcome = outcome;
  result.E = std::numeric_limits<double>::quiet_NaN();
  result.reward = model_->reward().neg_reinforcement;
  result.final_joints = q;
  return result;
}

double GraspWorld::inside_depth_mu(TouchMask touching) {
  const ContactModel& c = model_->contact();
  double excess = deepest_penetration_mu(touching & kAllSegmentsMask) - c.phalanx_radius_mu;
  if ((touching & part_bit(kPalm)) != 0) {
    const PartProximity palm = palm_proximity(c, data_, pose_.palm);
    excess = std::max(excess, -palm.distance_mu - c.palm_half_thickness_mu);
  }
  return std::max(excess, 0.0);
}

bool GraspWorld::retreat_until_free(JointVector& q, ArmFrames& frames) {
  const WorldModel& m = *model_;
  const Vec3& o = data_.object_pose().p_centre_W;
  const Vec3 from_centre = frames.p_wrist_W - o;
  const double r0 = from_centre.norm();
  // A wrist at the very centre retreats toward the shoulder (the origin).
  const Vec3 dir = r0 > 1e-9 ? Vec3(from_centre / r0) : Vec3(-o.normalized());
  const int max_steps = static_cast<int>(std::floor(m.via_retreat_max_mu() / m.via_retreat_step_mu()));
  for (int k = 1; k <= max_steps; ++k) {
    const Vec3 target = o + (r0 + k * m.via_retreat_step_mu()) * dir;
    const ReachResult r = reach_wrist_to(m.arm(), target, q);  // arm joints only
    if (trace_ != nullptr) trace_->retreat_steps = k;
    if (!r.converged) return false;
    compute_arm_frames(m.arm(), q, frames);
    if (touches(q, frames) == 0) return true;
  }
  return false;
}

void GraspWorld::update_blocked(const JointVector& q, TouchMask touching, std::uint32_t& blocked,
                                int step) {
  const JointVector& hi = model_->arm().upper_limits_rad();
  for (int j = kThumbCmcFlex; j < kNumJoints; ++j) {
    if ((blocked & joint_bit(j)) != 0) continue;
    const bool at_limit = q[j] >= hi[j] || model_->enclose_step_rad()[j] <= 0.0;
    const bool touched = (touching & blocking_mask(static_cast<Joint>(j))) != 0;
    if (!at_limit && !touched) continue;
    blocked |= joint_bit(j);
    if (trace_ != nullptr) {
      trace_->blocked_at_step[j] = step;
      trace_->blocked_by_limit[j] = !touched;
    }
  }
}

void GraspWorld::enclose_part(JointVector& q, const ArmFrames& frames, double fraction, int depth,
                              TouchMask& touching, std::uint32_t& blocked, int step) {
  const JointVector& hi = model_->arm().upper_limits_rad();
  const JointVector& delta = model_->enclose_step_rad();
  JointVector q_try = q;
  for (int j = kThumbCmcFlex; j < kNumJoints; ++j) {
    if ((blocked & joint_bit(j)) == 0) q_try[j] = std::min(q[j] + fraction * delta[j], hi[j]);
  }
  const TouchMask t_try = touches(q_try, frames);
  const TouchMask new_parts = t_try & ~touching & kAllSegmentsMask;
  if (new_parts != 0 && depth < kMaxSubdivision &&
      deepest_penetration_mu(new_parts) > model_->contact().phalanx_radius_mu) {
    // A segment went from outside to deeper than its radius within this (part of a) step:
    // the touch happened in between. Redo it as two halves, checking after each.
    enclose_part(q, frames, 0.5 * fraction, depth + 1, touching, blocked, step);
    if ((blocked & kAllFingerJoints) != kAllFingerJoints) {
      enclose_part(q, frames, 0.5 * fraction, depth + 1, touching, blocked, step);
    }
    if (trace_ != nullptr) trace_->enclose_substeps += 2;
    return;
  }
  if (trace_ != nullptr && (t_try & kAllSegmentsMask & ~initial_touching_) != 0) {
    trace_->max_enclosure_penetration_mu =
        std::max(trace_->max_enclosure_penetration_mu,
                 deepest_penetration_mu(t_try & kAllSegmentsMask & ~initial_touching_));
  }
  q = q_try;
  touching = t_try;
  update_blocked(q, touching, blocked, step);
}

void GraspWorld::enclose(JointVector& q, const ArmFrames& frames) {
  TouchMask touching = touches(q, frames);
  initial_touching_ = touching & kAllSegmentsMask;
  std::uint32_t blocked = 0;
  update_blocked(q, touching, blocked, 0);
  int steps = 0;
  for (; steps < model_->enclose_max_steps(); ++steps) {
    if ((blocked & kAllFingerJoints) == kAllFingerJoints) break;
    enclose_part(q, frames, 1.0, 0, touching, blocked, steps + 1);
  }
  if (trace_ != nullptr) trace_->enclose_steps = steps;
}

AttemptResult GraspWorld::grasp(const std::optional<WristPlan>& wrist, double v, Rng& rng) {
  if (!via_valid_) throw RunError("grasp() without a successful reach_via_point()");
  enclosed_ = false;
  const WorldModel& m = *model_;
  const ArmHandModel& arm = m.arm();
  const Vec3& o = data_.object_pose().p_centre_W;

  if (trace_ != nullptr) {
    const Vec3 p_via_W = trace_->p_via_W;
    const ReachResult reach1 = trace_->reach1;
    *trace_ = AttemptTrace{};
    trace_->p_via_W = p_via_W;
    trace_->reach1 = reach1;
    trace_->blocked_at_step.fill(-1);
  }

  // Step 5: the wrist.
  JointVector q = q_via_;
  if (wrist) {
    q[kWristPitch] = wrist->pitch_rad;
    q[kWristHeading] = wrist->heading_rad;
    q[kWristBank] = wrist->bank_rad;
    for (Joint j : {kWristPitch, kWristHeading, kWristBank}) arm.clamp_joint(q, j);
  }
  if (trace_ != nullptr) trace_->q_via = q;

  // Step 6: reach 2, the approach, with contact checks and pre-shaping.
  ReachGoal goal;
  goal.point = m.reach2_target();
  goal.p_target_W = o;
  goal.auto_orient = m.auto_hand_orientation();
  goal.p_object_W = o;
  ReachStepper approach(arm, goal, arm.reach().reach2_max_iter);
  ArmFrames frames;
  compute_arm_frames(arm, q, frames);
  const bool preshape = m.enclosure_mode() == EnclosureMode::kPreshape && v > 0.0;
  const double preshape_fraction = v * m.preshape_gain();
  const JointVector& hi = arm.upper_limits_rad();
  const JointVector& delta = m.enclose_step_rad();

  TouchMask touching = touches(q, frames);
  bool contact = touching != 0;
  int steps = 0;
  ReachStatus end = ReachStatus::kMoved;
  if (trace_ != nullptr && contact) {
    trace_->contact_at_via_point = true;
    trace_->first_contact_step = 0;
    trace_->first_contact_parts = touching;
  }
  if (contact) {
    // Touching at the via point is fine (the enclosure starts there); being inside is not: no
    // contact-free posture exists to back off to, and enclosing would close the fingers inside.
    const double inside = inside_depth_mu(touching);
    if (inside > 0.0) {
      if (trace_ != nullptr) trace_->via_inside_depth_mu = inside;
      if (m.via_retreat() && retreat_until_free(q, frames)) {
        touching = 0;  // free now: the approach below starts from here
        contact = false;
        if (trace_ != nullptr) {
          trace_->retreat_succeeded = true;
          trace_->contact_at_via_point = false;
          trace_->first_contact_step = -1;
          trace_->first_contact_parts = 0;
        }
      } else {
        if (trace_ != nullptr) {
          trace_->contact = true;
          trace_->q_stop = q;
        }
        return failed_approach(Outcome::kHandInObject, q);
      }
    }
  }
  if (!contact) {
    JointVector q_free = q;
    for (;;) {
      const ReachStep s = approach.step(q);
      if (s.status != ReachStatus::kMoved) {
        end = s.status;
        break;
      }
      ++steps;
      if (preshape) {
        for (int j = kThumbCmcFlex; j < kNumJoints; ++j)
          q[j] = std::min(q[j] + preshape_fraction * delta[j], hi[j]);
      }
      touching = touches(q, approach.frames());
      if (touching != 0) {
        contact = true;
        if (trace_ != nullptr) {
          trace_->first_contact_step = steps;
          trace_->first_contact_parts = touching;
        }
        // Back off toward the last contact-free posture; stop at the first free blend.
        const JointVector q_touch = q;
        const int n = arm.reach().backoff_steps;
        int k = 1;
        for (; k < n; ++k) {
          const JointVector q_b = blend_postures(q_touch, q_free, static_cast<double>(k) / n);
          compute_arm_frames(arm, q_b, frames);
          if (touches(q_b, frames) == 0) {
            q = q_b;
            break;
          }
        }
        if (k >= n) {
          q = q_free;  // the last blend is the last free posture itself
          k = n;
        }
        if (trace_ != nullptr) trace_->backoff_steps = k;
        break;
      }
      q_free = q;
    }
  }
  if (trace_ != nullptr) {
    trace_->approach_steps = steps;
    trace_->approach_end = end;
    trace_->contact = contact;
    trace_->approach_residual_mu = approach.residual_mu(q);
    trace_->q_stop = q;
  }
  if (!contact) return failed_approach(Outcome::kNoContact, q);

  // Step 7: enclosure from the stop (arm and wrist fixed from here on).
  compute_arm_frames(arm, q, frames);
  enclose(q, frames);
  return evaluate(q, frames, rng);
}

AttemptResult GraspWorld::evaluate(const JointVector& q, const ArmFrames& frames, Rng& rng) {
  const WorldModel& m = *model_;
  compute_hand_pose(m.arm(), frames, q, pose_);
  const ContactList contacts = contact_list(m.contact(), data_, pose_);
  const GraspEvaluation g =
      evaluate_grasp(m.stability(), m.reward(), contacts, data_.object_pose().p_centre_W, rng);
  AttemptResult result;
  result.outcome = g.outcome;
  result.E = g.E;
  result.reward = g.reward;
  result.n_contacts = g.n_contacts;
  result.palm_contact = g.palm_contact;
  result.grasp_type = g.grasp_type;
  result.final_joints = q;
  q_enclosed_ = q;
  enclosed_ = true;
  enclosed_contacts_ = contacts;
  min_E_known_ = false;
  enclosure_settled_ = false;
  if (trace_ != nullptr) {
    trace_->contacts = contacts;
    trace_->evaluation = g;
  }
  return result;
}

AttemptResult GraspWorld::regrasp(Rng& rng) {
  if (!enclosed_) throw RunError("regrasp() without an enclosing grasp()");
  const WorldModel& m = *model_;
  const JointVector& q = q_enclosed_;
  // A traced grasp re-encloses every time, so the trace counts each enclosure's steps.
  if (!enclosure_settled_ || trace_ != nullptr) {
    JointVector q_again = q_enclosed_;
    ArmFrames frames;
    compute_arm_frames(m.arm(), q_again, frames);
    enclose(q_again, frames);  // every joint free again: touching ones block at once
    if (q_again != q_enclosed_) return evaluate(q_again, frames, rng);
    enclosure_settled_ = true;
  }
  // The same posture: the same contacts. Only the force search can differ between repeats.
  const ContactList& contacts = enclosed_contacts_;
  const Vec3& o = data_.object_pose().p_centre_W;
  const bool searched = !contacts.object_behind_palm && contacts.count >= 2;
  if (searched && !min_E_known_) {
    enclosed_min_E_ = deterministic_force_search(m.stability(),
                                                 make_force_system(m.stability(), contacts, o))
                          .cost.E;
    min_E_known_ = true;
  }
  if (searched && !grasp_is_stable(m.reward(), enclosed_min_E_)) {
    AttemptResult result;
    result.outcome = Outcome::kUnstable;
    result.E = enclosed_min_E_;
    result.reward = m.reward().neg_reinforcement;
    result.n_contacts = contacts.count;
    result.palm_contact = contacts.palm_contact;
    result.final_joints = q;
    return result;
  }
  const GraspEvaluation g = evaluate_grasp(m.stability(), m.reward(), contacts, o, rng);
  AttemptResult result;
  result.outcome = g.outcome;
  result.E = g.E;
  result.reward = g.reward;
  result.n_contacts = g.n_contacts;
  result.palm_contact = g.palm_contact;
  result.grasp_type = g.grasp_type;
  result.final_joints = q;
  return result;
}

}  // namespace ilgm::sim
