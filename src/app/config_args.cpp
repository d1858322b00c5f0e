#include "config_args.hpp"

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

}  // namespace ilgm::app
