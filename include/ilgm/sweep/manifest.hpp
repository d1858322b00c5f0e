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

#include <filesystem>
#include <vector>

#include "ilgm/sweep/run_spec.hpp"

namespace ilgm::engine {

struct Manifest {
  Sweep sweep;                        ///< the sweep as last written; sweep.runs = its runs
  std::vector<RunSpec> earlier_runs;  ///< runs of earlier versions no longer in the sweep
};

/// <dir>/manifest.json.
std::filesystem::path manifest_path(const std::filesystem::path& dir);

/// Creates `dir` if needed and makes <dir>/manifest.json describe `sweep` (pass the whole sweep,
/// never a shard: every shard then writes the same manifest). Runs listed by an existing
/// manifest but absent from `sweep` are kept as earlier runs. The file is replaced atomically
/// (written under a unique temporary name, then renamed) and only when its content changes, so
/// shards starting at the same time on a shared directory are safe.
///
/// Throws InputError naming the directory if it already holds the manifest of a sweep with a
/// different name (both names in the message) or the same sweep under a different master seed
/// (its runs would keep their keys but not their seeds), if the existing manifest cannot be
/// read, or if the directory cannot be written. Returns the manifest as written.
Manifest write_or_check_manifest(const std::filesystem::path& dir, const Sweep& sweep);

/// Reads <dir>/manifest.json. Every run's configuration, key and seed are rebuilt and checked
/// against each other. Throws InputError naming the file if it is missing, malformed or
/// inconsistent.
Manifest read_manifest(const std::filesystem::path& dir);

}  // namespace ilgm::engine
