// `ilgm status DIR`: done / failed / pending runs of the sweep in a results directory, with the
// reason of every failure. Exit status 0 when every run is complete, 1 otherwise.
// `ilgm index DIR`: (re)builds DIR/index.h5 and DIR/summary.csv from the run files present.
// `ilgm verify DIR`: checks every run file against its completion record and reports damage.
#include <filesystem>
#include <iostream>
#include <map>
#include <set>
#include <vector>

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
  std::map<engine::RunState, std::size_t> counts;
  std::vector<std::pair<std::string, engine::RunStatus>> listed;  // failed, corrupt, claimed
  for (std::size_t i = 0; i < manifest.sweep.runs.size(); ++i) {
    const std::string key = manifest.sweep.runs.key(i);
    engine::RunStatus status = engine::run_status(dir, key);
    ++counts[status.state];
    if (!status.complete() && status.state != engine::RunState::kMissing)
      listed.emplace_back(key, std::move(status));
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
  const engine::DigestCounts digests = engine::digest_counts();
  if (digests.hashed + digests.unchanged > 0) {
    std::cout << "  checked  " << digests.hashed + digests.unchanged << " run files against their "
              << "records: " << digests.hashed << " hashed, " << digests.unchanged
              << " unchanged since last verified ('ilgm verify' hashes every one)\n";
  }
  for (const auto& [key, status] : listed) {
    std::cout << "  " << engine::run_state_name(status.state) << ' ' << key << ": " << status.reason
              << '\n';
  }
  if (!manifest.earlier_runs.empty()) {
    std::cout << "  (" << manifest.earlier_runs.size()
              << " runs of an earlier version of the sweep are not counted)\n";
  }
  engine::save_verified_digests(dir);
  return counts[engine::RunState::kComplete] == n ? 0 : 1;
}

int cmd_index(const Args& args) {
  const std::string dir = directory_argument(
      args, "index",
      "usage: ilgm index DIR\n(Re)builds DIR/index.h5 (run table, curves copied into stacks [run,\n"
      "block, metric]) and DIR/summary.csv (per configuration and block: n, mean, sd, 95% CI\n"
      "across seeds) from the complete run files in DIR/runs.\n");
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

int cmd_verify(const Args& args) {
  const std::string dir = directory_argument(
      args, "verify",
      "usage: ilgm verify DIR\nChecks every run file in DIR/runs against its completion record\n"
      "(size and SHA-256 of its bytes at publication) without opening it with HDF5, and lists\n"
      "what is damaged, unrecorded, a symbolic link or not part of the sweep. A resume ('ilgm\n"
      "run') reruns the damaged runs. Exit status 0 when no run is damaged and no symbolic\n"
      "link is in the folder, else 1.\n");
  if (dir.empty()) return 0;
  namespace fs = std::filesystem;
  const engine::Manifest manifest = engine::read_manifest(dir);
  engine::check_manifest_runs(manifest);  // its own consistency first: every run's key and seed
  std::set<std::string> keys;
  for (const auto* list : {&manifest.sweep.runs, &manifest.earlier_runs}) {
    for (std::size_t i = 0; i < list->size(); ++i) keys.insert(list->key(i));
  }
  int intact = 0, damaged = 0, absent = 0, links = 0;
  std::vector<std::string> problems;
  for (const std::string& key : keys) {
    const engine::RunStatus status = engine::run_status(dir, key, engine::DigestCheck::kRehash);
    if (status.complete()) {
      ++intact;
    } else if (status.state == engine::RunState::kCorrupt) {
      ++damaged;
      problems.push_back("damaged " + key + ": " + status.reason);
    } else {
      ++absent;
    }
  }
  // Names the sweep does not account for: files left by hand, or planted. Run files are in the
  // subfolders runs/<ab>/, or in runs/ itself in a folder of the flat layout.
  std::vector<fs::path> folders{fs::path(dir) / "runs"};
  for (std::size_t f = 0; f < folders.size(); ++f) {
    const bool top = f == 0;
    std::error_code ec;
    for (fs::directory_iterator it(folders[f], ec), end; !ec && it != end; it.increment(ec)) {
      const std::string name = it->path().filename().string();
      const std::string key = name.substr(0, name.find('.'));
      const bool link = it->is_symlink(ec);
      if (top && name.rfind(kPrivateDirPrefix, 0) == 0) continue;  // a process's private directory
      if (top && name.size() == 2 && !link && it->is_directory(ec)) {
        folders.push_back(it->path());
        continue;
      }
      const bool in_place = top || key.compare(0, 2, folders[f].filename().string()) == 0;
      const bool known = keys.count(key) > 0 && in_place;
      // The run file that run_status() judged above (a link there is a damaged run).
      const bool checked = known && it->path().string() ==
                                        engine::found_run_path(engine::run_file_path(dir, key));
      if (link && !checked) {
        ++links;
        problems.push_back("link    " + it->path().string() + ": a symbolic link (never followed)");
      } else if (!known && !link) {
        problems.push_back("unknown " + it->path().string() +
                           (in_place ? ": not a run of this sweep" : ": not in its run's folder"));
      }
    }
  }
  for (const char* name : {"manifest.json", "index.h5", "summary.csv"}) {
    if (is_symlink((fs::path(dir) / name).string())) {
      ++links;
      problems.push_back(std::string("link    ") + (fs::path(dir) / name).string() +
                         ": a symbolic link (never followed)");
    }
  }
  engine::save_verified_digests(dir);
  std::cout << "verify " << dir << ": " << keys.size() << " runs, " << intact << " intact, "
            << damaged << " damaged, " << absent << " not complete (failed, pending or running), "
            << links << " other symbolic links\n";
  for (const auto& p : problems) std::cout << "  " << p << '\n';
  if (damaged > 0) std::cout << "rerun the sweep ('ilgm run' on it) to recompute the damaged runs\n";
  if (links > 0) std::cout << "ilgm never follows these links; remove them\n";
  return damaged + links > 0 ? 1 : 0;
}

}  // namespace ilgm::app
