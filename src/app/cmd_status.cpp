// `ilgm status DIR`: done / failed / pending runs of the sweep in a results directory, with the
// reason of every failure. Exit status 0 when every run is complete, 1 otherwise.
// `ilgm index DIR`: (re)builds DIR/index.h5 and DIR/summary.csv from the run files present.
#include <iostream>
#include <map>

#include "cli.hpp"
#include "commands.hpp"
#include "ilgm/core/error.hpp"
#include "ilgm/store/index.hpp"
#include "ilgm/sweep/manifest.hpp"
#include "ilgm/store/run_file.hpp"

namespace ilgm::app {
namespace {

std::string directory_argument(const Args& args, const char* command, const char* usage) {
  std::string dir;
  CommandLine line(command, usage);
  line.add_positional("DIR", "the results directory", dir);
  if (!line.parse(args)) return "";
  if (dir.empty()) throw InputError(std::string("missing results directory (usage: ilgm ") + command + " DIR)");
  return dir;
}

}  // namespace

int cmd_status(const Args& args) {
  const std::string dir = directory_argument(
      args, "status",
      "usage: ilgm status DIR\nDone / failed / pending runs of the sweep whose results are in DIR,\n"
      "with the reason of each failure. Exit status 0 when every run is complete, else 1.\n");
  if (dir.empty()) return 0;
  const engine::Manifest manifest = engine::read_manifest(dir);
  std::map<engine::RunState, int> counts;
  std::vector<std::pair<std::string, engine::RunStatus>> not_complete;
  for (const auto& run : manifest.sweep.runs) {
    const engine::RunStatus status = engine::run_status(dir, run.key);
    ++counts[status.state];
    if (!status.complete()) not_complete.emplace_back(run.key, status);
  }
  const auto n = manifest.sweep.runs.size();
  std::cout << "sweep '" << manifest.sweep.name << "' in " << dir << ": " << n << " runs\n"
            << "  done     " << counts[engine::RunState::kComplete] << '\n'
            << "  failed   " << counts[engine::RunState::kFailed] << '\n'
            << "  pending  "
            << counts[engine::RunState::kMissing] + counts[engine::RunState::kIncomplete]
            << " (" << counts[engine::RunState::kIncomplete] << " claimed: running or interrupted)\n";
  if (counts[engine::RunState::kCorrupt] > 0) {
    std::cout << "  corrupt  " << counts[engine::RunState::kCorrupt] << '\n';
  }
  for (const auto& [key, status] : not_complete) {
    if (status.state == engine::RunState::kMissing) continue;
    std::cout << "  " << engine::run_state_name(status.state) << ' ' << key << ": " << status.reason
              << '\n';
  }
  if (!manifest.earlier_runs.empty()) {
    std::cout << "  (" << manifest.earlier_runs.size()
              << " runs of an earlier version of the sweep are not counted)\n";
  }
  return not_complete.empty() ? 0 : 1;
}

int cmd_index(const Args& args) {
  const std::string dir = directory_argument(
      args, "index",
      "usage: ilgm index DIR\n(Re)builds DIR/index.h5 (run table, curves stacked [run, block,\n"
      "metric] as virtual datasets) and DIR/summary.csv (per configuration and block: n, mean,\n"
      "sd, 95% CI across seeds) from the complete run files in DIR/runs.\n");
  if (dir.empty()) return 0;
  const engine::Manifest manifest = engine::read_manifest(dir);
  engine::IndexOptions options;
  options.sweep_name = manifest.sweep.name;
  options.axes = manifest.sweep.axes;
  const auto report = engine::build_index(dir, manifest.sweep.runs, options);
  std::cout << "index:   " << report.index_path << " (" << report.complete << " of " << report.runs
            << " runs complete, " << report.failed << " failed, "
            << report.missing + report.incomplete << " pending)\nsummary: " << report.summary_path
            << '\n';
  return 0;
}

}  // namespace ilgm::app
