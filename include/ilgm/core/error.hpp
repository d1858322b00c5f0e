// ilgm/core/error.hpp — the project's one error policy.
//
// * User input (sweep files, command line, HDF5 files read back) that is wrong throws
//   ilgm::InputError. Its message names what a person needs to act on: the file, the line and the
//   key where they are known ("sweeps/x.toml:12: key 'Randomnes': unknown key (did you mean
//   'Randomness'?)").
// * A learner whose numeric state becomes invalid, or a run-time failure of one run, throws
//   ilgm::RunError; the engine marks that run failed and goes on (failure isolation).
// * Programmer errors (broken invariants) use ILGM_DEMAND, which is always on, also in Release,
//   and throws ilgm::InternalError with the source location.
#pragma once

#include <stdexcept>
#include <string>

namespace ilgm {

/// Where a user-supplied value came from. Empty file means "command line" or "built-in".
struct SourceLocation {
  std::string file;  ///< path of the file as the user named it; "" if not from a file
  int line = 0;      ///< 1-based line; 0 if unknown
  std::string key;   ///< the configuration key concerned; "" if none

  /// "file:line: key 'K': " style prefix (parts that are unknown are left out).
  std::string prefix() const;
};

/// Bad user input. what() is the complete, human-readable message.
class InputError : public std::runtime_error {
 public:
  InputError(const SourceLocation& where, const std::string& message);
  explicit InputError(const std::string& message) : std::runtime_error(message) {}
  const SourceLocation& where() const { return where_; }

 private:
  SourceLocation where_;
};

/// A failure inside one run (invalid numeric state, a fault detected at run time).
class RunError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A broken invariant: a bug in ilgm, not in the user's input.
class InternalError : public std::logic_error {
 public:
  using std::logic_error::logic_error;
};

[[noreturn]] void demand_failed(const char* condition, const char* file, int line,
                                const std::string& message);

}  // namespace ilgm

/// Always-on invariant check (also in Release builds).
#define ILGM_DEMAND(condition, message)                                          \
  do {                                                                           \
    if (!(condition)) ::ilgm::demand_failed(#condition, __FILE__, __LINE__, (message)); \
  } while (0)
