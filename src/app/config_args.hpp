// src/app/config_args.hpp — `--preset NAME` and `--set KEY=VALUE` for the single-learner
// commands (`ilgm attempt`, `ilgm learn`, `ilgm babble`).
#pragma once

#include <string>
#include <vector>

#include "cli.hpp"
#include "ilgm/core/config.hpp"

namespace ilgm::app {

/// The configuration of preset `preset_name` ("" = the built-in defaults) with every
/// "KEY=VALUE" of `overrides` applied in order, then validated. Throws InputError naming the
/// flag and key for an unknown key, a bad value or an invalid combination.
Config config_from_flags(const std::string& preset_name, const std::vector<std::string>& overrides);

/// `--preset NAME` and every `--set KEY=VALUE` of a command line.
struct ConfigFlags {
  std::string preset;
  std::vector<std::string> overrides;
  /// Adds --preset and --set to `line`.
  void add_to(CommandLine& line) {
    line.add_preset(preset);
    line.add_set(overrides);
  }
  Config config() const { return config_from_flags(preset, overrides); }
};

}  // namespace ilgm::app
