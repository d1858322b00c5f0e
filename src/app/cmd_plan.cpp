// `ilgm plan SWEEP.toml [--set KEY=VALUE ...] [--shard K --of N]`: the runs a sweep expands to
// (key, varied values, replicate, seed) and their count, without running anything. It accepts
// every flag of `ilgm run`, so replacing `run` by `plan` in a command line previews it.
#include <algorithm>
#include <iostream>
#include <set>

#include "cli.hpp"
#include "commands.hpp"
#include "ilgm/sweep/sweep.hpp"

namespace ilgm::app {
namespace {

std::string plural(std::size_t n, const std::string& word) {
  return std::to_string(n) + " " + word + (n == 1 ? "" : "s");
}

std::string cell(const Value& v) {
  if (const auto* s = std::get_if<std::string>(&v)) return *s;
  return format_value(v);
}

}  // namespace

int cmd_plan(const Args& args) {
  const SweepOptions options = parse_sweep_options(args, kAllSweepFlags, "plan");
  if (options.help) {
    std::cout << "usage: ilgm plan SWEEP.toml [--set KEY=VALUE ...] [--shard K --of N]\n"
                 "Expands the sweep and prints its runs (key, varied values, replicate, seed)\n"
                 "and their count, without running anything. The sweep format is docs/SWEEPS.md.\n"
                 "It accepts every flag of 'ilgm run', so replacing 'run' by 'plan' in a command\n"
                 "line previews it (--threads and --fail-fast have no effect here).\n\n"
              << sweep_options_help(kAllSweepFlags);
    return 0;
  }
  const engine::Sweep sweep = engine::load_sweep(options.sweep_file, options.set_overrides);
  const std::vector<engine::RunSpec> runs =
      engine::shard_runs(sweep.runs, options.shard, options.shards);

  std::cout << "sweep '" << sweep.name << "' (" << sweep.file << "): base " << sweep.base
            << ", master seed " << sweep.master_seed << '\n';
  if (!sweep.description.empty()) std::cout << sweep.description << '\n';
  std::cout << "output: " << (options.output_dir.empty() ? sweep.output.dir : options.output_dir)
            << "\n\n";

  std::vector<std::string> header{"key"};
  header.insert(header.end(), sweep.axes.begin(), sweep.axes.end());
  header.insert(header.end(), {"replicate", "seed"});
  std::vector<std::vector<std::string>> rows;
  for (const auto& run : runs) {
    std::vector<std::string> row{run.key};
    for (const auto& axis : sweep.axes) row.push_back(cell(run.varied.at(axis)));
    row.push_back(std::to_string(run.replicate));
    row.push_back(std::to_string(run.seed));
    rows.push_back(std::move(row));
  }
  print_table(std::cout, header, rows);

  std::set<std::uint64_t> configs;
  std::set<std::int64_t> replicates;
  for (const auto& run : sweep.runs)
    configs.insert(run.config_hash), replicates.insert(run.replicate);
  std::cout << '\n';
  if (options.shards > 1) {
    std::cout << "shard " << options.shard << " of " << options.shards << ": " << runs.size()
              << " of " << plural(sweep.runs.size(), "run") << "\n";
  } else {
    std::cout << plural(sweep.runs.size(), "run") << " (" << plural(configs.size(), "configuration")
              << " x " << plural(replicates.size(), "replicate") << ")\n";
  }
  return 0;
}

}  // namespace ilgm::app
