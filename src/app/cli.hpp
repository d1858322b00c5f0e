// src/app/cli.hpp — the command-line flags shared by the sweep commands (`ilgm plan`, `ilgm run`).
//
//   SWEEP.toml                 the sweep file (one positional argument)
//   --set KEY=VALUE            override a key (repeatable; applied in order, after the file)
//   --shard K --of N           only the K-th of N balanced shards (1 <= K <= N)
//   --output DIR               results directory (default: the sweep's, results/<name>)
//   --threads N                worker threads (default 0 = all cores)
//   --fail-fast                stop the sweep at the first failed run
//   --no-index                 skip building index.h5 at the end (shards run in parallel)
//   --help, -h                 print the command's usage
//
// Flags take their value as the next argument or after '=' (--threads=4). Every error is an
// InputError naming the flag.
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

#include "commands.hpp"

namespace ilgm::app {

/// The flags a command accepts (bit set).
enum SweepFlag : unsigned {
  kFlagSet = 1u << 0,
  kFlagShard = 1u << 1,
  kFlagOutput = 1u << 2,
  kFlagThreads = 1u << 3,
  kFlagFailFast = 1u << 4,
  kFlagNoIndex = 1u << 5,
  kAllSweepFlags = kFlagSet | kFlagShard | kFlagOutput | kFlagThreads | kFlagFailFast | kFlagNoIndex,
};

struct SweepOptions {
  std::string sweep_file;                  ///< the positional SWEEP.toml
  std::vector<std::string> set_overrides;  ///< "KEY=VALUE" of every --set, in order
  int shard = 1;                           ///< --shard K (1 when not sharded)
  int shards = 1;                          ///< --of N (1 when not sharded)
  std::string output_dir;                  ///< --output DIR ("" = the sweep's own)
  int threads = 0;                         ///< --threads N (0 = all cores)
  bool fail_fast = false;                  ///< --fail-fast
  bool no_index = false;                   ///< --no-index
  bool help = false;                       ///< --help or -h was given (nothing else is checked)
};

/// Parses `args` of `command` ("plan", "run"), accepting the flags in `accepted`. Throws
/// InputError naming the flag for an unknown or unaccepted flag, a missing or malformed value,
/// --shard without --of (or the reverse), K outside 1..N, a missing or second sweep file.
SweepOptions parse_sweep_options(const Args& args, unsigned accepted, const std::string& command);

/// Prints `rows` under `header` as left-aligned columns two spaces apart.
void print_table(std::ostream& out, const std::vector<std::string>& header,
                 const std::vector<std::vector<std::string>>& rows);

/// The usage lines of the flags in `accepted`, for --help texts.
std::string sweep_options_help(unsigned accepted);

}  // namespace ilgm::app
