// src/app/config_args.hpp — `--preset NAME` and `--set KEY=VALUE` for the single-learner
// commands (`ilgm attempt`, `ilgm learn`).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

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
  Config config() const { return config_from_flags(preset, overrides); }
};

/// The flag loop of the single-learner commands: `args` are "--flag value" pairs. --preset and
/// --set go into `flags`; every other pair goes to `other(flag, value)`, which must throw
/// InputError for a flag it does not know (see unknown_flag). --help or -h prints `usage` and
/// returns false; a flag without a value throws InputError naming it.
bool parse_command_flags(const std::vector<std::string>& args, const char* usage, ConfigFlags& flags,
                         const std::function<void(const std::string&, const std::string&)>& other);

/// The value of an integer flag such as --seed: decimal digits only, at least `min`; otherwise
/// InputError naming the flag.
std::uint64_t integer_flag(const std::string& flag, const std::string& text, std::uint64_t min);

/// InputError "unknown argument 'FLAG' (see 'ilgm COMMAND --help')".
[[noreturn]] void unknown_flag(const std::string& flag, const std::string& command);

}  // namespace ilgm::app
