// ilgm/exec/progress.hpp — the progress line of a sweep.
//
// On a terminal: one live line, rewritten in place twice a second:
//   [ilgm] runs 3/8 (1 running) | 7,512 attempts/s | ETA 1m 20s | failed 0
// Elsewhere (logs, Slurm output): the same as a plain line every `log_interval` seconds.
// Counters are atomics updated by the learners; a background thread prints.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <ostream>
#include <string>
#include <thread>

namespace ilgm::engine {

class ProgressReporter {
 public:
  /// `runs_total` runs to do with `attempts_total` attempts in all; `live` = rewrite one line.
  ProgressReporter(std::ostream& out, std::int64_t runs_total, std::int64_t attempts_total,
                   bool live, double log_interval_s = 10.0);
  ~ProgressReporter();  ///< stops the thread (call finish() first for the final line)

  void add_attempts(std::int64_t n) { attempts_done_.fetch_add(n, std::memory_order_relaxed); }
  void run_started() { running_.fetch_add(1, std::memory_order_relaxed); }
  /// A run ended; `attempts_not_done` are attempts it was counted for but did not make (failed or
  /// interrupted runs), so the ETA stays right.
  void run_finished(bool failed, std::int64_t attempts_not_done);
  /// A run that ends without being started (its claim failed, or another process holds it):
  /// counted as done (failed if `failed`), its `attempts` taken off the total.
  void run_not_run(bool failed, std::int64_t attempts);
  /// Prints the final line and stops the thread.
  void finish();

  /// The text of the progress line now (no terminal control characters).
  std::string line() const;

  /// "1h 02m", "3m 20s", "45s".
  static std::string format_duration(double seconds);

 private:
  void loop();

  std::ostream& out_;
  const std::int64_t runs_total_;
  std::atomic<std::int64_t> attempts_total_;
  const bool live_;
  const double log_interval_s_;
  const std::chrono::steady_clock::time_point start_;
  std::atomic<std::int64_t> attempts_done_{0};
  std::atomic<std::int64_t> runs_done_{0};
  std::atomic<std::int64_t> running_{0};
  std::atomic<std::int64_t> failed_{0};
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stopping_ = false;
  bool finished_ = false;
  std::thread thread_;
};

}  // namespace ilgm::engine
