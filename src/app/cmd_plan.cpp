// `ilgm plan SWEEP [--set KEY=VALUE[,VALUE...] ...] [--replicates N] [--name NAME] ...`: the runs
// a sweep expands to (key, varied values, replicate, seed) and their count, without running
// anything. It accepts every flag of `ilgm run`, so replacing `run` by `plan` in a command line
// previews it. `--print-output-dir` prints only the results directory (Makefile.jobs uses it).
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
  const unsigned accepted = kAllSweepFlags | kFlagPrintOutputDir;
  const SweepOptions options = parse_sweep_options(args, accepted, "plan");
  if (options.help) {
    std::cout << "usage: ilgm plan SWEEP [--set KEY=VALUE[,VALUE...] ...] [--replicates N]\n"
                 "                 [--name NAME] [--master-seed S] [--shard K --of N]\n"
                 "                 [--output DIR] [--print-output-dir]\n"
                 "Expands the sweep (a sweep file, or a preset name such as SE1b) and prints its\n"
                 "runs (key, varied values, replicate, seed) and their count, without running\n"
                 "anything. The sweep format is docs/SWEEPS.md. It accepts every flag of\n"
                 "'ilgm run', so replacing 'run' by 'plan' in a command line previews it\n"
                 "(--threads and --fail-fast have no effect here).\n\n"
              << sweep_options_help(accepted);
    return 0;
  }
  const engine::Sweep sweep = engine::load_sweep(options.sweep_args());
  if (options.print_output_dir) {
    std::cout << sweep.output.dir << '\n';
    return 0;
  }
  const engine::RunTable runs = engine::shard_runs(sweep.runs, options.shard, options.shards);

  std::cout << "sweep '" << sweep.name << "' (" << sweep.file << "): base " << sweep.base
            << ", master seed " << sweep.master_seed << '\n';
  if (!sweep.description.empty()) std::cout << sweep.description << '\n';
  std::cout << "output: " << sweep.output.dir << "\n\n";

  std::vector<std::string> header{"key"};
  header.insert(header.end(), sweep.axes.begin(), sweep.axes.end());
  header.insert(header.end(), {"replicate", "seed"});
  print_table(std::cout, header, runs.size(), [&](std::size_t i) {
    const engine::RunId run = runs.id(i);
    std::vector<std::string> row{run.key};
    for (const auto& axis : sweep.axes) row.push_back(cell(run.varied.at(axis)));
    row.push_back(std::to_string(run.replicate));
    row.push_back(std::to_string(run.seed));
    return row;
  });

  // Runs are points x replicates in order, so the counts need no set of every run.
  std::vector<std::uint64_t> configs;
  std::set<std::int64_t> replicates;
  for (std::size_t i = 0; i < sweep.runs.size(); ++i) {
    const engine::RunId run = sweep.runs.id(i);
    if (configs.empty() || configs.back() != run.config_hash) configs.push_back(run.config_hash);
    replicates.insert(run.replicate);
  }
  std::sort(configs.begin(), configs.end());
  configs.erase(std::unique(configs.begin(), configs.end()), configs.end());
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
