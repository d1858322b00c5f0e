// ilgm/engine/bounded_queue.hpp — a bounded multi-producer, single-consumer FIFO.
//
// Learners (producers, one per OpenMP thread) push their results; the one writer thread pops
// them and owns every HDF5 call. The bound keeps memory constant: a learner that outpaces the
// disk waits in push() (after calling the on_full hook).
//
// The writer takes the items in batches (pop_batch): it sleeps until the queue is half full or
// a short time has passed, so a learner's push does not wake it (a futex call, and a context
// switch on a core a learner was using) for every record (bench/README.md, "engine: sweeps",
// session 7).
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <mutex>
#include <vector>

namespace ilgm::engine {

template <class T>
class BoundedQueue {
 public:
  explicit BoundedQueue(std::size_t capacity)
      : capacity_(capacity == 0 ? 1 : capacity), high_water_((capacity_ + 1) / 2) {}

  /// Called, without the queue's lock, by a push() that finds the queue full, before it waits
  /// (the runner gives the writer thread its normal priority back then). Set before any push.
  void on_full(std::function<void()> f) { on_full_ = std::move(f); }

  /// Blocks while the queue is full. Returns false (and drops `item`) if the queue is closed.
  bool push(T item) {
    std::unique_lock<std::mutex> lock(mutex_);
    if (!closed_ && items_.size() >= capacity_ && on_full_) {
      lock.unlock();
      on_full_();
      lock.lock();
    }
    not_full_.wait(lock, [&] { return closed_ || items_.size() < capacity_; });
    if (closed_) return false;
    items_.push_back(std::move(item));
    // The consumer waits for the high-water mark (or its time), not for every item.
    if (batch_waiting_ && items_.size() == high_water_) not_empty_.notify_one();
    return true;
  }

  /// Appends every item to `out`, in order, after waiting until the queue is half full, closed,
  /// or `linger` has passed. Returns false once the queue is closed and drained (then `out` is
  /// unchanged); true otherwise, possibly with nothing appended (the time passed).
  /// One consumer at a time.
  bool pop_batch(std::vector<T>& out, std::chrono::microseconds linger) {
    std::unique_lock<std::mutex> lock(mutex_);
    if (!closed_ && items_.size() < high_water_) {
      batch_waiting_ = true;
      not_empty_.wait_for(lock, linger, [&] { return closed_ || items_.size() >= high_water_; });
      batch_waiting_ = false;
    }
    if (items_.empty()) return !closed_;
    for (auto& item : items_) out.push_back(std::move(item));
    items_.clear();
    not_full_.notify_all();
    return true;
  }

  /// No further pushes succeed; pop_batch() drains what is left, then returns false.
  void close() {
    std::lock_guard<std::mutex> lock(mutex_);
    closed_ = true;
    not_empty_.notify_all();
    not_full_.notify_all();
  }

  std::size_t capacity() const { return capacity_; }

  std::size_t size() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return items_.size();
  }

 private:
  const std::size_t capacity_;
  const std::size_t high_water_;  ///< pop_batch() is woken when the queue holds this many
  mutable std::mutex mutex_;
  std::condition_variable not_full_, not_empty_;
  std::deque<T> items_;
  bool closed_ = false;
  bool batch_waiting_ = false;
  std::function<void()> on_full_;
};

}  // namespace ilgm::engine
