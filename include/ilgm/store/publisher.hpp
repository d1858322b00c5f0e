// ilgm/store/publisher.hpp — publishes closed run files in groups, on a thread of its own.
//
// Making a file durable costs the machine one writeback and one disk-cache flush; for runs of
// ~0.1 s, one fsync per file and per directory would be the largest part of what their output
// costs (docs/HDF5.md, "Publication, validity, failures"). The writer thread hands each closed run file to a RunPublisher and goes
// on writing; the publisher waits until the first file of a group has waited `delay` (or the
// group holds `batch` files), then publishes the group with publish_run_files(): one syncfs,
// the renames, one directory fsync. It makes only POSIX calls, no HDF5 ones, so the writer
// stays the only thread that touches libhdf5, and a slow disk delays publication, not the
// learners.
//
// What a group costs in safety: a file that finished less than `delay` ago is still under its
// temporary name, so a SIGKILL or a crash of the machine at that moment loses it like the runs
// still in progress, and a rerun runs it again. SIGINT/SIGTERM and the end of a sweep publish
// everything (drain()). A name is never visible before its content is on disk.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <thread>
#include <vector>

#include "ilgm/store/run_file.hpp"
#include "ilgm/store/run_store.hpp"

namespace ilgm::engine {

inline constexpr std::chrono::milliseconds kPublishDelay{1000};
inline constexpr std::size_t kPublishBatch = 64;

class RunPublisher {
 public:
  explicit RunPublisher(std::chrono::milliseconds delay = kPublishDelay,
                        std::size_t batch = kPublishBatch);
  /// Publishes what is left (drain()) and stops the thread.
  ~RunPublisher();
  RunPublisher(const RunPublisher&) = delete;
  RunPublisher& operator=(const RunPublisher&) = delete;

  /// Takes over a closed run file; it is published within about `delay`.
  void add(ClosedRunFile file);
  /// Publishes every file added so far now, and returns when they are published (or failed).
  void drain();
  /// Sets the delay to zero, also for a group already waiting: from now on a group is what
  /// has arrived by the time the thread gets to it. At the end of a sweep, when no more runs
  /// start, there is nothing left to wait for.
  void publish_at_once();
  /// The files that could not be published since the last call (each deleted; see
  /// publish_run_files).
  std::vector<PublishFailure> take_failures();
  /// Files published (or failed) so far.
  std::uint64_t published() const;
  /// CPU time of the publisher's thread, as of its last group.
  double cpu_seconds() const;

 private:
  void loop();

  std::chrono::milliseconds delay_;  ///< zero after publish_at_once()
  const std::size_t batch_;
  mutable std::mutex mutex_;
  std::condition_variable wake_, done_;
  std::vector<ClosedRunFile> pending_;
  std::chrono::steady_clock::time_point first_added_;  ///< of the oldest file in pending_
  std::vector<PublishFailure> failures_;
  std::uint64_t added_ = 0, published_ = 0;
  double cpu_seconds_ = 0.0;
  std::uint64_t drain_to_ = 0;  ///< publish at once while published_ + in flight < this
  bool stop_ = false;
  std::thread thread_;  // last: starts after every member above is ready
};

}  // namespace ilgm::engine
