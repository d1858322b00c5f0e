// `ilgm learn [--preset NAME] [--seed S] [--set KEY=VALUE ...] [--trials N --trials-csv FILE]`:
// one learner in memory; prints its learning and test curves and the speed, and optionally
// writes N traced test trials of the final weights, one CSV row each, for looking at what the
// learned network does (plan, contacts, E with and without the palm).
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>

#include "cli.hpp"
#include "commands.hpp"
#include "config_args.hpp"
#include "ilgm/core/error.hpp"
#include "ilgm/core/units.hpp"
#include "ilgm/learn/memory_sink.hpp"
#include "ilgm/learn/session.hpp"
#include "ilgm/sim/world.hpp"

namespace ilgm::app {

namespace {

constexpr double kDeg = kDegPerRad;

/// E of `contacts` without its palm contact (NaN when fewer than 2 contacts remain).
double E_without_palm(const sim::WorldModel& model, const sim::ContactList& contacts,
                      const sim::Vec3& o, Rng& rng) {
  sim::ContactList fingers = contacts;
  fingers.count = 0;
  for (const sim::Contact& c : contacts) {
    if (c.part != sim::kPalm) fingers.contacts[fingers.count++] = c;
  }
  fingers.palm_contact = false;
  const sim::StabilityResult r = sim::minimize_stability_cost(model.stability(), fingers, o, rng);
  return r.enough_contacts ? r.cost.E : std::numeric_limits<double>::quiet_NaN();
}

/// `trials` test-mode trials (alpha = 0, learning off) of the learner's final weights over the
/// training conditions, as evaluate_weights spreads them, each written as one CSV row.
void write_traced_trials(const learn::Learner& learner, const sim::WorldModel& model,
                         std::int64_t trials, std::uint64_t seed, const std::string& path) {
  std::ofstream out(path);
  if (!out) throw InputError(SourceLocation{"--trials-csv", 0, ""}, path + ": cannot create");
  const learn::CircuitModel& m = learner.model();
  const learn::CircuitWeights& w = learner.weights();
  learn::CircuitBuffers b(m);
  sim::GraspWorld world(model);
  sim::AttemptTrace trace;
  world.set_trace(&trace);
  Rng rng(derive_seed({seed, 0x7472616365ULL}));  // "trace": a stream of its own
  Rng e_rng(derive_seed({seed, 0x7472616366ULL}));
  out << "trial,condition,object_tilt_deg,object_azimuth_deg,object_elevation_deg,h_unit,"
         "h_azimuth_deg,h_elevation_deg,h_radius_mu,v,r_unit,bank_deg,pitch_deg,heading_deg,"
         "outcome,E,E_without_palm,n_contacts,palm,palm_distance_mu,finger_push_along_palm,"
         "grasp_type,parts\n";
  out << std::setprecision(10);
  const int n = m.conditions.training_tests;
  if (n == 0) throw InputError(SourceLocation{"--trials", 0, "test_conditions"}, "no training conditions to trace");
  int placed = -1;
  for (std::int64_t t = 0; t < trials; ++t) {
    const int c = static_cast<int>(t * n / trials);
    const learn::TestCondition& tc = m.conditions.tests[c];
    if (c != placed) world.set_condition(tc.placement), placed = c;
    const learn::SparseCode& a = tc.affordance_code;
    learn::hand_position_distribution(m, w, a, b);
    const int h = learn::pick_unit(b.p_H.data(), m.H.size(), 0.0, m.sampler, m.firing_max_tries,
                                   rng, b.fired);
    const sim::HandPositionPlan hp = learn::hand_position_plan(m, h);
    out << t << ',' << c << ',' << tc.placement.tilt_rad * kDeg << ','
        << tc.placement.azimuth_rad * kDeg << ',' << tc.placement.elevation_rad * kDeg << ','
        << h << ',' << hp.azimuth_rad * kDeg << ',' << hp.elevation_rad * kDeg << ','
        << hp.radius_mu << ',';
    if (!world.reach_via_point(hp)) {
      out << ",,,,," << sim::outcome_name(sim::Outcome::kReach1Failed) << ",,,,,,,,\n";
      continue;
    }
    learn::virtual_finger_distribution(m, w, a, b);
    const int v = learn::pick_unit(b.p_V.data(), m.V.size(), 0.0, m.sampler, m.firing_max_tries,
                                   rng, b.fired);
    std::optional<sim::WristPlan> wrist;
    int r = -1;
    if (m.has_R) {
      learn::wrist_rotation_distribution(m, w, a, h, v, b);
      r = learn::pick_unit(b.p_R.data(), m.R.size(), 0.0, m.sampler, m.firing_max_tries, rng,
                           b.fired);
      wrist = learn::wrist_plan(m, r);
    }
    const sim::AttemptResult result = world.grasp(wrist, learn::virtual_finger_value(m, v), rng);
    out << learn::virtual_finger_value(m, v) << ',' << r << ',';
    if (wrist) {
      out << wrist->bank_rad * kDeg << ',' << wrist->pitch_rad * kDeg << ','
          << wrist->heading_rad * kDeg << ',';
    } else {
      out << ",,,";
    }
    const sim::ContactList& contacts = trace.contacts;
    const bool evaluated = trace.contact && result.outcome != sim::Outcome::kHandInObject;
    std::string palm = "none", parts;
    double palm_distance = std::numeric_limits<double>::quiet_NaN();
    for (const sim::Contact& k : contacts) {
      parts += (parts.empty() ? "" : ";") + std::string(sim::part_name(k.part));
      if (k.part == sim::kPalm) palm = k.virtual_palm ? "virtual" : "touching";
    }
    if (palm != "none") {
      sim::HandPose pose;
      sim::ArmFrames frames;
      sim::compute_arm_frames(model.arm(), result.final_joints, frames);
      sim::compute_hand_pose(model.arm(), frames, result.final_joints, pose);
      palm_distance = (contacts.contacts[contacts.count - 1].p_W - pose.palm.p_centre_W).norm();
    }
    const double e_free = evaluated && contacts.palm_contact
                              ? E_without_palm(model, contacts, world.object_pose().p_centre_W, e_rng)
                              : result.E;
    out << sim::outcome_name(result.outcome) << ',' << result.E << ',' << e_free << ','
        << result.n_contacts << ',' << palm << ',' << palm_distance << ','
        << (evaluated ? contacts.finger_push_along_palm : std::numeric_limits<double>::quiet_NaN())
        << ',' << sim::grasp_type_name(result.grasp_type) << ',' << parts << '\n';
  }
  if (!out) throw InputError(SourceLocation{"--trials-csv", 0, ""}, path + ": cannot write");
}

}  // namespace

int cmd_learn(const Args& args) {
  static const char* const kUsage =
      "usage: ilgm learn [--preset NAME] [--seed S] [--set KEY=VALUE ...]\n"
      "Runs one learning session (MODEL.md §5.5) in memory and prints its learning\n"
      "curve (babbling, per block), its test curve (alpha = 0, learning off, per\n"
      "snapshot; the first row is the untrained network) and the attempts per second.\n"
      "--trials N --trials-csv FILE: then N test-mode trials (alpha = 0, learning off) of\n"
      "the final weights, spread over the training conditions, one CSV row each: the plan,\n"
      "outcome, E, E without the palm, the palm (none, touching, virtual) and its distance\n"
      "from the palm centre, the fingers' push along the palm normal, grasp type, parts.\n";
  ConfigFlags flags;
  std::uint64_t seed = 1;
  std::int64_t trials = 0;
  std::string csv;
  CommandLine line("learn", kUsage);
  flags.add_to(line);
  line.add_integer("--seed", seed, 0, std::numeric_limits<std::uint64_t>::max());
  line.add_integer("--trials", trials, 1, std::numeric_limits<std::int64_t>::max());
  line.add_text("--trials-csv", csv);
  if (!line.parse(args)) return 0;
  if ((trials > 0) != !csv.empty()) {
    throw InputError(SourceLocation{trials > 0 ? "--trials-csv" : "--trials", 0, ""},
                     "--trials and --trials-csv go together");
  }
  const std::string& preset_name = flags.preset;
  const Config config = flags.config();
  const sim::WorldModel model(config);
  sim::GraspWorld world(model);
  learn::Learner learner(config, seed);
  learn::MemorySink sink;
  const auto start = std::chrono::steady_clock::now();
  const learn::SessionSummary summary = learner.run(world, sink);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::cout << format_curves(sink);
  if (trials > 0) {
    write_traced_trials(learner, model, trials, seed, csv);
    std::cout << "traced " << trials << " test trials of the final weights into " << csv << '\n';
  }
  std::int64_t test_trials = 0;
  for (const auto& t : sink.tests) test_trials += t.trials + t.offgrid_trials;
  std::cout << std::fixed << std::setprecision(2) << "\n"
            << (preset_name.empty() ? "defaults" : preset_name) << ", seed " << seed << ": "
            << summary.attempts << " attempts (" << summary.successes << " successful), "
            << test_trials << " test trials in " << seconds << " s: " << std::setprecision(0)
            << (summary.attempts + test_trials) / seconds << " attempts/s (test trials included)\n";
  return 0;
}

}  // namespace ilgm::app
