// `ilgm run SWEEP [--output DIR] [--set KEY=VALUE[,VALUE...] ...] [--replicates N] [--name NAME]
//  [--master-seed S] [--threads N] [--shard K --of N] [--fail-fast] [--no-index]`: expands the
// sweep (a sweep file or a preset), writes the manifest and DIR/sweep.toml, runs the learners
// concurrently, writes one HDF5 file per run, then index.h5 and summary.csv, and records the
// invocation's end in the manifest (README.md "Using it"; docs/SWEEPS.md).
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <ctime>
#include <cstdlib>  // std::getenv (ILGM_TEST_HOOKS)
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>

#include "cli.hpp"
#include "commands.hpp"
#include "ilgm/build_info.hpp"
#include "ilgm/core/error.hpp"
#include "ilgm/core/hash.hpp"
#include "ilgm/exec/progress.hpp"
#include "ilgm/exec/runner.hpp"
#include "ilgm/exec/signals.hpp"
#include "ilgm/store/hdf5_store.hpp"
#include "ilgm/store/index.hpp"
#include "ilgm/store/run_file.hpp"
#include "ilgm/sweep/manifest.hpp"
#include "ilgm/sweep/sweep.hpp"
#include "learner.hpp"

namespace ilgm::app {
namespace {

/// Splits one CSV line (fields may be double-quoted).
std::vector<std::string> csv_fields(const std::string& line) {
  std::vector<std::string> fields(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        fields.back() += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        fields.back() += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      fields.emplace_back();
    } else {
      fields.back() += c;
    }
  }
  return fields;
}

/// Prints, per configuration, the final test success (mean and 95% CI across seeds) from
/// summary.csv: the short table the quick start ends with.
void print_summary(const std::string& summary_path, const std::vector<std::string>& axes,
                   std::ostream& out) {
  std::ifstream in(summary_path);
  std::string line;
  if (!std::getline(in, line)) return;
  const auto header = csv_fields(line);
  auto column = [&](const std::string& name) {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return static_cast<int>(i);
    return -1;
  };
  const int c_config = column("config"), c_curve = column("curve"), c_step = column("step"),
            c_metric = column("metric"), c_n = column("n"), c_mean = column("mean"),
            c_low = column("ci95_low"), c_high = column("ci95_high");
  if (c_config < 0 || c_curve < 0 || c_metric < 0 || c_mean < 0) return;
  struct Row {
    long step = -1;
    std::vector<std::string> fields;
  };
  std::map<std::string, Row> last;  // config -> row of the last test step
  std::vector<std::string> order;
  while (std::getline(in, line)) {
    auto f = csv_fields(line);
    if (static_cast<int>(f.size()) != static_cast<int>(header.size())) continue;
    if (f[c_curve] != "test" || f[c_metric] != "success_rate") continue;
    const long step = std::stol(f[c_step]);
    auto it = last.find(f[c_config]);
    if (it == last.end()) {
      order.push_back(f[c_config]);
      last[f[c_config]] = Row{step, f};
    } else if (step > it->second.step) {
      it->second = Row{step, f};
    }
  }
  if (order.empty()) return;
  out << "\nfinal test success (alpha = 0, learning off) per configuration, across seeds:\n";
  std::vector<std::string> head = axes;
  head.insert(head.end(), {"n", "mean", "95% CI"});
  std::vector<std::vector<std::string>> rows;
  for (const auto& config : order) {
    const auto& f = last[config].fields;
    std::vector<std::string> row;
    for (const auto& axis : axes) {
      const int c = column(axis);
      row.push_back(c >= 0 ? f[c] : "?");
    }
    auto num = [&](int c) {
      std::ostringstream s;
      s << std::fixed << std::setprecision(3) << std::stod(f[c]);
      return s.str();
    };
    row.push_back(f[c_n]);
    row.push_back(num(c_mean));
    row.push_back(f[c_low] == "NaN" ? "-" : "[" + num(c_low) + ", " + num(c_high) + "]");
    rows.push_back(row);
  }
  std::ostringstream table;
  print_table(table, head, rows);
  std::istringstream lines(table.str());
  for (std::string row; std::getline(lines, row);) out << "  " << row << '\n';
}

/// Test-only fault injection that does not change any run's identity, compiled in only when
/// CMake's ILGM_TEST_HOOKS option is on (scripts/test.sh turns it on; a plain build ignores the
/// variable): ILGM_INJECT_FAULT=shard:K fails every run of shard K; key:PREFIX fails runs whose
/// key starts with PREFIX. The run then fails at its start with a reason naming the variable.
engine::LearnerFn with_injected_fault(engine::LearnerFn learner, [[maybe_unused]] int shard) {
#ifndef ILGM_TEST_HOOKS
  return learner;
#else
  const char* spec = std::getenv("ILGM_INJECT_FAULT");
  if (spec == nullptr || *spec == '\0') return learner;
  const std::string text(spec);
  const std::string reason = "injected fault (ILGM_INJECT_FAULT=" + text + ")";
  if (text.rfind("shard:", 0) == 0) {
    if (std::to_string(shard) != text.substr(6)) return learner;
    return [reason](const engine::RunSpec&, learn::ResultSink&, const std::atomic<bool>&,
                    const std::function<void(std::int64_t)>&) { throw RunError(reason); };
  }
  if (text.rfind("key:", 0) == 0) {
    const std::string prefix = text.substr(4);
    return [learner, prefix, reason](const engine::RunSpec& run, learn::ResultSink& sink,
                                     const std::atomic<bool>& stop,
                                     const std::function<void(std::int64_t)>& progress) {
      if (run.key.rfind(prefix, 0) == 0) throw RunError(reason);
      learner(run, sink, stop, progress);
    };
  }
  throw InputError("ILGM_INJECT_FAULT: expected shard:K or key:PREFIX, got '" + text + "'");
#endif
}

/// `word` as a POSIX shell reads it back: unchanged when it has only safe characters.
std::string shell_quoted(const std::string& word) {
  const bool plain = !word.empty() && word.find_first_not_of(
                                          "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"
                                          "0123456789_-+=.,/:@%^") == std::string::npos;
  if (plain) return word;
  std::string out = "'";
  for (const char c : word) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string utc_now() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
}

/// How and where this `ilgm run` was made (engine::Invocation), its end still open.
engine::Invocation this_invocation(const Args& args, const engine::Sweep& sweep) {
  engine::Invocation i;
  i.command = "ilgm run";
  for (const auto& a : args) i.command += " " + shell_quoted(a);
  std::error_code ec;
  i.cwd = std::filesystem::current_path(ec).string();
  i.version = build_info::kVersion;
  // CMake writes "unknown" when it finds no git checkout; an empty value means the same.
  i.git_commit = *build_info::kGitCommit != '\0' ? build_info::kGitCommit : "unknown";
  i.git_dirty = build_info::kGitDirty;
  char host[256] = {};
  if (gethostname(host, sizeof host - 1) != 0) std::snprintf(host, sizeof host, "unknown");
  i.host = host;
  i.pid = static_cast<std::int64_t>(::getpid());
  i.sweep_file = sweep.file;
  i.sweep_sha256 = sha256_hex(sweep.expanded);
  i.started = utc_now();
  return i;
}

}  // namespace

int cmd_run(const Args& args) {
  const SweepOptions options = parse_sweep_options(args, kAllSweepFlags, "run");
  if (options.help) {
    std::cout << "usage: ilgm run SWEEP [--output DIR] [--set KEY=VALUE[,VALUE...] ...]\n"
                 "                [--replicates N] [--name NAME] [--master-seed S] [--threads N]\n"
                 "                [--shard K --of N] [--fail-fast] [--no-index]\n"
                 "SWEEP is a sweep file or a preset name (SE1b: one run of the preset; with\n"
                 "--set KEY=V1,V2 --replicates N, a sweep over V1, V2 with N seeds each).\n"
                 "The whole sweep is written to DIR/sweep.toml: 'ilgm run DIR/sweep.toml' resumes it.\n"
                 "Runs every run of the sweep that is not complete yet (resume is the default),\n"
                 "one learner per worker thread, one HDF5 file per run in DIR/runs/<ab>/ (ab: the\n"
                 "key's first two digits), then builds DIR/index.h5 and DIR/summary.csv. Ctrl-C\n"
                 "stops cleanly (finished runs are kept). Runs that another live process has\n"
                 "claimed (runs/<ab>/<key>.claim) are skipped and listed; it computes them.\n"
                 "Exit status: 0 every run complete or held by another process, 1 a run failed,\n"
                 "2 bad input, 130/143 stopped.\n\n"
              << sweep_options_help(kAllSweepFlags);
    return 0;
  }
  // A bad ILGM_INJECT_FAULT is bad input: rejected before the manifest is written.
  const engine::LearnerFn learner = with_injected_fault(ilgm_learner(), options.shard);
  const engine::Sweep sweep = engine::load_sweep(options.sweep_args());
  const std::string dir = sweep.output.dir;
  engine::Invocation invocation = this_invocation(args, sweep);
  engine::write_or_check_manifest(dir, sweep);  // before anything runs; the whole sweep
  // The provenance of this invocation, at its start and at its end. The runs do not depend on
  // it: when it cannot be written, say so and go on (a read-only folder then fails the runs
  // with their own message), keeping the run's own exit status.
  const auto record = [&](const char* what) {
    try {
      engine::record_invocation(dir, invocation);
    } catch (const InputError& e) {
      std::cerr << "ilgm run: warning: could not record " << what
                << " of this run in the manifest: " << e.what() << '\n';
    }
  };
  record("the start");
  const auto finish = [&](int status) {
    invocation.ended = utc_now();
    invocation.exit_status = status;
    record("the end");
    return status;
  };
  const engine::RunTable runs = engine::shard_runs(sweep.runs, options.shard, options.shards);

  std::ostream& log = std::cerr;
  log << "ilgm run: sweep '" << sweep.name << "' (" << sweep.file << "), " << runs.size() << " of "
      << sweep.runs.size() << " runs";
  if (options.shards > 1) log << " (shard " << options.shard << " of " << options.shards << ")";
  log << ", results in " << dir << (sweep.output.enabled ? "" : " (output disabled)") << '\n';

  auto store = sweep.output.enabled ? engine::make_hdf5_store(dir, sweep.name, sweep.output)
                                    : engine::make_null_store();
  engine::RunnerOptions runner;
  runner.threads = options.threads;
  runner.fail_fast = options.fail_fast;
  runner.live_progress = ::isatty(STDERR_FILENO) == 1;
  runner.progress_out = &log;
  std::atomic<bool>& stop = engine::install_stop_handlers();
  const engine::SweepReport report = engine::run_all(runs, *store, learner, runner, stop);
  if (sweep.output.enabled) engine::save_verified_digests(dir);  // the runs it found complete

  if (report.skipped == static_cast<int>(runs.size())) {
    log << "ilgm run: nothing to do: all " << runs.size() << " runs are already complete\n";
  } else {
    log << "ilgm run: " << report.done << " done, " << report.skipped << " already complete, "
        << report.failed << " failed";
    if (report.interrupted + report.not_started > 0) {
      log << ", " << report.interrupted << " interrupted, " << report.not_started << " not started";
    }
    if (report.held_elsewhere > 0) {
      log << ", " << report.held_elsewhere << " held by another process";
    }
    log << " in " << engine::ProgressReporter::format_duration(report.wall_seconds) << " ("
        << report.attempts << " attempts)\n";
    if (sweep.output.enabled && report.learner_cpu_seconds > 0) {
      // What the results cost, from the threads' CPU clocks: unaffected by the machine's load.
      char line[200];
      std::snprintf(line, sizeof line,
                    "ilgm run: writing the results took %.2f s of CPU, %.1f %% of the learners' "
                    "%.2f s; after the last learner, %.3f s to finish\n",
                    report.writer_cpu_seconds,
                    100.0 * report.writer_cpu_seconds / report.learner_cpu_seconds,
                    report.learner_cpu_seconds, report.output_tail_seconds);
      log << line;
    }
  }
  for (const auto& outcome : report.runs) {
    if (outcome.status == engine::RunEnd::kFailed) {
      log << "  failed " << outcome.key << ": " << outcome.reason << '\n';
    } else if (outcome.status == engine::RunEnd::kHeldElsewhere) {
      log << "  skipped " << outcome.key << ": " << outcome.reason << '\n';
    }
  }
  const int signal_number = engine::stop_signal();
  if (signal_number != 0) {
    log << "ilgm run: stopped by signal " << signal_number
        << "; finished runs are kept, rerun the same command to resume\n";
    return finish(128 + signal_number);
  }
  if (sweep.output.enabled && !options.no_index) {
    engine::IndexOptions index_options;
    index_options.sweep_name = sweep.name;
    index_options.axes = sweep.axes;
    const auto index = engine::build_index(dir, sweep.runs, index_options);
    std::cout << "results: " << (std::filesystem::path(dir) / "runs").string() << " (" << index.complete << " of "
              << index.runs << " runs complete)\n"
              << "index:   " << index.index_path << "\nsummary: " << index.summary_path << '\n';
    print_summary(index.summary_path, sweep.axes, std::cout);
  } else if (sweep.output.enabled) {
    std::cout << "results: " << (std::filesystem::path(dir) / "runs").string()
              << " (index not built: run 'ilgm index " << dir << "' when all shards are done)\n";
  }
  if (report.failed > 0 || report.not_started > 0 || report.interrupted > 0) return finish(1);
  return finish(0);
}

}  // namespace ilgm::app
