// src/app/cli.hpp — the command lines of every `ilgm` command, parsed by CLI11.
//
// CommandLine wraps one CLI::App per command with the project's conventions:
//   - `--help` / `-h` prints the command's hand-written usage text (stdout, exit 0);
//   - flags take their value as the next argument or after '=' (--threads=4); a flag given
//     twice keeps the last value, except --set, which is repeatable and applied in order;
//   - every error — unknown flag, missing value, bad value, unknown preset/group/key, a
//     missing or extra positional argument — is an InputError, which main.cpp prints as
//     `ilgm <command>: error: <message>` on stderr with exit status 2. Unknown flags and
//     names get a "did you mean" suggestion when one is close (ilgm/core/suggest.hpp).
//
// The sweep commands (`ilgm plan`, `ilgm run`) share these flags:
//   SWEEP                      a sweep file or a preset name (one positional argument)
//   --set KEY=VALUE[,VALUE...] override a key (repeatable; applied in order, after the file);
//                              several values make the key a [product] axis
//   --replicates N             replicates 0..N-1 (instead of the file's [seeds])
//   --name NAME                the sweep name (and so the default results directory)
//   --master-seed S            the master seed
//   --shard K --of N           only the K-th of N balanced shards (1 <= K <= N)
//   --output DIR               results directory (default: the sweep's, results/<name>)
//   --threads N                worker threads, 1..kMaxThreads (default: all cores)
//   --fail-fast                stop the sweep at the first failed run
//   --no-index                 skip building index.h5 at the end (shards run in parallel)
#pragma once

#include <CLI/CLI.hpp>
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "commands.hpp"
#include "ilgm/sweep/sweep.hpp"

namespace ilgm::app {

/// The largest --threads: more learners than this on one machine is a typo (--threads 200000
/// once crashed in the OpenMP runtime); threads beyond the number of runs only wait.
inline constexpr int kMaxThreads = 1024;

/// One command's command line (see the file comment).
class CommandLine {
 public:
  /// `command` as in "ilgm <command>"; `usage` is printed for --help (nothing when "").
  CommandLine(std::string command, std::string usage);

  /// Parses `args` (the arguments after the command name). Returns false when --help printed
  /// the usage (nothing else is checked then); throws InputError for every bad argument.
  bool parse(const Args& args);

  /// " (see 'ilgm <command> --help')", the tail of the messages about a command line.
  std::string see() const;
  /// Throws InputError(message + see()).
  [[noreturn]] void fail(const std::string& message) const;

  /// --flag VALUE, an integer in min..max (decimal digits only).
  template <class Int>
  CLI::Option* add_integer(const std::string& flag, Int& target, std::uint64_t min,
                           std::uint64_t max);
  /// --flag VALUE, a finite number (strtod).
  CLI::Option* add_number(const std::string& flag, double& target);
  CLI::Option* add_number(const std::string& flag, std::optional<double>& target);
  /// --flag VALUE, any text (not empty when `non_empty`).
  CLI::Option* add_text(const std::string& flag, std::string& target, bool non_empty = false);
  /// --flag without a value.
  CLI::Option* add_switch(const std::string& flag, bool& target);
  /// --set KEY=VALUE, repeatable: KEY must be a configuration key (with a suggestion, or the
  /// hint that a sweep-file key such as 'replicates' does not belong here).
  CLI::Option* add_set(std::vector<std::string>& overrides);
  /// --flag NAME, one of `choices`: otherwise "unknown <what> 'NAME' (did you mean ...?)
  /// (<what>s: ...)".
  CLI::Option* add_choice(const std::string& flag, std::string& target,
                          std::vector<std::string> choices, const std::string& what);
  /// --preset NAME, one of preset_names() (with a suggestion).
  CLI::Option* add_preset(std::string& name);
  /// A positional argument (one; a second one is an error naming `what`, e.g. "the sweep file").
  CLI::Option* add_positional(const std::string& name, const std::string& what,
                              std::string& target);
  /// Positional arguments (any number).
  CLI::Option* add_positionals(const std::string& name, std::vector<std::string>& target);

  CLI::App& app() { return app_; }

 private:
  CLI::Option* add_checked(const std::string& flag, std::string& text,
                           std::function<std::string(const std::string&)> check);
  std::string command_;
  std::string usage_;
  CLI::App app_;
  std::vector<std::string> flags_;  // every flag, for "did you mean"
  std::string positional_what_;     // add_positional: what it is
  const std::string* positional_ = nullptr;
};

/// Why `text` is not a valid `--set KEY=VALUE` (the value's type and range are checked later,
/// where the configuration is built), or "" when it is.
std::string set_syntax_error(const std::string& text);

/// The flags a sweep command accepts (bit set).
enum SweepFlag : unsigned {
  kFlagSet = 1u << 0,
  kFlagShard = 1u << 1,
  kFlagOutput = 1u << 2,
  kFlagThreads = 1u << 3,
  kFlagFailFast = 1u << 4,
  kFlagNoIndex = 1u << 5,
  kFlagSweepArgs = 1u << 6,  ///< --replicates, --name, --master-seed
  kFlagPrintOutputDir = 1u << 7,  ///< --print-output-dir (plan only)
  kAllSweepFlags = kFlagSet | kFlagShard | kFlagOutput | kFlagThreads | kFlagFailFast |
                   kFlagNoIndex | kFlagSweepArgs,
};

struct SweepOptions {
  std::string sweep_file;                  ///< the positional SWEEP: a sweep file or a preset
  std::vector<std::string> set_overrides;  ///< "KEY=VALUE" of every --set, in order
  int shard = 1;                           ///< --shard K (1 when not sharded)
  int shards = 1;                          ///< --of N (1 when not sharded)
  std::string output_dir;                  ///< --output DIR ("" = the sweep's own)
  int threads = 0;                         ///< --threads N (0 = all cores)
  bool fail_fast = false;                  ///< --fail-fast
  bool no_index = false;                   ///< --no-index
  std::optional<std::int64_t> replicates;  ///< --replicates N
  std::optional<std::string> name;         ///< --name NAME
  std::optional<std::uint64_t> master_seed;  ///< --master-seed S
  bool print_output_dir = false;           ///< --print-output-dir
  bool help = false;                       ///< --help or -h was given (nothing else is checked)

  /// The sweep these options describe (SWEEP, --set, --replicates, --name, --master-seed,
  /// --output), for engine::load_sweep().
  engine::SweepArgs sweep_args() const;
};

/// Parses `args` of `command` ("plan", "run"), accepting the flags in `accepted`; --help or -h
/// sets `help` (the command prints its usage). Throws InputError naming the flag for an unknown or
/// unaccepted flag, a missing or malformed value, --shard without --of (or the reverse), K
/// outside 1..N, a missing or second sweep file.
SweepOptions parse_sweep_options(const Args& args, unsigned accepted, const std::string& command);

/// Prints `count` rows, row(r) each, under `header` as left-aligned columns two spaces apart;
/// row() is called twice per row (widths, then text), so no row is held.
void print_table(std::ostream& out, const std::vector<std::string>& header, std::size_t count,
                 const std::function<std::vector<std::string>(std::size_t)>& row);
/// Prints `rows` under `header` as left-aligned columns two spaces apart.
void print_table(std::ostream& out, const std::vector<std::string>& header,
                 const std::vector<std::vector<std::string>>& rows);

/// The usage lines of the flags in `accepted`, for --help texts.
std::string sweep_options_help(unsigned accepted);

// ---- template ---------------------------------------------------------------------------

/// Why `text` is not a decimal integer in min..max, or "".
std::string integer_error(const std::string& text, std::uint64_t min, std::uint64_t max);

template <class Int>
CLI::Option* CommandLine::add_integer(const std::string& flag, Int& target, std::uint64_t min,
                                      std::uint64_t max) {
  flags_.push_back(flag);
  return app_
      .add_option_function<std::string>(flag,
                                        [&target](const std::string& text) {
                                          target =
                                              static_cast<Int>(std::stoull(text));  // checked below
                                        })
      ->check(CLI::Validator(
          [min, max](std::string& text) { return integer_error(text, min, max); }, "N"));
}

}  // namespace ilgm::app
