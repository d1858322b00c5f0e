// ilgm/sweep/manifest.hpp — manifest.json, the list of every run of a results directory.
//
// `ilgm run` writes <dir>/manifest.json before any run starts (docs/SWEEPS.md "The
// manifest"): the sweep (name, file, base, master seed, axes, output settings), its base
// configuration once, and every run with its key, replicate, seed, configuration hash and
// varied values, one line each. Status reports and notebooks read it to know what the
// directory should hold; it is read line by line, keeping 16 bytes per run, so a sweep of a
// million runs is read in bounded memory.
//
// A results directory belongs to one sweep (by name). Changing the sweep file and running again
// updates the manifest: the runs of the new version are listed under "runs", and runs of earlier
// versions that the file no longer produces stay listed under "earlier_runs", each with its
// configuration, so their files are still accounted for. Every `ilgm run` on the directory
// appends its provenance to <dir>/invocations.jsonl.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "ilgm/sweep/run_spec.hpp"

namespace ilgm::engine {

/// One `ilgm run` on a results directory: how and where it was made (docs/SWEEPS.md "The
/// manifest", "invocations"). A resume or another shard is another invocation; none of these
/// fields is checked against earlier invocations.
struct Invocation {
  std::string command;       ///< the command line, each word shell-quoted where it needs it
  std::string cwd;           ///< the working directory (relative paths of `command` start here)
  std::string version;       ///< ilgm version
  std::string git_commit;    ///< the commit ilgm was built from, or "unknown"
  int git_dirty = -1;        ///< 1 built with modified tracked files, 0 clean, -1 unknown
  std::string host;
  std::int64_t pid = 0;
  std::string sweep_file;    ///< the sweep as given: a file or a preset name
  std::string sweep_sha256;  ///< of Sweep::expanded (the sweep.toml this invocation wrote)
  std::string started;       ///< UTC, ISO 8601 ("2026-12-24T01:23:45Z")
  std::string ended;         ///< UTC, ISO 8601; "" while it runs or if it was killed
  int exit_status = -1;      ///< its exit status; -1 while it runs or if it was killed
};

struct Manifest {
  /// The sweep as last written; sweep.runs = its runs, sweep.fixed = its base configuration.
  Sweep sweep;
  RunTable earlier_runs;                ///< runs of earlier versions no longer in the sweep
  std::vector<Invocation> invocations;  ///< every `ilgm run` on the directory, in start order
  int format_version = 0;               ///< of the file read (2 or 3)
};

/// <dir>/manifest.json.
std::filesystem::path manifest_path(const std::filesystem::path& dir);
/// <dir>/invocations.jsonl: one line per start and per end of an `ilgm run`.
std::filesystem::path invocations_path(const std::filesystem::path& dir);

/// Creates `dir` if needed and makes <dir>/manifest.json describe `sweep` (pass the whole sweep,
/// never a shard: every shard then writes the same manifest). Runs listed by an existing
/// manifest but absent from `sweep` are kept as earlier runs. The file is written line by line
/// in a private directory and renamed into place only when its content changes, so shards
/// starting at the same time on a shared directory are safe, and memory stays at 16 bytes per
/// run (the old manifest's keys and the sweep's, sorted).
///
/// Also writes <dir>/sweep.toml (Sweep::expanded) when it differs. Read, check and write happen
/// under an advisory lock (flock on <dir>/.manifest.lock). A manifest of version 2 is rewritten
/// as version 3, its invocations moved to invocations.jsonl.
///
/// Throws InputError naming the directory if it already holds the manifest of a sweep with a
/// different name (both names in the message), the same sweep under a different master seed
/// (its runs would keep their keys but not their seeds) or other output settings, a run of the
/// sweep made with other run options, if the existing manifest cannot be read, or if the
/// directory cannot be written. Returns the manifest as written.
Manifest write_or_check_manifest(const std::filesystem::path& dir, const Sweep& sweep);

/// Appends `invocation` to <dir>/invocations.jsonl (manifest.json must exist), under the lock:
/// a line with the same host, pid and start as an earlier one is its end, which replaces it
/// when read. Separate from write_or_check_manifest() so that a folder where only the
/// provenance cannot be written (read-only) still reaches the runs, which then fail with their
/// own message. Throws InputError naming the file when it cannot be written.
void record_invocation(const std::filesystem::path& dir, const Invocation& invocation);

/// Reads <dir>/manifest.json (format version 3, or 2) and <dir>/invocations.jsonl. The runs are
/// read from their lines when they are asked for: a run's configuration (the base configuration
/// with its varied values, or its own), key and seed are checked against each other then (a
/// RunTable::operator[] that throws InputError naming the file and line); their keys now.
/// Throws InputError naming the file (and line) if it is missing, a link, not laid out as ilgm
/// writes it, or incomplete (cut short).
Manifest read_manifest(const std::filesystem::path& dir);

/// Checks every run of `m` (current and earlier) as reading it would: `ilgm verify`. Throws
/// InputError naming the line of the first run whose configuration does not give its key and
/// seed.
void check_manifest_runs(const Manifest& m);

}  // namespace ilgm::engine
