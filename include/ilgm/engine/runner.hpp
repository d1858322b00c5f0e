// ilgm/engine/runner.hpp — runs many learners concurrently (README.md "Using it").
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

#include "ilgm/engine/attempt_chunks.hpp"
#include "ilgm/engine/run_spec.hpp"
#include "ilgm/learn/results.hpp"

namespace ilgm::engine {

/// Where one run's results go; used on the writer thread only.
class RunOutput : public learn::ResultSink {
 public:
  /// Completes the run's output (e.g. closes the file), which the store publishes now or in
  /// its next publish(). Wall time on a steady clock.
  virtual void finish(std::chrono::system_clock::time_point start,
                      std::chrono::system_clock::time_point end, double wall_seconds) = 0;
  /// Discards everything written (interrupted or failed run).
  virtual void abort() = 0;
  /// The next chunk of the per-attempt table, encoded by the learner's thread; sent instead of
  /// on_attempt() rows only to the outputs of a store whose attempt_chunk_compression() says
  /// so. This default throws InternalError.
  virtual void on_attempt_chunk(const AttemptChunk& chunk);
  /// Starts putting what has been written so far on its way to disk, without waiting for it;
  /// best effort. The writer calls it after every batch of records once the sweep's last
  /// runs have started (RunStore::last_runs_started). Default: nothing.
  virtual void start_writeback() {}
};

/// An output that keeps nothing (output disabled), and a base for outputs that observe only
/// some of the records (tests).
class NullOutput : public RunOutput {
 public:
  void on_block(const learn::BlockStats&) override {}
  void on_test(const learn::TestPoint&) override {}
  void on_snapshot(const learn::WeightSnapshot&) override {}
  void on_attempt(const learn::AttemptRecord&) override {}
  void on_posture(const learn::PostureSample&) override {}
  void finish(std::chrono::system_clock::time_point, std::chrono::system_clock::time_point,
              double) override {}
  void abort() override {}
};

/// A finished run whose results could not be published, and why.
struct PublishFailure {
  std::string key;
  std::string reason;
};

/// The results directory as the runner sees it. Called from the main thread before the workers
/// start (is_complete) and from the writer thread afterwards (open, record_failure).
class RunStore {
 public:
  virtual ~RunStore() = default;
  /// True if the run's result is complete and valid (it is then skipped).
  virtual bool is_complete(const RunSpec& run) = 0;
  virtual std::unique_ptr<RunOutput> open(const RunSpec& run) = 0;
  /// Records why a run failed, for `ilgm status`.
  virtual void record_failure(const RunSpec& run, const std::string& reason) = 0;
  /// A run that succeeded clears an earlier failure record.
  virtual void clear_failure(const RunSpec& run) = 0;
  /// A store may publish finished runs in groups (the HDF5 store: one sync of the disk for
  /// all the files that finished within a second). The writer calls this after every batch of
  /// records with `all` = false, and once at the end with `all` = true: then everything is
  /// published before it returns. Returns the runs that could not be published, which the
  /// runner marks failed; never throws.
  virtual std::vector<PublishFailure> publish(bool all) {
    (void)all;
    return {};
  }
  /// CPU time used by the store's own threads so far (the HDF5 store's publisher), counted
  /// with the writer's in SweepReport::writer_cpu_seconds.
  virtual double thread_cpu_seconds() const { return 0.0; }
  /// The deflate level at which the learners' threads encode the per-attempt table themselves
  /// and send its chunks (RunOutput::on_attempt_chunk), so that each pays for its own table
  /// and the writer does not take that time from one of them; none (the default): they send
  /// the rows (on_attempt).
  virtual std::optional<int> attempt_chunk_compression() const { return std::nullopt; }
  /// No run starts after the ones in progress, so the learners leave CPU time free from now
  /// on, and the sweep ends when the last of them, and its output, is done. Called once, on
  /// the writer thread, after the batch in which the writer first sees this; from then on the
  /// writer also calls start_writeback() on the open outputs after every batch. A store that
  /// holds results back (the HDF5 store's groups of files) sends them to disk now, while the
  /// last learners run, rather than all at the sweep's end, which then waits only a few
  /// milliseconds for its output (bench/README.md, "engine: sweeps"). Default: nothing.
  virtual void last_runs_started() {}
};

/// The attempts a run is expected to make, babbling plus test trials (snapshot_count tests of
/// test_attempts): the order in which run_all starts runs, longest first. It ignores what one
/// attempt costs, which depends on the preset and layer sizes.
std::int64_t expected_attempts(const Config& config);

/// CPU time consumed so far by the calling thread, in seconds (its CPU clock; 0 if the clock
/// cannot be read). What SweepReport's CPU times are measured with.
double thread_cpu_seconds();

/// A store that writes nothing (output disabled; benchmarks of the learners alone).
std::unique_ptr<RunStore> make_null_store();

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
  /// The writer thread under SCHED_IDLE while the learners do not wait for it
  /// (ilgm/engine/thread_priority.hpp); false: at the learners' priority throughout.
  bool idle_priority_writer = true;
};

enum class RunEnd { kDone, kSkipped, kFailed, kInterrupted, kNotStarted };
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
  int done = 0, skipped = 0, failed = 0, interrupted = 0, not_started = 0;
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
SweepReport run_all(const std::vector<RunSpec>& runs, RunStore& store, const LearnerFn& learner,
                    const RunnerOptions& options, std::atomic<bool>& stop);

}  // namespace ilgm::engine
