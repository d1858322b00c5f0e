// ilgm/store/run_store.hpp — where the runner sends each run's results: the RunStore interface
// (the results directory as the runner sees it) and the RunOutput of one run. The HDF5
// implementation is ilgm/store/hdf5_store.hpp; the runner (ilgm/exec/runner.hpp) knows only
// this interface.
#pragma once

#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "ilgm/learn/results.hpp"
#include "ilgm/sweep/run_spec.hpp"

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
  /// Another process took the run's claim over (this one was stopped longer than the lease):
  /// the file was discarded, and the run is the other process's, not a failure of this one.
  bool lost_claim = false;
};

/// What RunStore::claim() found.
enum class ClaimOutcome {
  kClaimed,   ///< this process computes the run
  kHeld,      ///< another live process computes it: skip it
  kComplete,  ///< another process completed it since the sweep was planned: skip it
};
struct ClaimResult {
  ClaimOutcome outcome = ClaimOutcome::kClaimed;
  std::string detail;  ///< who holds it (kHeld)
};

/// The results directory as the runner sees it. Called from the main thread before the workers
/// start (is_complete), from the learners' threads (claim) and from the writer thread
/// afterwards (open, record_failure, release).
class RunStore {
 public:
  virtual ~RunStore() = default;
  /// True if the run's result is complete and valid (it is then skipped).
  virtual bool is_complete(const std::string& key) = 0;
  /// Claims the run for this process before it is computed; thread-safe. A claimed run is
  /// released by its publication, record_failure() or release(). Throws RunError if the claim
  /// cannot be made (the run then fails). Default: always claimed (a store of one process).
  virtual ClaimResult claim(const RunSpec& run) {
    (void)run;
    return {};
  }
  /// Gives up the claim of a run that ends unpublished (interrupted); no-op without one.
  virtual void release(const RunSpec& run) { (void)run; }
  virtual std::unique_ptr<RunOutput> open(const RunSpec& run) = 0;
  /// Records why a run failed, for `ilgm status`, and releases its claim. A run whose claim
  /// another process took over is not recorded (it is that process's now).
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
};

/// A store that writes nothing (output disabled; benchmarks of the learners alone).
std::unique_ptr<RunStore> make_null_store();

}  // namespace ilgm::engine
