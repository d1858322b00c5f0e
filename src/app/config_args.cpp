#include "config_args.hpp"

#include <cerrno>
#include <cstdlib>
#include <iostream>

#include "ilgm/core/error.hpp"

namespace ilgm::app {

Config config_from_flags(const std::string& preset_name,
                         const std::vector<std::string>& overrides) {
  Config config = preset_name.empty() ? Config{} : preset(preset_name);
  for (const auto& text : overrides) {
    const std::size_t eq = text.find('=');
    if (eq == std::string::npos || eq == 0) {
      throw InputError(SourceLocation{"--set", 0, ""}, "'" + text + "': expected KEY=VALUE");
    }
    const std::string key = text.substr(0, eq);
    const SourceLocation where{"--set", 0, key};
    const KeySpec* spec = find_key(key);
    if (spec == nullptr) {
      throw InputError(where, "unknown key (did you mean '" + nearest_key(key) + "'?)");
    }
    set_value(config, key, parse_value_text(*spec, text.substr(eq + 1), where), where);
  }
  validate(config, SourceLocation{"--set", 0, ""});
  return config;
}

bool parse_command_flags(const std::vector<std::string>& args, const char* usage, ConfigFlags& flags,
                         const std::function<void(const std::string&, const std::string&)>& other) {
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--help" || a == "-h") {
      std::cout << usage;
      return false;
    }
    if (i + 1 >= args.size()) throw InputError(SourceLocation{a, 0, ""}, "missing value");
    const std::string& value = args[++i];
    if (a == "--preset")
      flags.preset = value;
    else if (a == "--set")
      flags.overrides.push_back(value);
    else
      other(a, value);
  }
  return true;
}

std::uint64_t integer_flag(const std::string& flag, const std::string& text, std::uint64_t min) {
  char* end = nullptr;
  errno = 0;
  const std::uint64_t v = std::strtoull(text.c_str(), &end, 10);
  const bool digits = !text.empty() && text.find_first_not_of("0123456789") == std::string::npos;
  if (!digits || *end != '\0' || errno == ERANGE || v < min) {
    throw InputError(SourceLocation{flag, 0, ""},
                     "expected an integer >= " + std::to_string(min) + ", got '" + text + "'");
  }
  return v;
}

void unknown_flag(const std::string& flag, const std::string& command) {
  throw InputError("unknown argument '" + flag + "' (see 'ilgm " + command + " --help')");
}

}  // namespace ilgm::app
