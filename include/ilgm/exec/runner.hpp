// ilgm/exec/runner.hpp — runs many learners concurrently (README.md "Using it").
//
// Learners run on OpenMP worker threads, one learner per thread, dynamic scheduling, the runs
// expected to be longest first (expected_attempts). Each learner
// reports through a ResultSink that only pushes onto one bounded queue; a single writer thread
// pops the queue and owns all output (HDF5) calls, so a file is never shared by two writers and
// memory stays bounded. Runs that are already complete are skipped (resume is the default); a
// run whose learner throws is marked failed with its reason and the others go on (unless
// fail_fast); a stop request (SIGINT/SIGTERM) lets no new run start and discards running ones.
// Results of a run depend only on its RunSpec (configuration and seed), never on the thread
// count, the order or the other runs.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "ilgm/core/cpu_time.hpp"
#include "ilgm/sweep/run_spec.hpp"
#include "ilgm/store/run_store.hpp"
#include "ilgm/learn/results.hpp"

namespace ilgm::engine {

/// The attempts a run is expected to make, babbling plus test trials (snapshot_count tests of
/// test_attempts): the order in which run_all starts runs, longest first. It ignores what one
/// attempt costs, which depends on the preset and layer sizes.
std::int64_t expected_attempts(const Config& config);

/// Runs one learner to completion, reporting to `sink`. Must poll `stop` between attempts and
/// return early when it is set; calls `progress(n)` with attempts done since its last call.
/// Throws (RunError or any std::exception) when the run fails.
using LearnerFn = std::function<void(const RunSpec& run, learn::ResultSink& sink,
                                     const std::atomic<bool>& stop,
                                     const std::function<void(std::int64_t)>& progress)>;

struct RunnerOptions {
  int threads = 0;               ///< worker threads; 0 = all cores (omp_get_num_procs)
  bool fail_fast = false;        ///< stop the sweep at the first failed run
  std::size_t queue_capacity = 256;  ///< messages in flight to the writer (a message: one block,
                                     ///< test point, snapshot, posture, or 256 attempt rows)
  /// Bytes in flight to the writer (0: no bound but queue_capacity). 2 MiB holds ~7 SE1b
  /// weight snapshots and keeps an SE1b sweep's peak RSS at 26 MiB (bench/README.md, "engine:
  /// sweeps"); a bound of 4 MiB gave 29 MiB, 8 MiB 29-33 MiB.
  std::size_t queue_bytes = std::size_t{2} << 20;
  bool live_progress = false;    ///< rewrite one progress line (a terminal)
  double log_interval_s = 10.0;  ///< plain progress lines this often when not live
  std::ostream* progress_out = nullptr;  ///< where progress goes (nullptr: none)
};

/// kHeldElsewhere: another live process claimed the run (it computes it), or took this one's
/// claim over; the run is that process's, and neither done nor failed here.
enum class RunEnd { kDone, kSkipped, kFailed, kInterrupted, kNotStarted, kHeldElsewhere };
const char* run_end_name(RunEnd status);

struct RunOutcome {
  std::string key;
  RunEnd status = RunEnd::kNotStarted;
  std::string reason;        ///< why it failed
  double wall_seconds = 0.0;
  double cpu_seconds = 0.0;  ///< CPU time of the learner's thread during the run
};

struct SweepReport {
  std::vector<RunOutcome> runs;  ///< in the order of the runs given
  int done = 0, skipped = 0, failed = 0, interrupted = 0, not_started = 0, held_elsewhere = 0;
  double wall_seconds = 0.0;
  std::int64_t attempts = 0;     ///< attempts made by runs that were executed
  /// CPU time of the learners (the sum of RunOutcome::cpu_seconds) and of the writer thread
  /// plus the store's own threads (everything done with the results: with output disabled,
  /// only receiving them).
  /// Their ratio is what writing the results costs, measured without the machine's drift.
  double learner_cpu_seconds = 0.0;
  double writer_cpu_seconds = 0.0;
  /// Wall time from the end of the last learner to the writer's end (its last records written
  /// and every file published): what the sweep waits for its output at the end.
  double output_tail_seconds = 0.0;
};

/// Runs `runs` (skipping complete ones) and returns what happened to each.
SweepReport run_all(const RunTable& runs, RunStore& store, const LearnerFn& learner,
                    const RunnerOptions& options, std::atomic<bool>& stop);

}  // namespace ilgm::engine
