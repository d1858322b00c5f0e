// ilgm/exec/signals.hpp — clean stop on SIGINT/SIGTERM.
//
// The handler only sets a lock-free atomic flag (async-signal-safe). Learners poll it between
// attempts: no new run starts, running runs stop and their temporary files are discarded,
// finished runs are kept. A second signal restores the default action (a second Ctrl-C kills).
#pragma once

#include <atomic>

namespace ilgm::engine {

/// Installs the SIGINT and SIGTERM handlers (idempotent) and returns the stop flag they set.
std::atomic<bool>& install_stop_handlers();
/// The signal that requested the stop (SIGINT, SIGTERM), or 0.
int stop_signal();

}  // namespace ilgm::engine
