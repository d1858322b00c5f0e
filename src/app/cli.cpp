// The command lines of the ilgm commands; see cli.hpp.
#include "cli.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <iostream>
#include <limits>
#include <ostream>

#include "ilgm/core/config.hpp"
#include "ilgm/core/error.hpp"
#include "ilgm/core/suggest.hpp"

namespace ilgm::app {
namespace {

std::string trim(const std::string& s) {
  const auto first = s.find_first_not_of(" \t");
  const auto last = s.find_last_not_of(" \t");
  return first == std::string::npos ? std::string() : s.substr(first, last - first + 1);
}

/// The keys of a sweep file that are not configuration keys (docs/SWEEPS.md), and where they go.
const char* sweep_file_key_place(const std::string& key) {
  static const std::vector<std::pair<std::string, const char*>> keys = {
      {"name", "at the top level"},
      {"base", "at the top level"},
      {"master_seed", "at the top level"},
      {"description", "at the top level"},
      {"set", "a table"},
      {"product", "a table"},
      {"zip", "a table"},
      {"seeds", "a table"},
      {"output", "a table"},
      {"replicates", "under [seeds]"},
      {"list", "under [seeds]"},
      {"dir", "under [output]"},
      {"weights", "under [output]"},
      {"compression", "under [output]"},
      {"weights_compression", "under [output]"},
      {"enabled", "under [output]"},
  };
  for (const auto& [name, place] : keys) {
    if (name == key) return place;
  }
  return nullptr;
}

const std::vector<std::string>& config_key_names() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v;
    for (const auto& k : config_keys()) v.push_back(k.name);
    return v;
  }();
  return names;
}

std::string join(const std::vector<std::string>& words) {
  std::string all;
  for (const auto& w : words) all += (all.empty() ? "" : ", ") + w;
  return all;
}

}  // namespace

std::string integer_error(const std::string& text, std::uint64_t min, std::uint64_t max) {
  const bool digits = !text.empty() && text.find_first_not_of("0123456789") == std::string::npos;
  errno = 0;
  const std::uint64_t v = digits ? std::strtoull(text.c_str(), nullptr, 10) : 0;
  if (digits && errno != ERANGE && v >= min && v <= max) return "";
  const bool unbounded = max >= static_cast<std::uint64_t>(std::numeric_limits<int>::max());
  return "expected an integer " +
         (unbounded ? ">= " + std::to_string(min)
                    : "in " + std::to_string(min) + ".." + std::to_string(max)) +
         ", got '" + text + "'";
}

std::string set_syntax_error(const std::string& text) {
  const std::size_t eq = text.find('=');
  if (eq == std::string::npos || trim(text.substr(0, eq)).empty()) {
    return "'" + text + "': expected KEY=VALUE";
  }
  const std::string key = trim(text.substr(0, eq));
  if (find_key(key) != nullptr) return "";
  if (const char* place = sweep_file_key_place(key)) {
    static const std::vector<std::pair<std::string, std::string>> flag_of = {
        {"replicates", "--replicates N"}, {"master_seed", "--master-seed S"},
        {"name", "--name NAME"}, {"dir", "--output DIR"}};
    std::string flag;
    for (const auto& [k, f] : flag_of) {
      if (k == key) flag = "; on the command line it is " + f;
    }
    return "key '" + key + "': not a configuration key; '" + key + "' belongs in a sweep file (" +
           place +
           ", docs/SWEEPS.md), and --set takes configuration keys only ('ilgm presets' "
           "lists them)" + flag;
  }
  const std::string suggestion = did_you_mean(key, config_key_names());
  return "key '" + key + "': unknown key" +
         (suggestion.empty() ? " ('ilgm presets' lists the keys)" : suggestion);
}

CommandLine::CommandLine(std::string command, std::string usage)
    : command_(std::move(command)), usage_(std::move(usage)), app_("ilgm " + command_) {
  app_.allow_extras(true);  // unknown flags and extra arguments: our own message (parse)
  app_.option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
  flags_ = {"--help"};
}

std::string CommandLine::see() const { return " (see 'ilgm " + command_ + " --help')"; }

void CommandLine::fail(const std::string& message) const { throw InputError(message + see()); }

bool CommandLine::parse(const Args& args) {
  std::vector<std::string> reversed(args.rbegin(), args.rend());  // CLI11 takes them reversed
  try {
    app_.parse(reversed);
  } catch (const CLI::CallForHelp&) {
    std::cout << usage_;
    return false;
  } catch (const CLI::ValidationError& e) {
    throw InputError(e.what());  // "--flag: why"
  } catch (const CLI::ArgumentMismatch& e) {
    const std::string what = e.what();
    std::string flag = what.substr(0, what.find_first_of(": "));
    if (flag.rfind('-', 0) != 0) flag = "--" + flag;
    if (what.find("flag override") != std::string::npos)
      throw InputError(flag + ": takes no value");
    fail(flag + ": missing value");
  } catch (const CLI::ParseError& e) {
    fail(e.what());
  }
  const std::vector<std::string> extra = app_.remaining();
  if (!extra.empty()) {
    const std::string& arg = extra.front();
    if (arg.size() > 1 && arg[0] == '-') {
      const std::string flag = arg.substr(0, arg.find('='));
      fail("unknown option '" + flag + "'" + did_you_mean(flag, flags_));
    }
    std::string message = "unexpected argument '" + arg + "'";
    if (positional_ != nullptr && !positional_->empty()) {
      message += ": " + positional_what_ + " is already '" + *positional_ + "'";
    }
    fail(message);
  }
  return true;
}

CLI::Option* CommandLine::add_checked(const std::string& flag, std::string& text,
                                      std::function<std::string(const std::string&)> check) {
  flags_.push_back(flag);
  return app_.add_option(flag, text)
      ->check(CLI::Validator([check](std::string& value) { return check(value); }, "VALUE"));
}

namespace {

CLI::Validator number_validator() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(v)) {
          return "expected a number, got '" + text + "'";
        }
        return "";
      },
      "X");
}

}  // namespace

// The numbers are converted by strtod, as before CLI11 (its own conversion goes through long
// double, which can round differently in the last bit).
CLI::Option* CommandLine::add_number(const std::string& flag, double& target) {
  flags_.push_back(flag);
  return app_
      .add_option_function<std::string>(
          flag, [&target](const std::string& text) { target = std::strtod(text.c_str(), nullptr); })
      ->check(number_validator());
}

CLI::Option* CommandLine::add_number(const std::string& flag, std::optional<double>& target) {
  flags_.push_back(flag);
  return app_
      .add_option_function<std::string>(
          flag, [&target](const std::string& text) { target = std::strtod(text.c_str(), nullptr); })
      ->check(number_validator());
}

CLI::Option* CommandLine::add_text(const std::string& flag, std::string& target, bool non_empty) {
  return add_checked(flag, target, [flag, non_empty](const std::string& text) {
    return non_empty && text.empty() ? std::string("must not be empty") : std::string();
  });
}

CLI::Option* CommandLine::add_switch(const std::string& flag, bool& target) {
  flags_.push_back(flag);
  return app_.add_flag(flag, target)->disable_flag_override();
}

CLI::Option* CommandLine::add_set(std::vector<std::string>& overrides) {
  flags_.push_back("--set");
  return app_.add_option("--set", overrides)
      ->allow_extra_args(false)  // one KEY=VALUE per --set: the next word is not swallowed
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll)
      ->check(
          CLI::Validator([](std::string& text) { return set_syntax_error(text); }, "KEY=VALUE"));
}

CLI::Option* CommandLine::add_choice(const std::string& flag, std::string& target,
                                     std::vector<std::string> choices, const std::string& what) {
  return add_checked(flag, target, [choices, what](const std::string& text) -> std::string {
    if (std::find(choices.begin(), choices.end(), text) != choices.end()) return "";
    return "unknown " + what + " '" + text + "'" + did_you_mean(text, choices) + " (" + what +
           "s: " + join(choices) + ")";
  });
}

CLI::Option* CommandLine::add_preset(std::string& name) {
  return add_choice("--preset", name, preset_names(), "preset");
}

CLI::Option* CommandLine::add_positional(const std::string& name, const std::string& what,
                                         std::string& target) {
  positional_what_ = what;
  positional_ = &target;
  return app_.add_option(name, target);
}

CLI::Option* CommandLine::add_positionals(const std::string& name,
                                          std::vector<std::string>& target) {
  return app_.add_option(name, target)->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
}

// ---- the sweep commands ----------------------------------------------------------------

namespace {

struct FlagHelp {
  unsigned bit;
  std::string help;
};

const FlagHelp kSweepFlagHelp[] = {
    {kFlagSet,
     "  --set KEY=VALUE   fix a key of the sweep (repeatable; fixes a swept key)\n"
     "  --set KEY=V1,V2,...\n"
     "                    sweep the key over these values (a [product] axis)\n"},
    {kFlagSweepArgs,
     "  --replicates N    replicates 0..N-1 of every configuration (instead of [seeds])\n"
     "  --name NAME       the sweep name (default: the file's, or the preset's name)\n"
     "  --master-seed S   the master seed of the run seeds (default: the file's, or 0)\n"},
    {kFlagPrintOutputDir,
     "  --print-output-dir\n"
     "                    print only the results directory of the sweep\n"},
    {kFlagShard, "  --shard K --of N  only the K-th of N balanced, disjoint shards\n"},
    {kFlagOutput, "  --output DIR      results directory (default: results/<sweep name>)\n"},
    {kFlagThreads, "  --threads N       worker threads, 1.." + std::to_string(kMaxThreads) +
                       " (default: all cores)\n"},
    {kFlagFailFast, "  --fail-fast       stop at the first failed run\n"},
    {kFlagNoIndex,
     "  --no-index        do not build index.h5/summary.csv at the end (shards of one sweep)\n"},
};

}  // namespace

SweepOptions parse_sweep_options(const Args& args, unsigned accepted, const std::string& command) {
  SweepOptions options;
  CommandLine line(command, "");
  line.add_positional("SWEEP", "the sweep", options.sweep_file);
  if (accepted & kFlagSet) line.add_set(options.set_overrides);
  std::int64_t replicates = 0;
  std::uint64_t master_seed = 0;
  std::string name;
  CLI::Option* replicates_flag = nullptr;
  CLI::Option* master_seed_flag = nullptr;
  CLI::Option* name_flag = nullptr;
  if (accepted & kFlagSweepArgs) {
    // The largest values a sweep file can hold (TOML integers are signed 64-bit), so that the
    // written sweep.toml says the same.
    const auto most = static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max());
    replicates_flag = line.add_integer("--replicates", replicates, 1, most);
    master_seed_flag = line.add_integer("--master-seed", master_seed, 0, most);
    name_flag = line.add_text("--name", name, true);
  }
  if (accepted & kFlagPrintOutputDir) line.add_switch("--print-output-dir", options.print_output_dir);
  CLI::Option* shard = nullptr;
  CLI::Option* of = nullptr;
  if (accepted & kFlagShard) {
    const auto most = static_cast<std::uint64_t>(std::numeric_limits<int>::max());
    shard = line.add_integer("--shard", options.shard, 1, most);
    of = line.add_integer("--of", options.shards, 1, most);
  }
  if (accepted & kFlagOutput) line.add_text("--output", options.output_dir, true);
  if (accepted & kFlagThreads) line.add_integer("--threads", options.threads, 1, kMaxThreads);
  if (accepted & kFlagFailFast) line.add_switch("--fail-fast", options.fail_fast);
  if (accepted & kFlagNoIndex) line.add_switch("--no-index", options.no_index);
  if (!line.parse(args)) {
    options.help = true;
    return options;
  }
  if (replicates_flag != nullptr && replicates_flag->count() > 0) options.replicates = replicates;
  if (master_seed_flag != nullptr && master_seed_flag->count() > 0)
    options.master_seed = master_seed;
  if (name_flag != nullptr && name_flag->count() > 0) options.name = name;
  if (shard != nullptr && (shard->count() > 0) != (of->count() > 0)) {
    line.fail(shard->count() > 0 ? "--shard needs --of N" : "--of needs --shard K");
  }
  if (options.shard > options.shards) {
    throw InputError("--shard " + std::to_string(options.shard) + " --of " +
                     std::to_string(options.shards) + ": K must be between 1 and N");
  }
  if (options.sweep_file.empty())
    line.fail("missing the sweep: a sweep file (SWEEP.toml) or a preset name (" +
              join(preset_names()) + ")");
  return options;
}

engine::SweepArgs SweepOptions::sweep_args() const {
  engine::SweepArgs a;
  a.source = sweep_file;
  a.set = set_overrides;
  a.replicates = replicates;
  a.name = name;
  a.master_seed = master_seed;
  if (!output_dir.empty()) a.output_dir = output_dir;
  return a;
}

std::string sweep_options_help(unsigned accepted) {
  std::string text;
  for (const auto& f : kSweepFlagHelp) {
    if (accepted & f.bit) text += f.help;
  }
  return text;
}

void print_table(std::ostream& out, const std::vector<std::string>& header, std::size_t count,
                 const std::function<std::vector<std::string>(std::size_t)>& row) {
  std::vector<std::size_t> width(header.size());
  for (std::size_t c = 0; c < header.size(); ++c) width[c] = header[c].size();
  for (std::size_t r = 0; r < count; ++r) {
    const std::vector<std::string> cells = row(r);
    for (std::size_t c = 0; c < cells.size(); ++c) width[c] = std::max(width[c], cells[c].size());
  }
  auto line = [&](const std::vector<std::string>& cells) {
    std::string text;
    for (std::size_t c = 0; c < cells.size(); ++c) {
      text += cells[c];
      if (c + 1 < cells.size()) text += std::string(width[c] - cells[c].size() + 2, ' ');
    }
    out << text << '\n';
  };
  line(header);
  for (std::size_t r = 0; r < count; ++r) line(row(r));
}

void print_table(std::ostream& out, const std::vector<std::string>& header,
                 const std::vector<std::vector<std::string>>& rows) {
  print_table(out, header, rows.size(), [&rows](std::size_t r) { return rows[r]; });
}

}  // namespace ilgm::app
