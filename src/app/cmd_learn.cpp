// `ilgm learn [--preset NAME] [--seed S] [--set KEY=VALUE ...]`: one learner in memory; prints
// its learning and test curves and the speed.
#include <chrono>
#include <cstdlib>
#include <iomanip>
#include <iostream>

#include "commands.hpp"
#include "config_args.hpp"
#include "ilgm/core/error.hpp"
#include "ilgm/learn/memory_sink.hpp"
#include "ilgm/learn/session.hpp"
#include "ilgm/sim/world.hpp"

namespace ilgm::app {

int cmd_learn(const Args& args) {
  static const char* const kUsage =
      "usage: ilgm learn [--preset NAME] [--seed S] [--set KEY=VALUE ...]\n"
      "Runs one learning session (MODEL.md §5.5) in memory and prints its learning\n"
      "curve (babbling, per block), its test curve (alpha = 0, learning off, per\n"
      "snapshot; the first row is the untrained network) and the attempts per second.\n";
  ConfigFlags flags;
  std::uint64_t seed = 1;
  const bool go = parse_command_flags(args, kUsage, flags, [&](const auto& flag, const auto& value) {
    if (flag != "--seed") unknown_flag(flag, "learn");
    seed = integer_flag(flag, value, 0);
  });
  if (!go) return 0;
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
