// ilgm/store/claims.hpp — a run is claimed before it is computed, so that two processes that
// run the same sweep into one results folder (a resubmitted Slurm job overlapping the first, two
// shells) never both compute it and never both publish it.
//
// The claim of run <key> is the file `runs/<ab>/<key>.claim` beside the run's other files
// (ilgm/store/run_file.hpp), written whole in the claimant's private directory and linked to
// that name (link(2) never replaces a name and is atomic on local and NFS file systems alike),
// holding the claimant's host, pid and the pid's start time. It is
//   * live while its process runs (checked on the same host through /proc), or, for a claimant
//     on another host, while its modification time is less than the lease old: a claimant
//     renews (touches) its claims every lease / 4;
//   * stale otherwise, and then taken over: renamed aside (one rename wins), checked to be the
//     claim judged stale, removed, and the run claimed anew.
// A claimant checks that the claim file is still its own (same inode) before publishing, so a
// run whose claim was taken over (its process was stopped for longer than the lease) is
// discarded, never published twice.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <variant>

#include "ilgm/core/safe_file.hpp"

namespace ilgm::engine {

/// How long a claim of a process on another host stays live without being renewed.
inline constexpr std::chrono::seconds kClaimLease{600};

/// `run_dir()/<key>.claim` (ilgm/store/run_file.hpp).
std::string run_claim_path(const std::string& results_dir, const std::string& key);

/// What a claim file says.
struct ClaimInfo {
  std::optional<ProcessId> owner;  ///< nullopt: unreadable (being written, or damaged)
  std::string since;               ///< ISO 8601 UTC time of the claim ("" if unknown)
  bool stale = false;
  /// "held by pid 123 on host h since T" / "stale claim of pid 123 on host h (process gone)".
  std::string describe() const;
};

/// The claim of run `key` as another process sees it, at found_run_path(run_claim_path());
/// nullopt when there is none.
std::optional<ClaimInfo> read_claim(const std::string& results_dir, const std::string& key,
                                    std::chrono::seconds lease = kClaimLease);

/// Removes the claim of run `key` if it is stale, as a take-over would; a live claim is left.
/// For a run found complete: its claimant was killed between publishing it and releasing the
/// claim, and the claim would otherwise stay beside the result. Returns whether one was removed.
bool remove_stale_claim(const std::string& results_dir, const std::string& key,
                        std::chrono::seconds lease = kClaimLease);

/// A claim this process holds. Thread-safe; released (its file removed, if still this claim's)
/// on destruction.
class RunClaim {
 public:
  ~RunClaim();
  RunClaim(const RunClaim&) = delete;
  RunClaim& operator=(const RunClaim&) = delete;

  /// Claims run `key`, taking over a stale claim; makes the run's subfolder first
  /// (ensure_run_dir). Returns the claim, or what holds the run. Throws RunError when the claim
  /// file cannot be created (read-only folder, disk full, a symbolic link at the subfolder).
  static std::variant<std::unique_ptr<RunClaim>, ClaimInfo> acquire(
      const std::string& results_dir, const std::string& key,
      std::chrono::seconds lease = kClaimLease);

  /// Whether the claim file (path()) is still this claim's file (not released, not taken over).
  bool held() const;
  /// Touches the claim file (its modification time is the lease's start).
  void renew();
  /// Removes the claim file if it is still this claim's; idempotent.
  void release();
  /// Gives the claim up without touching the claim file (it was never linked into place).
  void abandon();
  const std::string& path() const { return path_; }

 private:
  RunClaim(std::string path, int fd);
  mutable std::mutex mutex_;
  std::string path_;
  int fd_ = -1;
  dev_t dev_ = 0;
  ino_t ino_ = 0;
};

}  // namespace ilgm::engine
