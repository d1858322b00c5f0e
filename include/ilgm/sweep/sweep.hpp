// ilgm/sweep/sweep.hpp — sweep files (sweeps/*.toml) expanded into run lists, and shards.
//
// A sweep file names a base (a paper preset SE1a..SE4 or another sweep file), fixes some keys
// ([set]), varies others ([product] grids, [[zip]] groups of paired lists, ranges, linspace) and
// repeats every configuration over a seeds axis ([seeds]). The format is documented with
// examples in docs/SWEEPS.md (also its "Run identity": keys, seeds, determinism).
//
// Run identity never depends on the order of the file, on the other runs, on sharding or on
// the run options (the keys of role RunOption in config_keys.inc: what is recorded and tested):
//   identity    = identity_json(config)   (the Science keys, sorted)
//   config_hash = sha256_u64(identity)
//   key         = first 16 hex digits of sha256(identity + "\n" + decimal replicate)
//   seed        = derive_seed({master_seed, config_hash, replicate})
// so adding a value to an axis, reordering the file, cutting the run list into shards or
// recording more leaves the key and the seed of every existing run unchanged. Run options
// cannot be axes: runs that differ only in them would share their keys.
//
// Every problem with the input is an InputError whose message names the file, the line and the
// key (or the --set flag), raised before anything runs.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "ilgm/core/config.hpp"
#include "ilgm/sweep/run_spec.hpp"

namespace ilgm::engine {

/// What a sweep may expand to (docs/SWEEPS.md, "Limits", with measurements). A larger sweep is
/// taken for a typo and refused with an InputError before its runs are made: a sweep holds 16
/// bytes per run (its key, and its position in a shard), so the bound keeps a plan, a shard and
/// a status under 200 MB. Tests and the fuzzer (tests/fuzz) pass smaller limits to reach the
/// same checks cheaply.
struct SweepLimits {
  /// Runs of the whole sweep, and so also values of one range or linspace and the replicate
  /// count (an axis longer than that could never be expanded).
  std::size_t max_runs = 1'000'000;
};

/// Reads the sweep file at `path` and expands it into its runs.
///
/// Resolution order: the base (a preset, or a base sweep file whose own base and [set] are
/// resolved first, recursively; cycles are an error), then this file's [set], then
/// `set_overrides` in order (each "KEY=VALUE", as given to `--set`; the last one for a key
/// wins). An override of a swept key removes that key from its axis: the key becomes fixed at
/// the given value (in a [[zip]] group the other columns stay paired).
///
/// Runs come in expansion order: the [product] axes and the [[zip]] groups in file order, the
/// first slowest (like nested loops), the replicates innermost. Each run's configuration has
/// passed set_value() checks and validate(). Sweep::output.dir defaults to "results/<name>".
///
/// Throws InputError (file, line, key in the message) for: a missing or unreadable file, TOML
/// syntax errors (file:line:column), unknown tables or keys (with the nearest valid name), wrong
/// types, out-of-range values, invalid configurations, zip lists of unequal length, an empty
/// axis or zero replicates, a run option as an axis, a key swept twice or both fixed and swept in
/// one file, duplicate values or zip rows (two runs with the same configuration and replicate), an
/// unknown preset (with suggestion), a base cycle, and a sweep beyond `limits`.
Sweep load_sweep(const std::filesystem::path& path,
                 const std::vector<std::string>& set_overrides = {},
                 const SweepLimits& limits = {});

/// A sweep as given on a command line (`ilgm run SOURCE --set ... --replicates N ...`, docs/
/// SWEEPS.md "Sweeps on the command line"): a sweep file or a preset, changed by the flags.
struct SweepArgs {
  /// A sweep file, or a preset name (SE1a..SE4): a sweep of that preset with no axes and one
  /// replicate, named after it. A preset's name always means the preset; any other word is a
  /// file.
  std::string source;
  /// "KEY=VALUE" or "KEY=V1,V2,...", in order. One value fixes the key (a swept key leaves its
  /// axis). Several values make the key a [product] axis: appended after the file's axes, or
  /// replacing the values of its [product] axis if the file sweeps it (a [[zip]] column cannot be
  /// replaced: error). A list-typed key takes one list as "1,2,3" or "[1,2,3]"; several lists
  /// "[1,2],[3,4]" are an axis.
  std::vector<std::string> set;
  std::optional<std::int64_t> replicates;   ///< --replicates N: replicates 0..N-1
  std::optional<std::string> name;          ///< --name NAME: the sweep name
  std::optional<std::uint64_t> master_seed; ///< --master-seed S
  /// --output DIR: the results directory (written into Sweep::expanded as [output] dir).
  std::optional<std::string> output_dir;
};

/// load_sweep() of a command line (see SweepArgs). The run keys and seeds equal those of the
/// sweep file that writes the same settings (Sweep::expanded is such a file). Errors name the
/// flag and the key ("--set: key 'Randomnes': unknown key (did you mean 'Randomness'?)",
/// "--set: key 'Randomness': element 2 of the list is empty"), or the file, line and key.
Sweep load_sweep(const SweepArgs& args, const SweepLimits& limits = {});

/// The sweep file of the directory `dir` a sweep writes: <dir>/sweep.toml (Sweep::expanded).
std::filesystem::path expanded_sweep_path(const std::filesystem::path& dir);

/// The run of `config` with replicate `replicate` under `master_seed`: fills config_json
/// (canonical_json, every key), config_hash, key and seed by the formulas above (varied is left
/// empty).
RunSpec make_run(const Config& config, std::int64_t replicate, std::uint64_t master_seed);

/// The key of the run (identity_json of its configuration, replicate): 16 lower-case hex digits.
std::string run_key(const std::string& identity, std::int64_t replicate);

/// The k-th (1-based) of n shards of `runs`, 1 <= k <= n.
///
/// The runs are sorted by key and cut into n contiguous blocks whose sizes differ by at most
/// one (block k holds sorted positions [floor((k-1)·N/n), floor(k·N/n)) of N runs). The shards
/// are disjoint and their union is `runs`; the result keeps the order of `runs`. The assignment
/// depends only on the set of keys, never on file order. Adding one run to the sweep moves at
/// most n-1 existing runs, each to a neighbouring shard (round robin over the sorted list would
/// move about half of them; key-hash modulo n would move none but balances only on average).
/// Throws InputError naming "--shard K --of N" if k or n is out of range.
RunTable shard_runs(const RunTable& runs, int k, int n);

}  // namespace ilgm::engine
