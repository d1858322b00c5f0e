// `ilgm babble [--preset NAME] [--attempts N] [--seed S] [--set KEY=VALUE ...]`: random
// babbling attempts without learning, and what they end in (learn::babble).
#include <iomanip>
#include <iostream>
#include <limits>
#include <sstream>

#include "cli.hpp"
#include "commands.hpp"
#include "config_args.hpp"
#include "ilgm/core/error.hpp"
#include "ilgm/learn/babble.hpp"

namespace ilgm::app {
namespace {

std::string percent(std::int64_t part, std::int64_t whole) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(1) << std::setw(5)
    << (whole > 0 ? 100.0 * double(part) / double(whole) : 0.0) << " %";
  return s.str();
}

}  // namespace

int cmd_babble(const Args& args) {
  static const char* const kUsage =
      "usage: ilgm babble [--preset NAME] [--attempts N] [--seed S] [--set KEY=VALUE ...]\n"
      "Runs N (default 10000) random babbling attempts: every H, V and R unit and the\n"
      "input condition drawn uniformly (as Randomness 1), no learning. Prints what they\n"
      "end in (outcomes), and for the grasps whose stability E was computed: contacts per\n"
      "grasp, the palm's part, the fingers' net push relative to the palm, the three parts\n"
      "of E, how many the slip term alone makes unstable, and the finger contacts whose\n"
      "force direction lies outside the friction cone, by side, and each grasp type's\n"
      "stability rate (the type of a grasp's contacts, stable or not). The learner can only\n"
      "reinforce what babbling finds: this says where a preset's random success goes.\n";
  ConfigFlags flags;
  std::uint64_t seed = 1;
  std::int64_t attempts = 10000;
  CommandLine line("babble", kUsage);
  flags.add_to(line);
  line.add_integer("--seed", seed, 0, std::numeric_limits<std::uint64_t>::max());
  line.add_integer("--attempts", attempts, 1, std::numeric_limits<std::int64_t>::max());
  if (!line.parse(args)) return 0;
  const std::string& preset_name = flags.preset;
  const Config config = flags.config();
  const learn::BabbleStats s = learn::babble(config, attempts, seed);

  std::ostream& out = std::cout;
  out << (preset_name.empty() ? "defaults" : preset_name) << ": " << s.attempts
      << " random babbling attempts (every unit uniform, no learning), seed " << seed << "\n";
  out << "outcomes:\n";
  for (int o = 0; o < sim::kNumOutcomes; ++o) {
    out << "  " << std::left << std::setw(20) << sim::outcome_name(static_cast<sim::Outcome>(o))
        << std::right << percent(s.outcomes[o], s.attempts) << '\n';
  }
  const std::int64_t n = s.evaluated;
  out << "grasps whose E was computed (success or unstable): " << n << '\n';
  if (n > 0) {
    std::vector<double> counts(s.contacts_per_grasp.begin(), s.contacts_per_grasp.end());
    out << std::fixed << std::setprecision(0) << "  contacts per grasp (palm included): median "
        << learn::quantile(counts, 0.5) << ", 10..90 % " << learn::quantile(counts, 0.1) << ".."
        << learn::quantile(counts, 0.9) << '\n';
    auto row = [&out](const std::string& label, const std::string& value, const char* note = "") {
      out << "  " << std::left << std::setw(44) << label << std::right << value << note << '\n';
    };
    row("with a thumb contact:", percent(s.with_thumb, n));
    row("palm touching:", percent(s.palm_touching, n));
    row("palm as a virtual finger (" + config.palm_rule + "):", percent(s.palm_virtual, n));
    row("fingers push the object away from the palm:", percent(s.fingers_push_away, n),
        "  (net normal force at unit magnitudes)");
    const double f = learn::quantile(s.force_part, 0.5), t = learn::quantile(s.torque_part, 0.5),
                 sl = learn::quantile(s.slip_part, 0.5);
    out << std::setprecision(2) << "  E = |F|/N + |T|/N + slipCost*s, medians: " << f << " + " << t
        << " + " << sl << " (costThreshold " << config.costThreshold << ")\n";
    row("stable without the slip term:", percent(s.stable_without_slip, n),
        "  (E - slipCost*s < costThreshold)");
    out << "  finger contacts by side, and outside the friction cone (tangential/normal > "
        << config.friction_coeff << "):\n";
    static const char* side_names[learn::kNumContactSides] = {"palmar", "dorsal", "radial", "ulnar",
                                                              "tip"};
    for (int k = 0; k < learn::kNumContactSides; ++k) {
      out << "    " << std::left << std::setw(8) << side_names[k] << std::right << std::setw(9)
          << s.side_contacts[k] << " contacts, "
          << percent(s.side_outside_cone[k], s.side_contacts[k]) << " outside\n";
    }
  }
  if (n > 0) {
    out << "  evaluated grasps by the type of their contacts, and the share of each that is "
           "stable:\n";
    for (int g = 0; g < sim::kNumGraspTypes; ++g) {
      out << "    " << std::left << std::setw(10) << sim::grasp_type_name(static_cast<sim::GraspType>(g))
          << std::right << std::setw(7) << s.evaluated_types[g] << " grasps, "
          << percent(s.stable_types[g], s.evaluated_types[g]) << " stable\n";
    }
  }
  const std::int64_t successes = s.outcomes[static_cast<int>(sim::Outcome::kSuccess)];
  out << "grasp types of the " << successes << " successes:";
  for (int g = 0; g < sim::kNumGraspTypes; ++g) {
    out << ' ' << sim::grasp_type_name(static_cast<sim::GraspType>(g)) << ' ' << s.grasp_types[g];
  }
  out << '\n';
  return 0;
}

}  // namespace ilgm::app
