// `ilgm attempt --preset NAME --azimuth A --elevation B --bank K --pitch P [--heading H]
//  [--radius R] [--v V] [--tilt T] [--seed S] [--set KEY=VALUE ...]`: one whole grasp attempt
// (MODEL.md §4 steps 3–10) from given plan values (degrees), with everything that happened.
#include <iomanip>
#include <limits>
#include <iostream>
#include <optional>
#include <sstream>

#include "cli.hpp"
#include "commands.hpp"
#include "config_args.hpp"
#include "ilgm/core/error.hpp"
#include "ilgm/core/units.hpp"
#include "ilgm/sim/world.hpp"

namespace ilgm::app {
namespace {

double rad(double deg) { return deg_to_rad_muldiv(deg); }
double deg(double rad) { return rad_to_deg_muldiv(rad); }

std::string vec(const sim::Vec3& p) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(1) << "(" << p.x() << ", " << p.y() << ", " << p.z() << ")";
  return s.str();
}

/// A hand part's name for people: "thumb distal" (sim::part_name with spaces).
std::string part_name(int part) {
  std::string name = sim::part_name(part);
  for (char& c : name) c = c == '_' ? ' ' : c;
  return name;
}

const char* joint_name(int j) {
  static const char* names[] = {"shoulder flex", "shoulder abd",  "shoulder rot", "elbow",
                                "wrist pitch",   "wrist heading", "wrist bank",   "thumb CMC flex",
                                "thumb CMC abd", "thumb MCP",     "index MCP",    "index distal",
                                "middle MCP",    "middle distal", "ring MCP",     "ring distal",
                                "little MCP",    "little distal"};
  return j >= 0 && j < sim::kNumJoints ? names[j] : "?";
}

const char* side_name(sim::ContactSide s) {
  switch (s) {
    case sim::ContactSide::kPalmar:
      return "palmar";
    case sim::ContactSide::kDorsal:
      return "dorsal";
    case sim::ContactSide::kRadial:
      return "radial";
    case sim::ContactSide::kUlnar:
      return "ulnar";
    case sim::ContactSide::kTip:
      return "tip";
  }
  return "?";
}

std::string parts(sim::TouchMask mask) {
  std::string s;
  for (int p = 0; p <= sim::kPalm; ++p)
    if (mask & sim::part_bit(p)) s += (s.empty() ? "" : ", ") + part_name(p);
  return s.empty() ? "none" : s;
}

void print_joints(const sim::JointVector& q, std::ostream& out) {
  for (int j = 0; j < sim::kNumJoints; ++j) {
    out << "  " << std::left << std::setw(16) << joint_name(j) << std::right << std::fixed
        << std::setprecision(2) << std::setw(9) << deg(q[j]) << " deg\n";
  }
}

}  // namespace

int cmd_attempt(const Args& args) {
  static const char* const kUsage =
      "usage: ilgm attempt [--preset NAME] --azimuth A --elevation B [--bank K --pitch P]\n"
      "                    [--heading H] [--radius R] [--v V] [--tilt T] [--seed S]\n"
      "                    [--set KEY=VALUE ...]\n"
      "Runs one grasp attempt (MODEL.md §4 steps 3-10) with the given plan and prints\n"
      "reach 1, reach 2 (first contact, back-off), the enclosure, the contact list, E,\n"
      "reward, outcome and grasp type. Angles in degrees: azimuth/elevation/radius (mu) of\n"
      "the via point around the object (H), bank/pitch/heading of the wrist (R; ignored\n"
      "with auto_hand_orientation, e.g. SE1a), v in [0, 1] (V), tilt of the object.\n"
      "radius defaults to hand_locRAD_single, the seed (stochastic force search) to 1.\n";
  ConfigFlags flags;
  double azimuth = 0, elevation = 0, bank = 0, pitch = 0, heading = 0, v = 0.5;
  std::optional<double> radius, tilt;
  std::uint64_t seed = 1;
  CommandLine line("attempt", kUsage);
  flags.add_to(line);
  line.add_number("--azimuth", azimuth);
  line.add_number("--elevation", elevation);
  const CLI::Option* bank_flag = line.add_number("--bank", bank);
  const CLI::Option* pitch_flag = line.add_number("--pitch", pitch);
  line.add_number("--heading", heading);
  line.add_number("--radius", radius);
  line.add_number("--v", v);
  line.add_number("--tilt", tilt);
  line.add_integer("--seed", seed, 0, std::numeric_limits<std::uint64_t>::max());
  if (!line.parse(args)) return 0;
  const bool have_bank = bank_flag->count() > 0, have_pitch = pitch_flag->count() > 0;
  if (v < 0.0 || v > 1.0) throw InputError(SourceLocation{"--v", 0, ""}, "v must be in [0, 1]");
  const Config config = flags.config();
  const sim::WorldModel model(config);
  sim::GraspWorld world(model);
  sim::Condition condition = model.default_condition();
  if (tilt) condition.tilt_rad = rad(*tilt);
  world.set_condition(condition);
  sim::AttemptTrace trace;
  world.set_trace(&trace);

  std::ostream& out = std::cout;
  out << std::fixed << std::setprecision(2);
  out << "object: " << config.object << " at " << vec(world.object_pose().p_centre_W)
      << " mu, tilt " << deg(condition.tilt_rad) << " deg\n";
  sim::HandPositionPlan plan;
  plan.azimuth_rad = rad(azimuth);
  plan.elevation_rad = rad(elevation);
  plan.radius_mu = radius ? *radius : config.hand_locRAD_single;
  const bool reached = world.reach_via_point(plan);
  out << "plan: via point azimuth " << azimuth << ", elevation " << elevation << " deg, radius "
      << plan.radius_mu << " mu -> " << vec(trace.p_via_W) << '\n';
  out << "reach 1: " << (trace.reach1.converged ? "converged" : "FAILED") << ", residual "
      << trace.reach1.residual_mu << " mu, " << trace.reach1.iterations << " iterations\n";
  if (!reached) {
    out << "outcome: " << sim::outcome_name(sim::Outcome::kReach1Failed) << ", reward "
        << model.reach_fail_reward() << " (A->H only)\n";
    return 0;
  }
  std::optional<sim::WristPlan> wrist;
  if (model.auto_hand_orientation()) {
    out << "wrist: automatic hand orientation (bank/pitch/heading from R not used)\n";
  } else {
    if (!have_bank || !have_pitch) {
      throw InputError("--bank and --pitch are required unless auto_hand_orientation is on");
    }
    wrist = sim::WristPlan{rad(bank), rad(pitch), rad(heading)};
  }
  Rng rng(seed);
  const sim::AttemptResult r = world.grasp(wrist, v, rng);
  out << "wrist: pitch " << deg(trace.q_via[sim::kWristPitch]) << ", heading "
      << deg(trace.q_via[sim::kWristHeading]) << ", bank " << deg(trace.q_via[sim::kWristBank])
      << " deg (after clipping); v = " << v << '\n';
  out << "reach 2: " << trace.approach_steps << " steps toward the object with "
      << config.Reach2Target << ", ";
  if (trace.via_inside_depth_mu > 0.0) {
    out << "the hand is inside the object already at the via point ("
        << parts(trace.first_contact_parts) << ", " << trace.via_inside_depth_mu
        << " mu deeper than touching allows): no approach, no enclosure\n";
  } else if (trace.contact_at_via_point) {
    out << "touching already at the via point (" << parts(trace.first_contact_parts)
        << "), no back-off\n";
  } else if (trace.contact) {
    out << "first contact after step " << trace.first_contact_step << " ("
        << parts(trace.first_contact_parts) << "), backed off in " << trace.backoff_steps << " of "
        << config.backoff_steps << " blended steps\n";
  } else {
    out << "no contact ("
        << (trace.approach_end == sim::ReachStatus::kConverged ? "reached the object centre"
                                                               : "budget used up")
        << ", residual " << trace.approach_residual_mu << " mu)\n";
  }
  if (trace.contact) {
    out << "enclosure: " << trace.enclose_steps << " steps";
    if (trace.enclose_substeps > 0) out << " (" << trace.enclose_substeps << " partial steps)";
    out << "; deepest new penetration " << trace.max_enclosure_penetration_mu << " mu\n";
    for (int j = sim::kThumbCmcFlex; j < sim::kNumJoints; ++j) {
      out << "  " << std::left << std::setw(16) << joint_name(j) << std::right;
      if (trace.blocked_at_step[j] < 0)
        out << "not blocked\n";
      else
        out << "blocked at step " << trace.blocked_at_step[j]
            << (trace.blocked_by_limit[j] ? " (limit)\n" : " (touch)\n");
    }
    out << "contact list: " << trace.contacts.count << " contacts"
        << (trace.contacts.object_behind_palm ? " (object centre behind the palm)" : "") << '\n';
    for (const auto& c : trace.contacts) {
      out << "  " << std::left << std::setw(17) << part_name(c.part) << std::right << "p "
          << vec(c.p_W) << "  n " << std::setprecision(3) << "(" << c.n_W.x() << ", " << c.n_W.y()
          << ", " << c.n_W.z() << ")  u (" << c.u_force_W.x() << ", " << c.u_force_W.y() << ", "
          << c.u_force_W.z() << ")  " << side_name(c.side)
          << (c.virtual_palm ? "  virtual finger" : "") << std::setprecision(2) << '\n';
    }
    const auto& g = trace.evaluation;
    if (g.stability.enough_contacts) {
      out << std::setprecision(4) << "E = " << g.E << " (|F| " << g.stability.cost.force_norm
          << ", |T| " << g.stability.cost.torque_norm << ", slip " << g.stability.cost.slip << "; "
          << g.stability.iterations << " search iterations, " << config.force_search
          << "), costThreshold " << config.costThreshold << std::setprecision(2) << '\n';
    }
  }
  out << "outcome: " << sim::outcome_name(r.outcome) << ", reward " << std::setprecision(4)
      << r.reward << std::setprecision(2) << ", grasp type " << sim::grasp_type_name(r.grasp_type)
      << '\n';
  out << "final joints:\n";
  print_joints(r.final_joints, out);
  return 0;
}

}  // namespace ilgm::app
