#include "ilgm/exec/runner.hpp"

#include <omp.h>

#include <time.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <optional>
#include <thread>
#include <unordered_map>
#include <variant>

#include "ilgm/core/error.hpp"
#include "ilgm/exec/bounded_queue.hpp"
#include "ilgm/exec/progress.hpp"

namespace ilgm::engine {
namespace {

// ---- messages from learners to the writer thread ------------------------------------------------

struct Begin {};
struct End {
  std::chrono::system_clock::time_point start, end;
  double wall_seconds;
};
struct Abort {};
struct Fail {
  std::string reason;
};
/// Rows of the per-attempt table travel in batches: one queue message (a lock, a wake-up of the
/// writer) per attempt would cost more than the attempt itself.
using AttemptBatch = std::vector<learn::AttemptRecord>;
constexpr std::size_t kAttemptBatchRows = 256;  // 256 x 48 bytes: 12 KiB per message
using Payload = std::variant<Begin, learn::BlockStats, learn::TestPoint, learn::WeightSnapshot,
                             AttemptBatch, learn::PostureSample, End, Abort, Fail>;
struct Message {
  std::size_t slot = 0;  ///< index into the runs vector
  Payload payload;
};

/// What a message holds, for the queue's byte bound: itself, and the matrices or rows it owns.
std::size_t message_bytes(const Message& m) {
  std::size_t owned = 0;
  if (const auto* s = std::get_if<learn::WeightSnapshot>(&m.payload)) {
    for (const Eigen::MatrixXd* w : {&s->W_AH, &s->W_AV, &s->W_AR, &s->W_HR, &s->W_VR}) {
      owned += static_cast<std::size_t>(w->size()) * sizeof(double);
    }
  } else if (const auto* rows = std::get_if<AttemptBatch>(&m.payload)) {
    owned = rows->capacity() * sizeof(learn::AttemptRecord);
  } else if (const auto* f = std::get_if<Fail>(&m.payload)) {
    owned = f->reason.capacity();
  }
  return sizeof(Message) + owned;
}

/// The sink a learner writes to: it only enqueues. Attempt rows are batched; flush() sends the
/// last partial batch and must be called before the run's End message. Each table's rows keep
/// their order, which is all the file depends on (tables are independent datasets).
class QueueSink final : public learn::ResultSink {
 public:
  QueueSink(BoundedQueue<Message>& queue, std::size_t slot) : queue_(queue), slot_(slot) {}
  void on_block(const learn::BlockStats& b) override { queue_.push({slot_, b}); }
  void on_test(const learn::TestPoint& t) override { queue_.push({slot_, t}); }
  void on_snapshot(const learn::WeightSnapshot& s) override { queue_.push({slot_, s}); }
  void on_attempt(const learn::AttemptRecord& a) override {
    if (pending_.capacity() == 0) pending_.reserve(kAttemptBatchRows);
    pending_.push_back(a);
    if (pending_.size() == kAttemptBatchRows) flush();
  }
  void on_posture(const learn::PostureSample& p) override { queue_.push({slot_, p}); }
  void flush() {
    if (pending_.empty()) return;
    queue_.push({slot_, std::move(pending_)});
    pending_ = AttemptBatch();
  }

 private:
  BoundedQueue<Message>& queue_;
  std::size_t slot_;
  AttemptBatch pending_;
};


/// How long the writer sleeps before taking what has arrived (unless the queue gets half full):
/// results reach the files at most this late, and the writer wakes ~100 times a second instead
/// of once per record.
constexpr std::chrono::milliseconds kWriterLinger{10};

/// The writer thread's loop: owns every RunOutput. Returns when the queue is closed and drained.
/// A failure of the output itself (e.g. disk full) fails that run, recorded in `outcomes`.
void writer_loop(BoundedQueue<Message>& queue, const RunTable& runs, RunStore& store,
                 std::vector<RunOutcome>& outcomes, std::mutex& outcomes_mutex) {
  std::map<std::size_t, std::unique_ptr<RunOutput>> open;
  auto fail_run = [&](std::size_t slot, const std::string& reason) {
    if (auto it = open.find(slot); it != open.end()) {
      try {
        it->second->abort();
      } catch (...) {
      }
      open.erase(it);
    }
    try {
      store.record_failure(runs[slot], reason);
    } catch (...) {
    }
    std::lock_guard<std::mutex> lock(outcomes_mutex);
    outcomes[slot].status = RunEnd::kFailed;
    if (outcomes[slot].reason.empty()) outcomes[slot].reason = reason;
  };
  auto lost_run = [&](std::size_t slot, const std::string& reason) {
    store.release(runs[slot]);
    std::lock_guard<std::mutex> lock(outcomes_mutex);
    outcomes[slot].status = RunEnd::kHeldElsewhere;
    outcomes[slot].reason = reason;
  };
  auto handle = [&](Message& message) {
    const std::size_t slot = message.slot;
    try {
      std::visit(
          [&](auto& p) {
            using T = std::decay_t<decltype(p)>;
            if constexpr (std::is_same_v<T, Begin>) {
              open[slot] = store.open(runs[slot]);
            } else if constexpr (std::is_same_v<T, End>) {
              auto it = open.find(slot);
              if (it == open.end()) return;  // the output had failed already
              it->second->finish(p.start, p.end, p.wall_seconds);
              open.erase(it);
              store.clear_failure(runs[slot]);
            } else if constexpr (std::is_same_v<T, Abort>) {
              if (auto it = open.find(slot); it != open.end()) {
                it->second->abort();
                open.erase(it);
              }
              store.release(runs[slot]);
            } else if constexpr (std::is_same_v<T, Fail>) {
              fail_run(slot, p.reason);
            } else {
              auto it = open.find(slot);
              if (it == open.end()) return;
              if constexpr (std::is_same_v<T, learn::BlockStats>) it->second->on_block(p);
              if constexpr (std::is_same_v<T, learn::TestPoint>) it->second->on_test(p);
              if constexpr (std::is_same_v<T, learn::WeightSnapshot>) it->second->on_snapshot(p);
              if constexpr (std::is_same_v<T, AttemptBatch>) {
                for (const auto& row : p) it->second->on_attempt(row);
              }
              if constexpr (std::is_same_v<T, learn::PostureSample>) it->second->on_posture(p);
            }
          },
          message.payload);
    } catch (const std::exception& e) {
      fail_run(slot, std::string("writing results failed: ") + e.what());
    }
  };
  std::unordered_map<std::string, std::size_t> slot_of;  // filled at the first publish failure
  auto publish = [&](bool all) {
    const std::vector<PublishFailure> failures = store.publish(all);
    if (failures.empty()) return;
    if (slot_of.empty()) {
      for (std::size_t i = 0; i < runs.size(); ++i) slot_of.emplace(runs.key(i), i);
    }
    for (const auto& f : failures) {
      auto it = slot_of.find(f.key);
      if (it == slot_of.end()) continue;
      if (f.lost_claim) {
        lost_run(it->second, f.reason);
      } else {
        fail_run(it->second, f.reason);
      }
    }
  };
  std::vector<Message> batch;
  batch.reserve(queue.capacity());
  while (queue.pop_batch(batch, kWriterLinger)) {
    for (auto& message : batch) handle(message);
    batch.clear();  // the records' memory (weight snapshots) is freed here, batch by batch
    publish(false);
  }
  publish(true);
  for (auto& [slot, output] : open) {  // only after a broken protocol; never publish these
    try {
      output->abort();
    } catch (...) {
    }
  }
}

}  // namespace



std::int64_t expected_attempts(const Config& c) {
  return c.MAXBABBLE + snapshot_count(c) * c.test_attempts;
}

const char* run_end_name(RunEnd status) {
  switch (status) {
    case RunEnd::kDone: return "done";
    case RunEnd::kSkipped: return "skipped";
    case RunEnd::kFailed: return "failed";
    case RunEnd::kInterrupted: return "interrupted";
    case RunEnd::kNotStarted: return "not started";
    case RunEnd::kHeldElsewhere: return "held by another process";
  }
  return "?";
}

SweepReport run_all(const RunTable& runs, RunStore& store, const LearnerFn& learner,
                    const RunnerOptions& options, std::atomic<bool>& stop) {
  const auto sweep_start = std::chrono::steady_clock::now();
  SweepReport report;
  report.runs.resize(runs.size());
  std::vector<std::size_t> todo;
  std::int64_t attempts_total = 0;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    report.runs[i].key = runs.key(i);
    if (store.is_complete(report.runs[i].key)) {
      report.runs[i].status = RunEnd::kSkipped;
    } else {
      todo.push_back(i);
    }
  }

  // Longest runs first, ties in list order: with dynamic scheduling, a long run that starts
  // last keeps one thread busy while the others are idle (a sweep of SE1b over MAXBABBLE 1500,
  // 3000, 6000 and 12000 runs at a parallel efficiency of 0.92 in list order, 0.99 longest
  // first). Results do not depend on the order.
  std::vector<std::int64_t> cost(runs.size(), 0);
  for (const std::size_t i : todo) {
    const Config config = runs[i].config;
    cost[i] = expected_attempts(config);
    attempts_total += config.MAXBABBLE;
  }
  std::stable_sort(todo.begin(), todo.end(),
                   [&](std::size_t a, std::size_t b) { return cost[a] > cost[b]; });

  BoundedQueue<Message> queue(options.queue_capacity, options.queue_bytes, message_bytes);
  std::mutex outcomes_mutex;
  std::thread writer([&] {
    writer_loop(queue, runs, store, report.runs, outcomes_mutex);
    report.writer_cpu_seconds = thread_cpu_seconds();
  });

  std::unique_ptr<ProgressReporter> progress;
  if (options.progress_out != nullptr && !todo.empty()) {
    progress = std::make_unique<ProgressReporter>(*options.progress_out,
                                                  static_cast<std::int64_t>(todo.size()),
                                                  attempts_total, options.live_progress,
                                                  options.log_interval_s);
  }
  std::atomic<std::int64_t> attempts_made{0};
  const int threads = options.threads > 0 ? options.threads : omp_get_num_procs();
  const auto n_todo = static_cast<std::int64_t>(todo.size());

#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
  for (std::int64_t t = 0; t < n_todo; ++t) {
    const std::size_t slot = todo[static_cast<std::size_t>(t)];
    if (stop.load()) continue;  // no new run starts after a stop request
    const RunSpec run = runs[slot];
    std::int64_t made = 0;
    auto count = [&](std::int64_t n) {
      made += n;
      attempts_made.fetch_add(n, std::memory_order_relaxed);
      if (progress) progress->add_attempts(n);
    };
    // Claimed before it is computed: another process on the same folder may hold it, or have
    // completed it since this sweep was planned.
    ClaimResult claim;
    try {
      claim = store.claim(run);
    } catch (const std::exception& e) {
      queue.push({slot, Fail{std::string("cannot claim the run: ") + e.what()}});
      {
        std::lock_guard<std::mutex> lock(outcomes_mutex);
        report.runs[slot].status = RunEnd::kFailed;
        report.runs[slot].reason = std::string("cannot claim the run: ") + e.what();
      }
      if (progress) progress->run_not_run(true, run.config.MAXBABBLE);
      if (options.fail_fast) stop.store(true);
      continue;
    }
    if (claim.outcome != ClaimOutcome::kClaimed) {
      std::lock_guard<std::mutex> lock(outcomes_mutex);
      report.runs[slot].status =
          claim.outcome == ClaimOutcome::kHeld ? RunEnd::kHeldElsewhere : RunEnd::kSkipped;
      report.runs[slot].reason = claim.detail;
      if (progress) progress->run_not_run(false, run.config.MAXBABBLE);
      continue;
    }
    if (progress) progress->run_started();
    queue.push({slot, Begin{}});
    const auto start_time = std::chrono::system_clock::now();
    const auto start = std::chrono::steady_clock::now();
    const double cpu_start = thread_cpu_seconds();
    RunEnd status = RunEnd::kDone;
    std::string reason;
    try {
      QueueSink sink(queue, slot);
      learner(run, sink, stop, count);
      sink.flush();
      if (stop.load()) status = RunEnd::kInterrupted;
    } catch (const std::exception& e) {
      status = RunEnd::kFailed;
      reason = e.what();
    } catch (...) {
      status = RunEnd::kFailed;
      reason = "unknown exception";
    }
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const double cpu = thread_cpu_seconds() - cpu_start;
    if (status == RunEnd::kDone) {
      queue.push({slot, End{start_time, std::chrono::system_clock::now(), wall}});
    } else if (status == RunEnd::kFailed) {
      queue.push({slot, Fail{reason}});
      if (options.fail_fast) stop.store(true);
    } else {
      queue.push({slot, Abort{}});
    }
    {
      std::lock_guard<std::mutex> lock(outcomes_mutex);
      // The writer may already have failed this run (output error); keep its reason.
      if (report.runs[slot].status != RunEnd::kFailed) {
        report.runs[slot].status = status;
        report.runs[slot].reason = reason;
      }
      report.runs[slot].wall_seconds = wall;
      report.runs[slot].cpu_seconds = cpu;
    }
    if (progress) {
      progress->run_finished(status == RunEnd::kFailed, run.config.MAXBABBLE - made);
    }
  }

  const auto learners_done = std::chrono::steady_clock::now();
  queue.close();
  writer.join();
  report.output_tail_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - learners_done).count();
  if (progress) progress->finish();

  for (const auto& outcome : report.runs) {
    report.learner_cpu_seconds += outcome.cpu_seconds;
    switch (outcome.status) {
      case RunEnd::kDone: ++report.done; break;
      case RunEnd::kSkipped: ++report.skipped; break;
      case RunEnd::kFailed: ++report.failed; break;
      case RunEnd::kInterrupted: ++report.interrupted; break;
      case RunEnd::kNotStarted: ++report.not_started; break;
      case RunEnd::kHeldElsewhere: ++report.held_elsewhere; break;
    }
  }
  report.attempts = attempts_made.load();
  report.wall_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - sweep_start).count();
  return report;
}

}  // namespace ilgm::engine
