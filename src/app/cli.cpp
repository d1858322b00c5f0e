// The shared flags of the sweep commands; see cli.hpp.
#include "cli.hpp"

#include <algorithm>
#include <ostream>

#include <cstdint>
#include <limits>

#include "ilgm/core/error.hpp"

namespace ilgm::app {
namespace {

struct FlagInfo {
  const char* name;
  unsigned bit;
  bool takes_value;
  const char* help;
};

const FlagInfo kFlags[] = {
    {"--set", kFlagSet, true,
     "  --set KEY=VALUE   override a key of the sweep (repeatable; fixes a swept key)\n"},
    {"--shard", kFlagShard, true,
     "  --shard K --of N  only the K-th of N balanced, disjoint shards\n"},
    {"--of", kFlagShard, true, ""},
    {"--output", kFlagOutput, true,
     "  --output DIR      results directory (default: results/<sweep name>)\n"},
    {"--threads", kFlagThreads, true, "  --threads N       worker threads (default: all cores)\n"},
    {"--fail-fast", kFlagFailFast, false, "  --fail-fast       stop at the first failed run\n"},
    {"--no-index", kFlagNoIndex, false,
     "  --no-index        do not build index.h5/summary.csv at the end (shards of one sweep)\n"},
};

int positive_int(const std::string& flag, const std::string& text) {
  std::size_t used = 0;
  long long value = 0;
  try {
    value = std::stoll(text, &used);
  } catch (...) {
    used = 0;
  }
  if (used == 0 || used != text.size() || value < 1 || value > std::numeric_limits<int>::max()) {
    throw InputError(flag + ": expected a positive integer, got '" + text + "'");
  }
  return static_cast<int>(value);
}

}  // namespace

SweepOptions parse_sweep_options(const Args& args, unsigned accepted, const std::string& command) {
  SweepOptions options;
  const std::string see = " (see 'ilgm " + command + " --help')";
  bool has_shard = false, has_of = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& arg = args[i];
    if (arg == "--help" || arg == "-h") {
      options.help = true;
      return options;
    }
    if (arg.empty() || arg[0] != '-') {
      if (!options.sweep_file.empty()) {
        throw InputError("unexpected argument '" + arg + "': the sweep file is already '" +
                         options.sweep_file + "'" + see);
      }
      options.sweep_file = arg;
      continue;
    }
    const std::size_t eq = arg.find('=');
    const std::string flag = arg.substr(0, eq);
    const FlagInfo* info = nullptr;
    for (const auto& f : kFlags) {
      if (flag == f.name && (accepted & f.bit)) info = &f;
    }
    if (info == nullptr) throw InputError("unknown option '" + flag + "'" + see);
    std::string value;
    if (info->takes_value) {
      if (eq != std::string::npos) {
        value = arg.substr(eq + 1);
      } else if (i + 1 < args.size()) {
        value = args[++i];
      } else {
        throw InputError(flag + ": missing value" + see);
      }
    } else if (eq != std::string::npos) {
      throw InputError(flag + ": takes no value");
    }
    if (flag == "--set") {
      if (value.find('=') == std::string::npos || value.front() == '=') {
        throw InputError("--set '" + value + "': expected KEY=VALUE");
      }
      options.set_overrides.push_back(value);
    } else if (flag == "--shard") {
      options.shard = positive_int(flag, value);
      has_shard = true;
    } else if (flag == "--of") {
      options.shards = positive_int(flag, value);
      has_of = true;
    } else if (flag == "--output") {
      if (value.empty()) throw InputError("--output: the directory must not be empty");
      options.output_dir = value;
    } else if (flag == "--threads") {
      options.threads = positive_int(flag, value);
    } else if (flag == "--fail-fast") {
      options.fail_fast = true;
    } else if (flag == "--no-index") {
      options.no_index = true;
    }
  }
  if (has_shard != has_of)
    throw InputError(std::string(has_shard ? "--shard needs --of N" : "--of needs --shard K") +
                     see);
  if (options.shard > options.shards) {
    throw InputError("--shard " + std::to_string(options.shard) + " --of " +
                     std::to_string(options.shards) + ": K must be between 1 and N");
  }
  if (options.sweep_file.empty()) throw InputError("missing the sweep file (SWEEP.toml)" + see);
  return options;
}

std::string sweep_options_help(unsigned accepted) {
  std::string text;
  for (const auto& f : kFlags) {
    if (accepted & f.bit) text += f.help;
  }
  return text;
}

void print_table(std::ostream& out, const std::vector<std::string>& header,
                 const std::vector<std::vector<std::string>>& rows) {
  std::vector<std::size_t> width(header.size());
  for (std::size_t c = 0; c < header.size(); ++c) width[c] = header[c].size();
  for (const auto& row : rows) {
    for (std::size_t c = 0; c < row.size(); ++c) width[c] = std::max(width[c], row[c].size());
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
  for (const auto& row : rows) line(row);
}


}  // namespace ilgm::app
