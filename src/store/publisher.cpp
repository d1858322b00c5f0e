#include "ilgm/store/publisher.hpp"

#include "ilgm/core/cpu_time.hpp"

#include <utility>

namespace ilgm::engine {

RunPublisher::RunPublisher(std::chrono::milliseconds delay, std::size_t batch)
    : delay_(delay), batch_(batch == 0 ? 1 : batch), thread_([this] { loop(); }) {}

RunPublisher::~RunPublisher() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  thread_.join();
}

void RunPublisher::add(ClosedRunFile file) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const bool first = pending_.empty();
    if (first) first_added_ = std::chrono::steady_clock::now();
    pending_.push_back(std::move(file));
    ++added_;
    // The thread waits for a first file, then for the group to be due or full.
    if (!first && pending_.size() < batch_) return;
  }
  wake_.notify_all();
}

void RunPublisher::drain() {
  std::unique_lock<std::mutex> lock(mutex_);
  drain_to_ = added_;
  wake_.notify_all();
  done_.wait(lock, [&] { return published_ >= drain_to_; });
}

void RunPublisher::publish_at_once() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    delay_ = std::chrono::milliseconds::zero();
  }
  wake_.notify_all();
}

std::vector<PublishFailure> RunPublisher::take_failures() {
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<PublishFailure> out;
  out.swap(failures_);
  return out;
}

double RunPublisher::cpu_seconds() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return cpu_seconds_;
}

std::uint64_t RunPublisher::published() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return published_;
}

void RunPublisher::loop() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    wake_.wait(lock, [&] { return stop_ || !pending_.empty(); });
    if (pending_.empty()) return;  // stopping, nothing left
    // A group is due when its first file has waited `delay_` (which publish_at_once() may
    // shorten while the thread waits), it is full, a drain asks for everything, or the
    // publisher stops.
    wake_.wait_until(lock, first_added_ + delay_, [&] {
      return stop_ || pending_.size() >= batch_ || drain_to_ > published_ ||
             std::chrono::steady_clock::now() >= first_added_ + delay_;
    });
    std::vector<ClosedRunFile> group;
    group.swap(pending_);
    lock.unlock();
    std::vector<PublishFailure> failed;
    try {
      failed = publish_run_files(group);
    } catch (const std::exception& e) {  // not a file system error (those are returned): memory
      for (const auto& f : group) failed.push_back({f.key, std::string("publishing: ") + e.what()});
    }
    lock.lock();
    for (auto& f : failed) failures_.push_back(std::move(f));
    published_ += group.size();
    cpu_seconds_ = thread_cpu_seconds();
    done_.notify_all();
  }
}

}  // namespace ilgm::engine
