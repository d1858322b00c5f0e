// ilgm/store/run_file.hpp — one run's HDF5 result file: writing it as records arrive,
// publishing it atomically, recording failures, checking a file before trusting it, and content
// hashes of its datasets (the layout is docs/HDF5.md).
//
// A run's files live in the subfolder `<results dir>/runs/<ab>/` named by the first two hex
// digits of its key (256 subfolders: a sweep of a million runs puts about 4,000 runs in each,
// rather than millions of names in one folder, which parallel file systems serve worst):
//   <key>.h5           the published, complete run file (never exists half-written)
//   <key>.done.json    its completion record: size and SHA-256 of the file's bytes at
//                      publication, checked before the file is trusted or opened
//   <key>.claim        the claim of the process computing the run (ilgm/store/claims.hpp)
//   <key>.failed.json  why the run failed (reason, time); removed when a later attempt succeeds
// and `runs/.ilgm-tmp-*/` is a process's private directory (mode 0700): the files it is
// writing, renamed into place when complete (ilgm/core/safe_file.hpp); runs/ and the
// subfolders are one file system, so the renames are atomic. Folders written by older versions
// hold the same names in `runs/` itself (the flat layout); they are still read (found_run_path).
//
// Threading: every function here calls HDF5, which Debian builds without thread safety. All
// calls are serialised by one process-wide lock, so concurrent use is safe but not parallel; the
// engine gives every RunFileWriter to its single writer thread.
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "ilgm/core/safe_file.hpp"
#include "ilgm/store/claims.hpp"
#include "ilgm/sweep/run_spec.hpp"
#include "ilgm/store/run_store.hpp"
#include "ilgm/learn/results.hpp"

namespace ilgm::engine {

inline constexpr const char* kRunFormat = "ilgm-run";  ///< root attribute `format`
/// Root attribute `format_version` (docs/HDF5.md): files of another version are rerun.
inline constexpr std::int64_t kRunFormatVersion = 6;

/// `<results_dir>/runs/<ab>`, the subfolder of run `key`'s files (`ab`: the key's first two
/// characters).
std::string run_dir(const std::string& results_dir, const std::string& key);
/// `run_dir()/<key>.h5`, the published run file.
std::string run_file_path(const std::string& results_dir, const std::string& key);
/// `run_dir()/<key>.done.json`, the completion record.
std::string run_record_path(const std::string& results_dir, const std::string& key);
/// `run_dir()/<key>.failed.json`, the failure record.
std::string run_failure_path(const std::string& results_dir, const std::string& key);
/// The name `path`, a name in a run's subfolder (the functions above, run_claim_path), has in
/// `runs/` itself: where the flat layout of folders written by older versions keeps it.
std::string flat_run_path(const std::string& path);
/// The name a reader looks at for `path`, a name in a run's subfolder: `path` if anything is
/// there, else flat_run_path(path) if anything is there, else `path`. lstat(2) only. Does not
/// check the subfolder: a reader that looks into it checks first that it is not a symbolic link
/// (run_status does).
std::string found_run_path(const std::string& path);
/// found_run_path(run_file_path()) relative to `results_dir`, as index.h5 links it:
/// `runs/<ab>/<key>.h5`, or `runs/<key>.h5` in a folder of the flat layout.
std::string relative_run_file(const std::string& results_dir, const std::string& key);
/// Makes `dir`, a run's subfolder (run_dir), if it is missing, fsyncing `runs/` so that its name
/// survives a crash of the machine with the files published into it. Throws RunError if a
/// symbolic link or a file is there (never followed) or it cannot be made.
void ensure_run_dir(const std::string& dir);
/// This process's private directory in `<results_dir>/runs/`, where it writes files before
/// renaming them into their subfolders: made at the first call for a folder (after removing the
/// private directories of processes that are gone, remove_stale_private_dirs), made again if it
/// vanished, and removed at the process's exit. Creates `runs/` if needed; throws RunError if
/// `runs/` is a symbolic link or cannot be created. Thread-safe.
std::string run_workspace(const std::string& results_dir);
/// Where RunFileWriter writes run `key` in this process: `run_workspace()/<key>.h5`.
std::string run_temp_path(const std::string& results_dir, const std::string& key);

/// Version of the completion record's layout (`record_version`).
inline constexpr int kRecordVersion = 1;
/// The completion record of a published run file: written by publish_run_files() beside it, as
/// JSON {"format": "ilgm-record", "record_version", "key", "file", "format_version", "bytes",
/// "sha256", "published"} (docs/HDF5.md, "Completion records").
struct CompletionRecord {
  std::string key;
  std::string file;  ///< the run file's name, "<key>.h5"
  std::int64_t format_version = 0;
  FileDigest digest;
  std::string published;  ///< ISO 8601 UTC
};
std::string completion_record_text(const CompletionRecord& record);
/// Parses a record; throws RunError naming `where` for text that is not one.
CompletionRecord parse_completion_record(const std::string& text, const std::string& where);

/// One column (metric) of a small result table: its name, unit and what it holds. The lists
/// below are the single description of the tables used by the writer, the checks, the index and
/// the docs.
struct ColumnInfo {
  const char* name;
  const char* units;  ///< "1" dimensionless, "count", "index", "rad", "mu", "code" (enum), "s"
  const char* description;
  bool integer;  ///< an integer (count, index, code), stored exactly as float64
};

/// The names of `columns`, in order.
std::vector<std::string> column_names(const std::vector<ColumnInfo>& columns);

/// Columns of `/curve`, a float64 `[block, metric]` dataset (one row per block of
/// `curve_block` attempts), in column order.
const std::vector<ColumnInfo>& curve_columns();
/// Columns of `/test`, a float64 `[snapshot, metric]` dataset (one row per test-mode
/// evaluation), in column order.
const std::vector<ColumnInfo>& test_columns();
/// Fields of `/conditions`, a float64 `[condition, field]` dataset: the conditions test mode
/// evaluates (learn::ConditionSet::tests), one row each: on_grid, the object placement, the
/// fractional grid position.
const std::vector<ColumnInfo>& condition_columns();
/// Metrics of `/test_conditions`, a float64 `[snapshot, condition, metric]` dataset: each
/// test-mode evaluation per condition of `/conditions` (learn::ConditionResult).
const std::vector<ColumnInfo>& condition_test_columns();
/// A condition's row of `/conditions` and its row of `/test_conditions`, in column order.
std::vector<double> condition_row(const learn::ConditionResult& result);
std::vector<double> condition_test_row(const learn::ConditionResult& result);
/// Columns of `/postures`, a float64 `[sample, metric]` dataset: attempt, condition, the object
/// placement, E, grasp_type, then one column per joint (joint_names(), rad).
const std::vector<ColumnInfo>& posture_columns();
/// Index of the first joint column in posture_columns().
inline constexpr std::size_t kPostureFirstJoint = 8;
/// Names of the arm and hand joints in the order of sim::JointVector (the joint columns of
/// `/postures`, attribute `joint_names`).
const std::vector<std::string>& joint_names();

/// When a run ran: recorded as provenance (start/end in ISO 8601 UTC, wall time in seconds).
struct RunTimes {
  std::chrono::system_clock::time_point start;
  std::chrono::system_clock::time_point end;
  double wall_time_s = 0.0;  ///< measured on a steady clock by the caller
};

/// A run file written, complete and closed under its temporary name, not yet published.
struct ClosedRunFile {
  std::string key;
  std::string temp_path;     ///< in the writer's private directory (run_temp_path)
  std::string final_path;    ///< run_file_path(): runs/<ab>/<key>.h5
  std::string record_path;   ///< run_record_path(): runs/<ab>/<key>.done.json
  std::string failure_path;  ///< run_failure_path(), removed once the file is published
  std::string results_dir;   ///< its results folder ("" in tests: no verified digest noted)
  /// The run's claim: checked before the file is published (a run whose claim another process
  /// took over is discarded) and released after. None: the caller does not claim runs (tests).
  std::shared_ptr<RunClaim> claim;
};

/// From this many files on, publish_run_files() makes them durable with one syncfs(2) of their
/// file system rather than one fsync(2) each.
inline constexpr std::size_t kSyncFileSystemFrom = 3;

/// Publishes closed run files. First each file's claim is checked (a file whose claim was lost
/// is deleted and returned with `lost_claim`), its size and SHA-256 computed and its completion
/// record written beside it in the private directory; then the files and records are made
/// durable (one syncfs for several files in one directory, else an fsync each); then, for each
/// run, its subfolder is checked (ensure_run_dir), the record is renamed to its name and then
/// the file to its own (each atomic on POSIX file systems: the file appears with its record in
/// place), and a stale failure record removed; then each subfolder is fsynced once and the
/// claims released. A file that cannot be made durable or renamed is deleted and returned with
/// the reason, and the others are published even so; a subfolder that cannot be fsynced fails
/// the files in it, which stay published. Never throws for a file system error.
std::vector<PublishFailure> publish_run_files(const std::vector<ClosedRunFile>& files);

/// Streams one run's results into run_temp_path() as they arrive (memory stays constant:
/// rows are buffered at most one chunk at a time) and publishes the file with finish().
/// Records must arrive in the order the learner produces them (blocks 0, 1, 2, ...).
/// Failures of HDF5 or of the file system throw RunError naming the file and the object.
class RunFileWriter final : public learn::ResultSink {
 public:
  /// Creates `<results_dir>/runs/` if needed and the temporary file (replacing a stale one left
  /// by an interrupted run), and writes the identity, configuration and build provenance.
  /// `output.compression` (0..9) is the deflate level of chunked datasets; weights are written
  /// only when `output.write_weights`; `/attempts` exists when `spec.config.record_attempts`.
  RunFileWriter(const std::string& results_dir, const RunSpec& spec, const std::string& sweep_name,
                const OutputSettings& output);
  /// Aborts (deletes the temporary file) unless finish() succeeded.
  ~RunFileWriter() override;
  RunFileWriter(const RunFileWriter&) = delete;
  RunFileWriter& operator=(const RunFileWriter&) = delete;

  void on_block(const learn::BlockStats& block) override;
  void on_test(const learn::TestPoint& test) override;
  void on_snapshot(const learn::WeightSnapshot& snapshot) override;
  void on_attempt(const learn::AttemptRecord& record) override;
  void on_posture(const learn::PostureSample& posture) override;

  /// Writes buffered rows and the run-time provenance, sets the root attribute `complete` = 1
  /// (the last write), closes the file, fsyncs it, renames it to `runs/<ab>/<key>.h5` (atomic
  /// on POSIX file systems), fsyncs the subfolder and removes a stale `<key>.failed.json`:
  /// publish_run_files({close(times)}), throwing its failure.
  /// After a throw the writer is unusable; destroy it (or call abort()) to remove the temporary.
  void finish(const RunTimes& times);
  /// finish() up to closing the file, which stays complete under its temporary name; the
  /// temporary is then the caller's, to publish (publish_run_files) or delete.
  ClosedRunFile close(const RunTimes& times);
  /// Closes the file and deletes the temporary. Never throws; idempotent; no-op after finish().
  void abort() noexcept;

  const std::string& path() const;       ///< the published path, run_file_path()
  const std::string& temp_path() const;  ///< the temporary path, run_temp_path()

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Records that a run failed: run_failure_path() = {key, replicate, seed, reason, time}
/// (written in the private directory and renamed). Throws RunError if it cannot be written.
void write_failure(const std::string& results_dir, const RunSpec& spec, const std::string& reason);

struct FailureRecord {
  std::string reason;
  std::string time;  ///< ISO 8601 UTC
};
/// The failure record of run `key`, if there is one, at found_run_path(run_failure_path()) (an
/// unreadable record gives a reason that says so rather than an exception).
std::optional<FailureRecord> read_failure(const std::string& results_dir, const std::string& key);

/// What is known about one run's output. The values are also the codes of the `status` enum
/// in index.h5.
enum class RunState : std::int8_t {
  kComplete = 0,    ///< published, and its bytes match its completion record
  kIncomplete = 1,  ///< claimed: being computed, or interrupted (a stale claim)
  kFailed = 2,      ///< a failure record and no complete file
  kCorrupt = 3,     ///< a file at the published name that its record does not vouch for
  kMissing = 4,     ///< nothing on disk: not run yet
};
const char* run_state_name(RunState state);

struct RunStatus {
  RunState state = RunState::kMissing;
  std::string reason;  ///< why it is not complete (empty when complete)
  bool complete() const { return state == RunState::kComplete; }
};

/// The state of run `key` in a results directory, without opening any file with HDF5: corrupt
/// if its subfolder is a symbolic link or not a directory (never looked into); else the
/// published file if there is one (a link there is corrupt; otherwise complete only if its
/// completion record is readable, names this key and this format version, and matches the
/// file's size and SHA-256), else its failure record, else its claim (incomplete), else
/// missing. Each name is looked up with found_run_path() (the record beside the file found), so
/// a folder of the flat layout reads alike. Never throws for a bad file; thread-safe.
///
/// With DigestCheck::kUnchanged, a file whose inode, size, modification and change times are
/// those it had when its bytes last matched its record (in this process, or as
/// save_verified_digests() wrote them to <results_dir>/.verified-digests) is not hashed again:
/// any write to the file, or its replacement, changes its change time, which no user can set.
/// kRehash (`ilgm verify`) hashes every file, so damage that bypasses the file system (a failing
/// disk) is found too.
enum class DigestCheck { kUnchanged, kRehash };
RunStatus run_status(const std::string& results_dir, const std::string& key,
                     DigestCheck check = DigestCheck::kUnchanged);

/// How many run files run_status() has hashed in this process, and how many it found unchanged
/// since they were last verified (not hashed).
struct DigestCounts {
  std::uint64_t hashed = 0, unchanged = 0;
};
DigestCounts digest_counts();

/// Notes that the file at `path`, run `key`'s, holds the bytes whose SHA-256 is `sha256`, as
/// it is now (publication: the bytes were hashed for its record); for save_verified_digests().
void note_verified(const std::string& results_dir, const std::string& key, const std::string& path,
                   const std::string& sha256);

/// Writes the digests run_status() verified in `results_dir`, merged with those it read there,
/// to <results_dir>/.verified-digests (replaced atomically, a link there never followed); only
/// when there is something new. Best effort: a folder that cannot be written keeps no cache.
void save_verified_digests(const std::string& results_dir);

/// SHA-256 (lower-case hex) of every dataset of an HDF5 file, keyed by its path ("/curve",
/// "/weights/W_HR"), over its datatype signature, its shape and its data bytes (as stored, in
/// little-endian order), read in slabs so memory stays bounded. The attributes of each object
/// are hashed as one more entry "<path>@attrs" (e.g. "/config@attrs"). Excluded, because they
/// differ between identical runs: the `/provenance` group and the root attribute `sweep`.
/// Two runs are bit-identical when their maps are equal. Throws InputError naming the file for
/// a file that cannot be read.
std::map<std::string, std::string> dataset_hashes(const std::string& path);

/// ISO 8601 UTC text of a time point, millisecond resolution ("2024-05-01T12:34:56.789Z").
std::string iso8601_utc(std::chrono::system_clock::time_point time);

}  // namespace ilgm::engine
