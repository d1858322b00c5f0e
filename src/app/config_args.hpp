// src/app/config_args.hpp — `--preset NAME` and `--set KEY=VALUE` for the single-learner
// commands (`ilgm attempt`, `ilgm learn`).
#pragma once

#include <string>
#include <vector>

#include "ilgm/core/config.hpp"

namespace ilgm::app {

/// The configuration of preset `preset_name` ("" = the built-in defaults) with every
/// "KEY=VALUE" of `overrides` applied in order, then validated. Throws InputError naming the
/// flag and key for an unknown key, a bad value or an invalid combination.
Config config_from_flags(const std::string& preset_name, const std::vector<std::string>& overrides);

}  // namespace ilgm::app
