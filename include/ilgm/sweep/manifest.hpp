// ilgm/sweep/manifest.hpp — manifest.json, the list of every run of a results directory.
//
// `ilgm run` writes <dir>/manifest.json before any run starts (docs/SWEEPS.md "The
// manifest"): the sweep (name, file, base, master seed, axes, output settings) and every run
// with its key, replicate, seed, configuration hash, varied values and full configuration.
// Status reports and notebooks read it to know what the directory should hold.
//
// A results directory belongs to one sweep (by name). Changing the sweep file and running again
// updates the manifest: the runs of the new version are listed under "runs", and runs of earlier
// versions that the file no longer produces stay listed under "earlier_runs", so their files are
// still accounted for. The layout of the file is documented in docs/SWEEPS.md "The manifest".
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
  Sweep sweep;                        ///< the sweep as last written; sweep.runs = its runs
  std::vector<RunSpec> earlier_runs;  ///< runs of earlier versions no longer in the sweep
  std::vector<Invocation> invocations;  ///< every `ilgm run` on the directory, in start order
};

/// <dir>/manifest.json.
std::filesystem::path manifest_path(const std::filesystem::path& dir);

/// Creates `dir` if needed and makes <dir>/manifest.json describe `sweep` (pass the whole sweep,
/// never a shard: every shard then writes the same manifest). Runs listed by an existing
/// manifest but absent from `sweep` are kept as earlier runs. The file is replaced atomically
/// (written under a unique temporary name, then renamed) and only when its content changes, so
/// shards starting at the same time on a shared directory are safe.
///
/// Also writes <dir>/sweep.toml (Sweep::expanded) when it differs. The invocations of an
/// existing manifest are kept. Read, check and write happen under an advisory lock (flock on
/// <dir>/.manifest.lock), so that shards starting together each keep their invocation.
///
/// Throws InputError naming the directory if it already holds the manifest of a sweep with a
/// different name (both names in the message) or the same sweep under a different master seed
/// (its runs would keep their keys but not their seeds), if the existing manifest cannot be
/// read, or if the directory cannot be written. Returns the manifest as written.
Manifest write_or_check_manifest(const std::filesystem::path& dir, const Sweep& sweep);

/// Records `invocation` in <dir>/manifest.json (written by write_or_check_manifest() first): the
/// entry with the same host, pid and start is replaced (so a second call records the end), else
/// it is appended; under the lock. Separate from write_or_check_manifest() so that a folder
/// where only the provenance cannot be written (read-only) still reaches the runs, which then
/// fail with their own message. Throws InputError as read_manifest() does, or naming the file
/// when it cannot be written.
void record_invocation(const std::filesystem::path& dir, const Invocation& invocation);

/// Reads <dir>/manifest.json. Every run's configuration, key and seed are rebuilt and checked
/// against each other. Throws InputError naming the file if it is missing, malformed or
/// inconsistent.
Manifest read_manifest(const std::filesystem::path& dir);

}  // namespace ilgm::engine
