#include "config_args.hpp"

#include "ilgm/core/error.hpp"
#include "ilgm/learn/circuit.hpp"

namespace ilgm::app {

Config config_from_flags(const std::string& preset_name,
                         const std::vector<std::string>& overrides) {
  Config config = preset_name.empty() ? Config{} : preset(preset_name);
  for (const auto& text : overrides) {
    // CommandLine::add_set checked these already; a caller in code gets the same message.
    if (const std::string why = set_syntax_error(text); !why.empty()) {
      throw InputError("--set: " + why);
    }
    const std::size_t eq = text.find('=');
    std::string key = text.substr(0, eq);  // trimmed as the sweep commands' --set trims it
    key.erase(0, key.find_first_not_of(" \t"));
    key.erase(key.find_last_not_of(" \t") + 1);
    const SourceLocation where{"--set", 0, key};
    set_value(config, key, parse_value_text(*find_key(key), text.substr(eq + 1), where), where);
  }
  validate(config, SourceLocation{"--set", 0, ""});
  // As `plan` and `run` do: absurd layer sizes are refused by name, before any allocation.
  learn::check_learner_memory(config);
  return config;
}

}  // namespace ilgm::app
