// The runner against a stand-in learner and an in-memory store: determinism across thread
// counts, failure isolation, resume, stop requests, and the bounded queue.
#include "ilgm/exec/runner.hpp"

#include <gtest/gtest.h>

#include <sched.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <string>
#include <thread>

#include "ilgm/core/error.hpp"
#include "ilgm/core/rng.hpp"
#include "ilgm/exec/bounded_queue.hpp"
#include "ilgm/exec/progress.hpp"
#include "ilgm/exec/thread_priority.hpp"
#include "skip_or_fail.hpp"

namespace ilgm::engine {
namespace {

/// Serializes every record a run receives, in order; publishes on finish.
class MemoryStore final : public RunStore {
 public:
  class Output final : public RunOutput {
   public:
    Output(MemoryStore& store, std::string key) : store_(store), key_(std::move(key)) {}
    void on_block(const learn::BlockStats& b) override {
      text_ << "B" << b.block << ':' << b.attempts << ':' << b.successes << ':' << b.mean_reward << ';';
    }
    void on_test(const learn::TestPoint& t) override { text_ << "T" << t.attempt << ':' << t.success_rate << ';'; }
    void on_snapshot(const learn::WeightSnapshot& s) override { text_ << "S" << s.attempt << ':' << s.W_AH.sum() << ';'; }
    void on_attempt(const learn::AttemptRecord& a) override { text_ << "A" << a.attempt << ':' << a.reward << ';'; }
    void on_posture(const learn::PostureSample& p) override { text_ << "P" << p.attempt << ';'; }
    void finish(std::chrono::system_clock::time_point, std::chrono::system_clock::time_point,
                double) override {
      std::lock_guard<std::mutex> lock(store_.mutex);
      store_.complete[key_] = text_.str();
    }
    void abort() override {
      std::lock_guard<std::mutex> lock(store_.mutex);
      store_.aborted.insert(key_);
    }

   private:
    MemoryStore& store_;
    std::string key_;
    std::ostringstream text_;
  };

  bool is_complete(const RunSpec& run) override { return complete.count(run.key) > 0; }
  std::unique_ptr<RunOutput> open(const RunSpec& run) override {
    EXPECT_EQ(std::this_thread::get_id(), writer_id()) << "outputs are opened on one thread only";
    return std::make_unique<Output>(*this, run.key);
  }
  void record_failure(const RunSpec& run, const std::string& reason) override {
    std::lock_guard<std::mutex> lock(mutex);
    failures[run.key] = reason;
  }
  void clear_failure(const RunSpec& run) override {
    std::lock_guard<std::mutex> lock(mutex);
    failures.erase(run.key);
  }
  std::vector<PublishFailure> publish(bool all) override {
    EXPECT_EQ(std::this_thread::get_id(), writer_id()) << "publish() runs on the writer thread";
    std::lock_guard<std::mutex> lock(mutex);
    if (all) ++publish_all_calls;
    return {};
  }
  std::thread::id writer_id() {
    std::lock_guard<std::mutex> lock(mutex);
    if (writer == std::thread::id()) writer = std::this_thread::get_id();
    return writer;
  }

  std::mutex mutex;
  std::thread::id writer;
  std::map<std::string, std::string> complete;
  std::map<std::string, std::string> failures;
  std::set<std::string> aborted;
  int publish_all_calls = 0;
};

/// A stand-in learner: curves drawn from the run's own seed; fails at fail_at_attempt.
void stand_in_learner(const RunSpec& run, learn::ResultSink& sink, const std::atomic<bool>& stop,
                      const std::function<void(std::int64_t)>& progress) {
  Rng rng(run.seed);
  const Config& c = run.config;
  learn::BlockStats block;
  for (std::int64_t attempt = 0; attempt < c.MAXBABBLE; ++attempt) {
    if (stop.load()) return;
    if (attempt == c.fail_at_attempt) throw RunError("fault switch at attempt " + std::to_string(attempt));
    const bool success = rng.bernoulli(0.3);
    block.attempts += 1;
    block.successes += success;
    block.mean_reward += success ? 1.0 : c.negReinforcement;
    if (c.record_attempts) {
      learn::AttemptRecord record;
      record.attempt = attempt;
      record.reward = rng.uniform01();
      sink.on_attempt(record);
    }
    if (block.attempts == c.curve_block || attempt + 1 == c.MAXBABBLE) {
      block.mean_reward /= static_cast<double>(block.attempts);
      sink.on_block(block);
      block = learn::BlockStats{};
      block.block = (attempt + 1) / c.curve_block;
    }
    if ((attempt + 1) % c.snapshot_every == 0) {
      learn::WeightSnapshot s;
      s.attempt = attempt + 1;
      s.W_AH = Eigen::MatrixXd::Constant(3, 2, rng.uniform01());
      sink.on_snapshot(s);
      learn::TestPoint t;
      t.attempt = attempt + 1;
      t.trials = 10;
      t.successes = 3;
      t.success_rate = rng.uniform01();
      t.mean_E = 0.5;
      t.conditions.resize(1);  // a learner always evaluates at least one condition
      t.conditions[0].trials = 10;
      t.conditions[0].successes = 3;
      sink.on_test(t);
    }
    progress(1);
  }
}

std::vector<RunSpec> make_runs(int n, std::int64_t attempts = 400) {
  std::vector<RunSpec> runs;
  for (int i = 0; i < n; ++i) {
    RunSpec r;
    r.key = "run" + std::to_string(i);
    r.config.MAXBABBLE = attempts + 37 * i;  // unequal lengths exercise dynamic scheduling
    r.config.curve_block = 50;
    r.config.snapshot_every = 100;
    r.config.record_attempts = (i % 2 == 0);
    r.replicate = i;
    r.seed = derive_seed({7, static_cast<std::uint64_t>(i)});
    r.config_json = canonical_json(r.config);
    runs.push_back(r);
  }
  return runs;
}

SweepReport run_with(const std::vector<RunSpec>& runs, RunStore& store, int threads,
                     bool fail_fast = false, const LearnerFn& learner = stand_in_learner) {
  std::atomic<bool> stop{false};
  RunnerOptions options;
  options.threads = threads;
  options.fail_fast = fail_fast;
  options.queue_capacity = 8;  // small, so learners really wait on the writer
  return run_all(runs, store, learner, options, stop);
}

TEST(EngineRunner, ResultsAreIdenticalWithOneAndTwoThreads) {
  const auto runs = make_runs(9);
  MemoryStore one, two;
  const auto r1 = run_with(runs, one, 1);
  const auto r2 = run_with(runs, two, 2);
  EXPECT_EQ(r1.done, 9);
  EXPECT_EQ(r2.done, 9);
  ASSERT_EQ(one.complete.size(), 9u);
  EXPECT_EQ(one.complete, two.complete);
  EXPECT_EQ(r1.attempts, r2.attempts);
  // and the runs really differ from each other (seeds are per run)
  EXPECT_NE(one.complete["run0"], one.complete["run2"]);
  // the writer asked the store to publish everything once, at the end
  EXPECT_EQ(one.publish_all_calls, 1);
  EXPECT_EQ(two.publish_all_calls, 1);
}

TEST(EngineRunner, AFailingRunIsIsolatedAndRecordedWithItsReason) {
  auto runs = make_runs(5);
  runs[2].config.fail_at_attempt = 123;
  MemoryStore store;
  const auto report = run_with(runs, store, 2);
  EXPECT_EQ(report.failed, 1);
  EXPECT_EQ(report.done, 4);
  EXPECT_EQ(report.runs[2].status, RunEnd::kFailed);
  EXPECT_NE(report.runs[2].reason.find("fault switch at attempt 123"), std::string::npos);
  EXPECT_EQ(store.complete.count("run2"), 0u);
  EXPECT_EQ(store.aborted.count("run2"), 1u);
  ASSERT_EQ(store.failures.count("run2"), 1u);
  EXPECT_NE(store.failures["run2"].find("fault switch"), std::string::npos);
}

TEST(EngineRunner, FailFastStartsNoFurtherRuns) {
  auto runs = make_runs(6);
  runs[5].config.fail_at_attempt = 0;  // the longest run: it starts first
  MemoryStore store;
  const auto report = run_with(runs, store, 1, /*fail_fast=*/true);
  EXPECT_EQ(report.failed, 1);
  EXPECT_EQ(report.not_started, 5);
  EXPECT_TRUE(store.complete.empty());
}

TEST(EngineRunner, ExpectedAttemptsCountBabblingAndEveryTest) {
  Config c;
  c.MAXBABBLE = 1000;
  c.snapshot_every = 300;  // tests at 0, 300, 600, 900 and the end
  c.test_attempts = 10;
  EXPECT_EQ(expected_attempts(c), 1000 + 5 * 10);
  c.snapshot_every = 250;  // 0, 250, 500, 750, 1000 (the end is a multiple)
  EXPECT_EQ(expected_attempts(c), 1000 + 5 * 10);
}

TEST(EngineRunner, LongestRunsStartFirstTiesInListOrder) {
  auto runs = make_runs(5);
  const std::int64_t lengths[] = {300, 900, 300, 600, 900};
  for (std::size_t i = 0; i < runs.size(); ++i) runs[i].config.MAXBABBLE = lengths[i];
  std::vector<std::string> started;
  std::mutex mutex;
  const LearnerFn recording = [&](const RunSpec& run, learn::ResultSink& sink,
                                  const std::atomic<bool>& stop,
                                  const std::function<void(std::int64_t)>& progress) {
    {
      std::lock_guard<std::mutex> lock(mutex);
      started.push_back(run.key);
    }
    stand_in_learner(run, sink, stop, progress);
  };
  MemoryStore store;
  std::atomic<bool> stop{false};
  RunnerOptions options;
  options.threads = 1;
  const auto report = run_all(runs, store, recording, options, stop);
  EXPECT_EQ(report.done, 5);
  EXPECT_EQ(started, (std::vector<std::string>{"run1", "run4", "run3", "run0", "run2"}));
  // The report keeps the list order whatever the order the runs ran in.
  ASSERT_EQ(report.runs.size(), 5u);
  for (std::size_t i = 0; i < runs.size(); ++i) EXPECT_EQ(report.runs[i].key, runs[i].key);
}

TEST(EngineRunner, CompleteRunsAreSkippedAndARerunDoesNothing) {
  const auto runs = make_runs(4);
  MemoryStore store;
  run_with(runs, store, 2);
  const auto before = store.complete;
  const auto again = run_with(runs, store, 2);
  EXPECT_EQ(again.skipped, 4);
  EXPECT_EQ(again.done, 0);
  EXPECT_EQ(again.attempts, 0);
  EXPECT_EQ(store.complete, before);
}

/// Burns `seconds` of the calling thread's CPU time (by its own CPU clock, so the amount does
/// not depend on how loaded the machine is).
void burn_cpu(double seconds) {
  const double end = thread_cpu_seconds() + seconds;
  volatile double sink = 0;
  while (thread_cpu_seconds() < end) sink = sink + 1.0;
}

/// A store whose every finished run costs the writer 20 ms of CPU.
class CostlyStore final : public RunStore {
 public:
  class Output final : public NullOutput {  // keeps nothing but what it overrides
   public:
    void finish(std::chrono::system_clock::time_point, std::chrono::system_clock::time_point,
                double) override {
      burn_cpu(0.020);
    }
  };
  bool is_complete(const RunSpec&) override { return false; }
  std::unique_ptr<RunOutput> open(const RunSpec&) override { return std::make_unique<Output>(); }
  void record_failure(const RunSpec&, const std::string&) override {}
  void clear_failure(const RunSpec&) override {}
  double thread_cpu_seconds() const override { return 0.5; }  // as if it had a publisher
};

TEST(EngineRunner, ReportsTheCpuTimeOfTheLearnersAndOfTheWriter) {
  const auto runs = make_runs(4, 50);
  const LearnerFn learner = [](const RunSpec& run, learn::ResultSink& sink,
                               const std::atomic<bool>& stop,
                               const std::function<void(std::int64_t)>& progress) {
    burn_cpu(0.010);
    stand_in_learner(run, sink, stop, progress);
  };
  for (const int threads : {1, 2}) {
    SCOPED_TRACE(threads);
    CostlyStore store;
    std::atomic<bool> stop{false};
    RunnerOptions options;
    options.threads = threads;
    const SweepReport report = run_all(runs, store, learner, options, stop);
    ASSERT_EQ(report.done, 4);
    double sum = 0;
    for (const auto& outcome : report.runs) {
      EXPECT_GE(outcome.cpu_seconds, 0.010) << outcome.key;
      sum += outcome.cpu_seconds;
    }
    EXPECT_DOUBLE_EQ(report.learner_cpu_seconds, sum);
    EXPECT_GE(report.writer_cpu_seconds, 4 * 0.020 + 0.5);  // the writer's and the store's
  }
  // With a store that does nothing, the writer only receives the records: its time is its own
  // thread's (not the process's, which holds the learners' 4 x 50 ms), and the learners' time
  // is theirs (not the writer's).
  const LearnerFn busy = [](const RunSpec& run, learn::ResultSink& sink,
                            const std::atomic<bool>& stop,
                            const std::function<void(std::int64_t)>& progress) {
    burn_cpu(0.050);
    stand_in_learner(run, sink, stop, progress);
  };
  MemoryStore cheap;
  const SweepReport report = run_with(runs, cheap, 2, false, busy);
  ASSERT_EQ(report.done, 4);
  EXPECT_GT(report.writer_cpu_seconds, 0.0);
  EXPECT_LT(report.writer_cpu_seconds, 0.100);
  EXPECT_GE(report.learner_cpu_seconds, 4 * 0.050);
  EXPECT_LT(report.learner_cpu_seconds, 4 * 0.050 + 0.5);
}

TEST(EngineRunner, ASuccessfulRerunClearsAnEarlierFailure) {
  auto runs = make_runs(2);
  runs[1].config.fail_at_attempt = 10;
  MemoryStore store;
  run_with(runs, store, 1);
  EXPECT_EQ(store.failures.count("run1"), 1u);
  runs[1].config.fail_at_attempt = -1;
  const auto report = run_with(runs, store, 1);
  EXPECT_EQ(report.done, 1);
  EXPECT_EQ(report.skipped, 1);
  EXPECT_EQ(store.failures.count("run1"), 0u);
}

TEST(EngineRunner, AStopRequestStartsNoNewRunAndDiscardsRunningOnes) {
  const auto runs = make_runs(6, 2000);
  MemoryStore store;
  std::atomic<bool> stop{false};
  RunnerOptions options;
  options.threads = 2;
  // Two learners start; the first waits until the second is running and has reported, then
  // requests the stop; the second runs until it sees the stop. Bounded waits keep a broken
  // runner from hanging the test.
  std::atomic<int> started{0};
  std::atomic<bool> second_reported{false};
  auto learner = [&](const RunSpec& run, learn::ResultSink& sink, const std::atomic<bool>& s,
                     const std::function<void(std::int64_t)>& progress) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    if (started.fetch_add(1) == 0) {
      while (!second_reported.load() && std::chrono::steady_clock::now() < deadline) {
        std::this_thread::yield();
      }
      stop.store(true);
      return;
    }
    learn::BlockStats block;
    block.attempts = 1;
    sink.on_block(block);
    progress(1);
    second_reported.store(true);
    while (!s.load() && std::chrono::steady_clock::now() < deadline) std::this_thread::yield();
    (void)run;
  };
  const auto report = run_all(runs, store, learner, options, stop);
  EXPECT_EQ(report.interrupted, 2);
  EXPECT_EQ(report.not_started, 4);
  EXPECT_EQ(report.done, 0);
  EXPECT_TRUE(store.complete.empty()) << "nothing half-done may be published";
  EXPECT_EQ(store.aborted.size(), 2u) << "both running runs are discarded";
}

TEST(BoundedQueue, BatchesKeepEachProducersOrderAndDeliverEverything) {
  BoundedQueue<std::pair<int, int>> queue(8);
  const int producers = 3, items = 2000;
  std::vector<std::thread> threads;
  for (int p = 0; p < producers; ++p) {
    threads.emplace_back([&queue, p] {
      for (int i = 0; i < items; ++i) queue.push({p, i});
    });
  }
  std::vector<int> next(producers, 0);
  int received = 0;
  std::size_t largest = 0;
  std::thread consumer([&] {
    std::vector<std::pair<int, int>> batch;
    while (queue.pop_batch(batch, std::chrono::milliseconds(1))) {
      largest = std::max(largest, batch.size());
      for (const auto& [producer, i] : batch) {
        EXPECT_EQ(i, next[producer]);
        next[producer] = i + 1;
        ++received;
      }
      batch.clear();
    }
  });
  for (auto& t : threads) t.join();
  queue.close();
  consumer.join();
  EXPECT_EQ(received, producers * items);
  EXPECT_LE(largest, 8u) << "a batch never holds more than the queue's capacity";
  std::vector<std::pair<int, int>> after;
  EXPECT_FALSE(queue.pop_batch(after, std::chrono::milliseconds(1)));
  EXPECT_TRUE(after.empty());
  EXPECT_FALSE(queue.push({0, 0})) << "a closed queue accepts nothing";
}

/// A batch consumer sleeping with an hour's linger is woken by a half-full queue (else the
/// producers, blocked on the full queue, and this test would hang) and by close().
TEST(BoundedQueue, AHalfFullQueueOrACloseWakesTheBatchConsumer) {
  BoundedQueue<int> queue(4);
  std::vector<int> got;
  std::thread consumer([&] {
    std::vector<int> batch;
    while (queue.pop_batch(batch, std::chrono::hours(1))) {
      got.insert(got.end(), batch.begin(), batch.end());
      batch.clear();
    }
  });
  for (int i = 0; i < 100; ++i) ASSERT_TRUE(queue.push(i));
  queue.push(100);  // fewer than half full: delivered by close() below
  queue.close();
  consumer.join();
  std::vector<int> expected(101);
  for (int i = 0; i <= 100; ++i) expected[i] = i;
  EXPECT_EQ(got, expected);
}

TEST(BoundedQueue, EveryPushAtTheHighWaterMarkCallsTheHookAndOneFindingItFullBeforeItWaits) {
  BoundedQueue<int> queue(4);  // high-water mark: 2
  std::atomic<int> calls{0};
  queue.on_high_water([&] { ++calls; });
  ASSERT_TRUE(queue.push(1));
  EXPECT_EQ(calls.load(), 0);  // below the mark
  ASSERT_TRUE(queue.push(2));
  EXPECT_EQ(calls.load(), 1);  // at it
  ASSERT_TRUE(queue.push(3));
  ASSERT_TRUE(queue.push(4));
  EXPECT_EQ(calls.load(), 3);                                 // above it, up to full
  std::thread producer([&] { EXPECT_TRUE(queue.push(5)); });  // full: calls, then waits
  while (calls.load() < 4) std::this_thread::yield();
  EXPECT_EQ(queue.size(), 4u);
  std::vector<int> batch;
  ASSERT_TRUE(queue.pop_batch(batch, std::chrono::hours(1)));  // makes room
  producer.join();
  EXPECT_EQ(calls.load(), 4) << "5 alone is below the mark";
  ASSERT_TRUE(queue.pop_batch(batch, std::chrono::milliseconds(1)));
  EXPECT_EQ(batch, (std::vector<int>{1, 2, 3, 4, 5}));
}

/// Bounded in bytes as well as in items: a push that would pass the byte bound waits, half
/// the bytes wake the consumer (an hour's linger would hang this test otherwise), and an item
/// heavier than the whole bound still goes through an empty queue.
TEST(BoundedQueue, TheByteBoundHoldsPushesBackAndHalfOfItWakesTheConsumer) {
  BoundedQueue<std::string> queue(100, 10, [](const std::string& s) { return s.size(); });
  EXPECT_EQ(queue.byte_capacity(), 10u);
  std::atomic<int> calls{0};
  queue.on_high_water([&] { ++calls; });
  ASSERT_TRUE(queue.push("aaaa"));
  EXPECT_EQ(calls.load(), 0);
  ASSERT_TRUE(queue.push("bbbbbb"));  // 10 bytes: full, though 2 items of 100
  EXPECT_EQ(calls.load(), 1);
  std::thread producer([&] { EXPECT_TRUE(queue.push("c")); });  // 11 > 10: calls, then waits
  while (calls.load() < 2) std::this_thread::yield();
  EXPECT_EQ(queue.size(), 2u);
  EXPECT_EQ(queue.bytes(), 10u);
  std::vector<std::string> batch;
  std::size_t taken = 0;
  ASSERT_TRUE(queue.pop_batch(batch, std::chrono::hours(1), &taken));
  producer.join();
  EXPECT_EQ(batch, (std::vector<std::string>{"aaaa", "bbbbbb"}));
  EXPECT_EQ(taken, 10u);
  EXPECT_EQ(queue.bytes(), 1u);
  batch.clear();
  ASSERT_TRUE(queue.pop_batch(batch, std::chrono::milliseconds(1)));
  EXPECT_EQ(batch, (std::vector<std::string>{"c"}));
  ASSERT_TRUE(queue.push(std::string(20, 'd')));  // heavier than the bound, into an empty queue
  EXPECT_EQ(queue.bytes(), 20u);
  batch.clear();
  ASSERT_TRUE(queue.pop_batch(batch, std::chrono::hours(1)));  // at the mark: no wait
  EXPECT_EQ(batch.size(), 1u);
}

/// Without a weigh function there is no byte bound, whatever the byte capacity.
TEST(BoundedQueue, WithoutAWeighFunctionOnlyTheItemBoundHolds) {
  BoundedQueue<std::string> queue(3, 1);
  EXPECT_EQ(queue.byte_capacity(), 0u);
  ASSERT_TRUE(queue.push(std::string(100, 'a')));
  ASSERT_TRUE(queue.push(std::string(100, 'b')));
  ASSERT_TRUE(queue.push(std::string(100, 'c')));
  EXPECT_EQ(queue.size(), 3u);
  EXPECT_EQ(queue.bytes(), 0u);
}

/// Whether this system lets a thread take SCHED_IDLE and give it back (it needs no privilege
/// on Linux; a sandbox may refuse it, and the writer then keeps its priority).
bool idle_policy_allowed() {
  bool allowed = false;
  std::thread t([&] {
    ThreadPriority p;
    p.attach();
    allowed = p.lower() && p.raise();
  });
  t.join();
  return allowed;
}

TEST(ThreadPriority, SwitchesItsThreadBetweenIdleAndNormalFromAnyThread) {
  if (!idle_policy_allowed()) ILGM_SKIP_OR_FAIL("SCHED_IDLE is refused on this system");
  ThreadPriority priority;
  EXPECT_FALSE(priority.lower());  // no thread yet
  std::atomic<pid_t> tid{0};
  std::atomic<bool> done{false};
  std::thread t([&] {
    priority.attach();
    tid = current_thread_id();
    while (!done.load()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  });
  while (tid.load() == 0) std::this_thread::yield();
  EXPECT_EQ(scheduling_policy(tid), SCHED_OTHER);
  EXPECT_TRUE(priority.lower());
  EXPECT_TRUE(priority.lowered());
  EXPECT_EQ(scheduling_policy(tid), SCHED_IDLE);
  EXPECT_TRUE(priority.raise());
  EXPECT_FALSE(priority.lowered());
  EXPECT_EQ(scheduling_policy(tid), SCHED_OTHER);
  EXPECT_TRUE(priority.lower());
  EXPECT_TRUE(priority.keep_raised());  // the end of a sweep: normal for good
  EXPECT_EQ(scheduling_policy(tid), SCHED_OTHER);
  EXPECT_FALSE(priority.lower());
  EXPECT_EQ(scheduling_policy(tid), SCHED_OTHER);
  EXPECT_EQ(scheduling_policy(current_thread_id()), SCHED_OTHER);  // this thread untouched
  done = true;
  t.join();
}

/// A store that takes the per-attempt table as chunks (which only the learners' QueueSink
/// makes: the writer has no encoder): it counts what each run's output gets.
class ChunkStore final : public RunStore {
 public:
  struct Seen {
    std::int64_t rows_in_chunks = 0;
    int chunks = 0;
    int rows = 0;  // on_attempt calls
    std::vector<std::int64_t> first_attempts;
  };
  class Output final : public NullOutput {  // keeps nothing but what it overrides
   public:
    Output(ChunkStore& store, std::string key) : store_(store), key_(std::move(key)) {}
    void on_attempt(const learn::AttemptRecord&) override { ++seen().rows; }
    void on_attempt_chunk(const AttemptChunk& chunk) override {
      Seen& s = seen();
      s.rows_in_chunks += chunk.rows;
      ++s.chunks;
      std::int64_t first = 0;  // the attempt column's first value
      std::memcpy(&first, chunk.columns.at(0).bytes.data(), sizeof first);
      if (chunk.compression == 0) s.first_attempts.push_back(first);
    }

   private:
    Seen& seen() {
      std::lock_guard<std::mutex> lock(store_.mutex_);
      return store_.seen[key_];
    }
    ChunkStore& store_;
    std::string key_;
  };
  explicit ChunkStore(int level) : level_(level) {}
  bool is_complete(const RunSpec&) override { return false; }
  std::unique_ptr<RunOutput> open(const RunSpec& run) override {
    return std::make_unique<Output>(*this, run.key);
  }
  void record_failure(const RunSpec&, const std::string&) override {}
  void clear_failure(const RunSpec&) override {}
  std::optional<int> attempt_chunk_compression() const override { return level_; }

  std::map<std::string, Seen> seen;

 private:
  int level_;
  std::mutex mutex_;
};

TEST(EngineRunner, AStoreThatTakesChunksGetsEveryRunsTableAsWholeChunksInOrder) {
  auto runs = make_runs(4, 5000);  // runs 0 and 2 record attempts: 5000 and 5074 rows
  for (const int level : {0, 1}) {
    SCOPED_TRACE(level);
    ChunkStore store(level);
    std::atomic<bool> stop{false};
    RunnerOptions options;
    options.threads = 2;
    ASSERT_EQ(run_all(runs, store, stand_in_learner, options, stop).done, 4);
    for (const auto& run : runs) {
      SCOPED_TRACE(run.key);
      const ChunkStore::Seen& s = store.seen[run.key];
      EXPECT_EQ(s.rows, 0) << "no rows when the store takes chunks";
      if (!run.config.record_attempts) {
        EXPECT_EQ(s.chunks, 0);
        continue;
      }
      const std::int64_t per_chunk = attempt_chunk_rows(run.config);
      EXPECT_EQ(s.rows_in_chunks, run.config.MAXBABBLE);
      EXPECT_EQ(s.chunks, (run.config.MAXBABBLE + per_chunk - 1) / per_chunk);
      if (level == 0) {  // unfiltered: the first rows of each chunk can be read
        std::vector<std::int64_t> expected;
        for (std::int64_t a = 0; a < run.config.MAXBABBLE; a += per_chunk) expected.push_back(a);
        EXPECT_EQ(s.first_attempts, expected);
      }
    }
  }
}

/// Records when the runner says that the last runs have started, and which outputs it then
/// asks to start their writeback.
class WritebackStore final : public RunStore {
 public:
  class Output final : public NullOutput {  // keeps nothing but what it overrides
   public:
    Output(WritebackStore& store, std::string key) : store_(store), key_(std::move(key)) {}
    void on_block(const learn::BlockStats&) override {
      std::lock_guard<std::mutex> lock(store_.mutex);
      ++store_.blocks[key_];
      store_.changed.notify_all();
    }
    void start_writeback() override {
      std::lock_guard<std::mutex> lock(store_.mutex);
      ++store_.writebacks[key_];
      if (store_.last_runs_calls == 0) store_.writeback_too_early = true;
      store_.changed.notify_all();
    }

   private:
    WritebackStore& store_;
    std::string key_;
  };
  bool is_complete(const RunSpec&) override { return false; }
  std::unique_ptr<RunOutput> open(const RunSpec& run) override {
    return std::make_unique<Output>(*this, run.key);
  }
  void record_failure(const RunSpec&, const std::string&) override {}
  void clear_failure(const RunSpec&) override {}
  void last_runs_started() override {
    std::lock_guard<std::mutex> lock(mutex);
    ++last_runs_calls;
    runs_begun_then = runs_begun.load();
    changed.notify_all();
  }

  std::mutex mutex;
  std::condition_variable changed;
  int last_runs_calls = 0;
  bool writeback_too_early = false;  // a writeback before last_runs_started()
  std::map<std::string, int> writebacks;
  std::map<std::string, int> blocks;  // blocks the writer has handed to each output
  std::atomic<int> runs_begun{0};  // learners called so far
  int runs_begun_then = -1;        // ... when last_runs_started() came
};

TEST(EngineRunner, OnceTheLastRunHasStartedTheStoreIsToldAndOpenOutputsAreWrittenBack) {
  // One thread, so the runs begin one after another and the test knows which one is last.
  const auto runs = make_runs(5, 300);
  const int n = static_cast<int>(runs.size());
  WritebackStore store;
  std::atomic<bool> handshake_done{false};
  std::atomic<bool> told_before_last_run{false};
  std::atomic<bool> last_run_saw_writeback{false};
  const LearnerFn learner = [&](const RunSpec& run, learn::ResultSink& sink,
                                const std::atomic<bool>& s,
                                const std::function<void(std::int64_t)>& progress) {
    const int begun = ++store.runs_begun;
    if (begun == n - 1) {
      // The last run but one: wait until the writer has handled two batches of this run (a
      // block each). It looks at the last-run flag after every batch, so if the flag had
      // been raised for this run, the store would have been told by now.
      bool handled = true;
      for (int i = 1; i <= 2 && handled; ++i) {
        sink.on_block(learn::BlockStats{});
        std::unique_lock<std::mutex> lock(store.mutex);
        handled = store.changed.wait_for(lock, std::chrono::seconds(20),
                                         [&] { return store.blocks[run.key] >= i; });
        if (handled && i == 2) told_before_last_run = store.last_runs_calls > 0;
      }
      handshake_done = handled;
    }
    if (begun == n) {
      // The last run: its output is open, so the writer must ask for its writeback.
      std::unique_lock<std::mutex> lock(store.mutex);
      last_run_saw_writeback = store.changed.wait_for(
          lock, std::chrono::seconds(20), [&] { return store.writebacks[run.key] > 0; });
    }
    stand_in_learner(run, sink, s, progress);
  };
  ASSERT_EQ(run_with(runs, store, 1, /*fail_fast=*/false, learner).done, n);
  ASSERT_TRUE(handshake_done);
  EXPECT_FALSE(told_before_last_run);
  EXPECT_TRUE(last_run_saw_writeback);
  EXPECT_EQ(store.last_runs_calls, 1);
  EXPECT_FALSE(store.writeback_too_early);
  EXPECT_GE(store.runs_begun_then, n - 1);  // every run before the last had begun
}

/// A store whose final publish takes `publish_ms`: the wait at a sweep's end.
class SlowPublishStore final : public RunStore {
 public:
  explicit SlowPublishStore(int publish_ms) : publish_ms_(publish_ms) {}
  bool is_complete(const RunSpec&) override { return false; }
  std::unique_ptr<RunOutput> open(const RunSpec&) override {
    return std::make_unique<NullOutput>();
  }
  void record_failure(const RunSpec&, const std::string&) override {}
  void clear_failure(const RunSpec&) override {}
  std::vector<PublishFailure> publish(bool all) override {
    if (all) std::this_thread::sleep_for(std::chrono::milliseconds(publish_ms_));
    return {};
  }

 private:
  int publish_ms_;
};

TEST(EngineRunner, TheReportSaysHowLongTheOutputTookAfterTheLastLearner) {
  const auto runs = make_runs(3, 200);
  for (const int publish_ms : {0, 80}) {
    SCOPED_TRACE(publish_ms);
    SlowPublishStore store(publish_ms);
    const SweepReport report = run_with(runs, store, 2);
    ASSERT_EQ(report.done, 3);
    EXPECT_GE(report.output_tail_seconds, publish_ms / 1000.0);
    EXPECT_LE(report.output_tail_seconds, report.wall_seconds);
  }
}

/// Records the writer thread's scheduling policy whenever the runner calls it.
class PolicyStore final : public RunStore {
 public:
  class Output final : public NullOutput {  // keeps nothing but what it overrides
   public:
    Output(PolicyStore& store, int delay_ms) : store_(store), delay_ms_(delay_ms) {}
    void on_block(const learn::BlockStats&) override {
      if (store_.learners_running.load() > 0) store_.note(store_.during);
      ++store_.blocks;
      std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms_));
    }

   private:
    PolicyStore& store_;
    int delay_ms_;
  };
  explicit PolicyStore(int delay_ms) : delay_ms_(delay_ms) {}
  bool is_complete(const RunSpec&) override { return false; }
  std::unique_ptr<RunOutput> open(const RunSpec& run) override {
    note(at_open);
    std::lock_guard<std::mutex> lock(mutex_);
    opened_.insert(run.key);
    return std::make_unique<Output>(*this, delay_ms_);
  }
  bool opened(const std::string& key) {
    std::lock_guard<std::mutex> lock(mutex_);
    return opened_.count(key) > 0;
  }
  void record_failure(const RunSpec&, const std::string&) override {}
  void clear_failure(const RunSpec&) override {}
  std::vector<PublishFailure> publish(bool all) override {
    if (all) note(at_end);
    return {};
  }
  void note(std::set<int>& where) { where.insert(scheduling_policy(current_thread_id())); }

  std::set<int> at_open, at_end;  // the writer thread's alone
  std::set<int> during;           // at a block while a learner was still running
  std::atomic<int> learners_running{0};
  std::atomic<int> blocks{0};  // on_block calls

 private:
  int delay_ms_;
  std::mutex mutex_;
  std::set<std::string> opened_;
};

TEST(EngineRunner, TheWriterIsIdlePriorityUntilTheQueueToItIsHalfFullAndAtTheEnd) {
  if (!idle_policy_allowed()) ILGM_SKIP_OR_FAIL("SCHED_IDLE is refused on this system");
  const auto runs = make_runs(4, 200);
  std::atomic<bool> stop{false};
  {
    // a queue that never fills: the writer works under SCHED_IDLE while learners run, and its
    // last work (the final publication, after the learners are done) under the normal policy.
    // Each learner waits (sleeping: the cores are free) until the writer has opened its run.
    PolicyStore store(0);
    const LearnerFn learner = [&store](const RunSpec& run, learn::ResultSink& sink,
                                       const std::atomic<bool>& stop_flag,
                                       const std::function<void(std::int64_t)>& progress) {
      const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(30);
      while (!store.opened(run.key) && std::chrono::steady_clock::now() < give_up) {
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
      stand_in_learner(run, sink, stop_flag, progress);
    };
    RunnerOptions options;
    options.threads = 2;
    options.queue_capacity = 100000;
    ASSERT_EQ(run_all(runs, store, learner, options, stop).done, 4);
    EXPECT_EQ(store.at_open, (std::set<int>{SCHED_IDLE}));
    EXPECT_EQ(store.at_end, (std::set<int>{SCHED_OTHER}));
  }
  {
    // a writer slower than the learners, behind a queue of one message: every push leaves it
    // at its high-water mark and gives the writer the normal policy while the runs go on
    PolicyStore store(5);
    const LearnerFn learner = [&store](const RunSpec& run, learn::ResultSink& sink,
                                       const std::atomic<bool>& stop_flag,
                                       const std::function<void(std::int64_t)>& progress) {
      ++store.learners_running;
      stand_in_learner(run, sink, stop_flag, progress);
      --store.learners_running;
    };
    RunnerOptions options;
    options.threads = 2;
    options.queue_capacity = 1;
    ASSERT_EQ(run_all(runs, store, learner, options, stop).done, 4);
    EXPECT_EQ(store.during.count(SCHED_OTHER), 1u);
    EXPECT_EQ(store.at_end, (std::set<int>{SCHED_OTHER}));
  }
  // The queue's bytes count a snapshot's matrices: one snapshot of 800 KB passes half of a
  // 1 MiB byte bound, far from the item bound, and the block after it is written under the
  // normal policy; with no byte bound the same block is written under SCHED_IDLE.
  for (const std::size_t queue_bytes : {std::size_t{1} << 20, std::size_t{0}}) {
    SCOPED_TRACE(queue_bytes);
    PolicyStore store(0);
    const LearnerFn learner = [&store](const RunSpec& run, learn::ResultSink& sink,
                                       const std::atomic<bool>&,
                                       const std::function<void(std::int64_t)>&) {
      const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(30);
      while (!store.opened(run.key) && std::chrono::steady_clock::now() < give_up) {
        std::this_thread::sleep_for(std::chrono::milliseconds(1));  // the writer has lowered itself
      }
      ++store.learners_running;
      learn::WeightSnapshot snapshot;
      snapshot.attempt = 1;
      snapshot.W_AH = Eigen::MatrixXd::Zero(1000, 100);
      sink.on_snapshot(snapshot);
      sink.on_block(learn::BlockStats{});
      while (store.blocks.load() == 0 && std::chrono::steady_clock::now() < give_up) {
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
      --store.learners_running;
    };
    RunnerOptions options;
    options.threads = 1;
    options.queue_capacity = 100000;
    options.queue_bytes = queue_bytes;
    ASSERT_EQ(run_all(make_runs(1, 200), store, learner, options, stop).done, 1);
    EXPECT_EQ(store.during, (std::set<int>{queue_bytes != 0 ? SCHED_OTHER : SCHED_IDLE}));
  }
  {
    // switched off: the learners' policy throughout
    PolicyStore store(0);
    RunnerOptions options;
    options.threads = 2;
    options.idle_priority_writer = false;
    ASSERT_EQ(run_all(runs, store, stand_in_learner, options, stop).done, 4);
    EXPECT_EQ(store.at_open, (std::set<int>{SCHED_OTHER}));
    EXPECT_EQ(store.at_end, (std::set<int>{SCHED_OTHER}));
  }
}

TEST(Progress, LineShowsRunsRateEtaAndFailures) {
  std::ostringstream out;
  ProgressReporter progress(out, 4, 1000, /*live=*/false, 3600);
  progress.run_started();
  progress.add_attempts(250);
  progress.run_finished(true, 0);
  const std::string line = progress.line();
  EXPECT_NE(line.find("runs 1/4"), std::string::npos) << line;
  EXPECT_NE(line.find("attempts/s"), std::string::npos) << line;
  EXPECT_NE(line.find("ETA"), std::string::npos) << line;
  EXPECT_NE(line.find("failed 1"), std::string::npos) << line;
  progress.finish();
  EXPECT_NE(out.str().find("runs 1/4"), std::string::npos);
  EXPECT_EQ(ProgressReporter::format_duration(3725), "1h 02m");
  EXPECT_EQ(ProgressReporter::format_duration(200), "3m 20s");
  EXPECT_EQ(ProgressReporter::format_duration(45), "45s");
}

}  // namespace
}  // namespace ilgm::engine

// ---- the runner with the real HDF5 store ---------------------------------------------------------
#include <hdf5.h>

#include <filesystem>
#include <fstream>

#include "ilgm/store/hdf5_store.hpp"
#include "ilgm/store/run_file.hpp"
#include "temp_dir.hpp"

namespace ilgm::engine {
namespace {

std::map<std::string, std::map<std::string, std::string>> hashes_of(const std::string& dir,
                                                                     const std::vector<RunSpec>& runs) {
  std::map<std::string, std::map<std::string, std::string>> all;
  for (const auto& run : runs) all[run.key] = dataset_hashes(run_file_path(dir, run.key));
  return all;
}

TEST(EngineRunnerHdf5, RunFilesAreBitIdenticalWithOneAndTwoThreadsAndResumeSkipsThem) {
  ilgm::test::TempDir tmp;
  auto runs = make_runs(5, 300);
  std::atomic<bool> stop{false};
  RunnerOptions options;
  options.queue_capacity = 4;
  options.threads = 1;
  auto store1 = make_hdf5_store(tmp.path("one"), "t", OutputSettings{});
  EXPECT_EQ(run_all(runs, *store1, stand_in_learner, options, stop).done, 5);
  options.threads = 2;
  auto store2 = make_hdf5_store(tmp.path("two"), "t", OutputSettings{});
  EXPECT_EQ(run_all(runs, *store2, stand_in_learner, options, stop).done, 5);
  const auto one = hashes_of(tmp.path("one"), runs), two = hashes_of(tmp.path("two"), runs);
  EXPECT_EQ(one, two);
  EXPECT_NE(one.at("run0"), one.at("run1"));
  const auto again = run_all(runs, *store2, stand_in_learner, options, stop);
  EXPECT_EQ(again.skipped, 5);
  EXPECT_EQ(again.done, 0);
}

/// Rewrites the root attribute `format_version` of a run file in place.
void set_format_version(const std::string& path, std::int64_t version) {
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(file, 0) << path;
  const hid_t attr = H5Aopen(file, "format_version", H5P_DEFAULT);
  ASSERT_GE(attr, 0) << path;
  EXPECT_GE(H5Awrite(attr, H5T_NATIVE_INT64, &version), 0);
  H5Aclose(attr);
  H5Fclose(file);
}

// The store trusts a final file only when it is a complete run file of this format
// (docs/HDF5.md, "Publication, validity, failures"): a name alone does not make a run complete.
TEST(EngineRunnerHdf5, FinalFilesThatAreGarbageTruncatedOrOfAnOlderFormatAreRerun) {
  ilgm::test::TempDir tmp;
  const auto runs = make_runs(4, 200);
  std::atomic<bool> stop{false};
  const std::string dir = tmp.path("r");
  auto store = make_hdf5_store(dir, "t", OutputSettings{});
  ASSERT_EQ(run_all(runs, *store, stand_in_learner, RunnerOptions{}, stop).done, 4);
  const auto clean = hashes_of(dir, runs);

  std::ofstream(run_file_path(dir, runs[0].key), std::ios::binary | std::ios::trunc)
      << std::string(2048, '\0');
  const std::string truncated = run_file_path(dir, runs[1].key);
  std::filesystem::resize_file(truncated, std::filesystem::file_size(truncated) - 100);
  set_format_version(run_file_path(dir, runs[2].key), kRunFormatVersion - 1);

  auto again = make_hdf5_store(dir, "t", OutputSettings{});
  EXPECT_FALSE(again->is_complete(runs[0])) << "garbage";
  EXPECT_FALSE(again->is_complete(runs[1])) << "truncated";
  EXPECT_FALSE(again->is_complete(runs[2])) << "format_version " << kRunFormatVersion - 1;
  EXPECT_TRUE(again->is_complete(runs[3]));
  const SweepReport report = run_all(runs, *again, stand_in_learner, RunnerOptions{}, stop);
  EXPECT_EQ(report.done, 3);
  EXPECT_EQ(report.skipped, 1);
  EXPECT_EQ(hashes_of(dir, runs), clean);
}

TEST(EngineRunnerHdf5, AFailedRunLeavesNoRunFileButAFailureRecord) {
  ilgm::test::TempDir tmp;
  auto runs = make_runs(3, 200);
  runs[1].config.fail_at_attempt = 50;
  std::atomic<bool> stop{false};
  auto store = make_hdf5_store(tmp.path("r"), "t", OutputSettings{});
  const auto report = run_all(runs, *store, stand_in_learner, RunnerOptions{}, stop);
  EXPECT_EQ(report.failed, 1);
  const RunStatus status = run_status(tmp.path("r"), runs[1].key);
  EXPECT_EQ(status.state, RunState::kFailed);
  EXPECT_NE(status.reason.find("fault switch at attempt 50"), std::string::npos) << status.reason;
  EXPECT_FALSE(std::filesystem::exists(run_temp_path(tmp.path("r"), runs[1].key)));
  EXPECT_FALSE(std::filesystem::exists(run_claim_path(tmp.path("r"), runs[1].key)))
      << "a failed run's claim is released";
  const RunStatus ok = run_status(tmp.path("r"), runs[0].key);
  EXPECT_TRUE(ok.complete()) << run_state_name(ok.state) << ": " << ok.reason;
}

}  // namespace
}  // namespace ilgm::engine
