// ilgm/exec/bounded_queue.hpp — a bounded multi-producer, single-consumer FIFO.
//
// Learners (producers, one per OpenMP thread) push their results; the one writer thread pops
// them and owns every HDF5 call. The bound keeps memory constant: a learner that outpaces the
// disk waits in push(). The queue is bounded in items and, given a weigh function, in bytes
// too: a weight snapshot of a large network is hundreds of times a block's statistics, so a
// bound in items alone lets the memory held grow with the layer sizes.
//
// The writer takes the items in batches (pop_batch): it sleeps until the queue reaches its
// high-water mark (half of either bound) or a short time has passed, so a learner's push does
// not wake it (a futex call, and a context switch on a core a learner is using) for every
// record.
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
  /// The bytes an item holds (itself and what it owns), for the byte bound.
  using Weigh = std::function<std::size_t(const T&)>;

  /// At most `capacity` items and, with `weigh`, at most `byte_capacity` bytes (0: no byte
  /// bound). An item heavier than the byte bound is taken when the queue is empty.
  explicit BoundedQueue(std::size_t capacity, std::size_t byte_capacity = 0, Weigh weigh = {})
      : capacity_(capacity == 0 ? 1 : capacity),
        byte_capacity_(weigh ? byte_capacity : 0),
        high_water_((capacity_ + 1) / 2),
        byte_high_water_((byte_capacity_ + 1) / 2),
        weigh_(std::move(weigh)) {}

  /// Blocks while the queue is full. Returns false (and drops `item`) if the queue is closed.
  bool push(T item) {
    const std::size_t bytes = weigh_ ? weigh_(item) : 0;
    std::unique_lock<std::mutex> lock(mutex_);
    not_full_.wait(lock, [&] { return closed_ || fits(bytes); });
    if (closed_) return false;
    items_.push_back(std::move(item));
    bytes_ += bytes;
    // The consumer waits for the high-water mark (or its time), not for every item.
    if (at_high_water() && batch_waiting_) {
      batch_waiting_ = false;
      not_empty_.notify_one();
    }
    return true;
  }

  /// Appends every item to `out`, in order, after waiting until the queue reaches its
  /// high-water mark, is closed, or `linger` has passed. Returns false once the queue is closed
  /// and drained (then `out` is unchanged); true otherwise, possibly with nothing appended (the
  /// time passed). Adds the bytes taken to `*bytes_taken` if given. One consumer at a time.
  bool pop_batch(std::vector<T>& out, std::chrono::microseconds linger,
                 std::size_t* bytes_taken = nullptr) {
    std::unique_lock<std::mutex> lock(mutex_);
    if (!closed_ && !at_high_water()) {
      batch_waiting_ = true;
      not_empty_.wait_for(lock, linger, [&] { return closed_ || at_high_water(); });
      batch_waiting_ = false;
    }
    if (items_.empty()) return !closed_;
    for (auto& item : items_) out.push_back(std::move(item));
    if (bytes_taken != nullptr) *bytes_taken += bytes_;
    items_.clear();
    bytes_ = 0;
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
  std::size_t byte_capacity() const { return byte_capacity_; }  ///< 0: no byte bound

  std::size_t size() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return items_.size();
  }

  std::size_t bytes() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return bytes_;
  }

 private:
  // With mutex_ held.
  bool fits(std::size_t bytes) const {
    if (items_.size() >= capacity_) return false;
    return byte_capacity_ == 0 || items_.empty() || bytes_ + bytes <= byte_capacity_;
  }
  bool at_high_water() const {
    return items_.size() >= high_water_ || (byte_capacity_ != 0 && bytes_ >= byte_high_water_);
  }

  const std::size_t capacity_, byte_capacity_;
  const std::size_t high_water_, byte_high_water_;  ///< pop_batch() is woken at either
  const Weigh weigh_;
  mutable std::mutex mutex_;
  std::condition_variable not_full_, not_empty_;
  std::deque<T> items_;
  std::size_t bytes_ = 0;
  bool closed_ = false;
  bool batch_waiting_ = false;
};

}  // namespace ilgm::engine
