// `ilgm presets [--preset NAME] [--group GROUP]`: every key with its default (or the preset's
// value), range, unit and meaning; the presets and what they show.
#include <algorithm>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "cli.hpp"
#include "commands.hpp"
#include "ilgm/core/config.hpp"

namespace ilgm::app {

int cmd_presets(const Args& args) {
  std::string preset_name;
  std::string group;
  std::vector<std::string> groups;  // every group, in the order of the keys
  for (const auto& k : config_keys()) {
    if (std::find(groups.begin(), groups.end(), k.group) == groups.end()) groups.push_back(k.group);
  }
  std::string group_list;
  for (const auto& g : groups) group_list += (group_list.empty() ? "" : ", ") + g;
  CommandLine line("presets",
                   "usage: ilgm presets [--preset NAME] [--group GROUP]\n"
                   "Lists every configuration key (the names sweep files and --set use) with its\n"
                   "default, or its value in preset NAME, its range, unit and meaning.\n"
                   "GROUP is one of: " + group_list + ".\n");
  line.add_preset(preset_name);
  line.add_choice("--group", group, groups, "group");
  if (!line.parse(args)) return 0;
  const Config config = preset_name.empty() ? Config{} : preset(preset_name);
  std::cout << "presets:\n";
  for (const auto& name : preset_names()) {
    std::cout << "  " << std::left << std::setw(6) << name << preset_description(name) << '\n';
  }
  std::cout << "\nkeys (" << (preset_name.empty() ? "built-in defaults" : "values of " + preset_name)
            << "; a run option is not part of a run's identity, docs/SWEEPS.md):\n";
  std::string last_group;
  for (const auto& k : config_keys()) {
    if (!group.empty() && k.group != group) continue;
    if (k.group != last_group) {
      std::cout << "\n[" << k.group << "]\n";
      last_group = k.group;
    }
    std::string range;
    if (k.type == ValueType::String) {
      for (const auto& c : k.choices) range += (range.empty() ? "" : "|") + c;
    } else if (k.type != ValueType::Bool) {
      std::ostringstream r;
      r << k.min << ".." << k.max;
      range = r.str();
    } else {
      range = "true|false";
    }
    std::cout << "  " << std::left << std::setw(28) << k.name << std::setw(22)
              << format_value(k.get(config)) << std::setw(26) << range << std::setw(10)
              << (k.unit.empty() ? "-" : k.unit)
              << (k.role == KeyRole::RunOption ? "(run option) " : "") << k.meaning << '\n';
  }
  return 0;
}

}  // namespace ilgm::app
