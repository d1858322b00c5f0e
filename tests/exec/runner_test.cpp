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

  bool is_complete(const std::string& key) override { return complete.count(key) > 0; }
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
  bool is_complete(const std::string&) override { return false; }
  std::unique_ptr<RunOutput> open(const RunSpec&) override { return std::make_unique<Output>(); }
  void record_failure(const RunSpec&, const std::string&) override {}
  void clear_failure(const RunSpec&) override {}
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
    EXPECT_GE(report.writer_cpu_seconds, 4 * 0.020);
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

TEST(BoundedQueue, AFullQueueHoldsAPushBackUntilABatchIsTaken) {
  BoundedQueue<int> queue(4);
  for (int i = 1; i <= 4; ++i) ASSERT_TRUE(queue.push(i));
  std::atomic<bool> pushed{false};
  std::thread producer([&] {
    EXPECT_TRUE(queue.push(5));  // full: waits
    pushed = true;
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_FALSE(pushed.load());
  EXPECT_EQ(queue.size(), 4u);
  std::vector<int> batch;
  ASSERT_TRUE(queue.pop_batch(batch, std::chrono::hours(1)));  // at the mark: no wait
  producer.join();
  ASSERT_TRUE(queue.pop_batch(batch, std::chrono::milliseconds(1)));
  EXPECT_EQ(batch, (std::vector<int>{1, 2, 3, 4, 5}));
}

/// Bounded in bytes as well as in items: a push that would pass the byte bound waits, half
/// the bytes wake the consumer (an hour's linger would hang this test otherwise), and an item
/// heavier than the whole bound still goes through an empty queue.
TEST(BoundedQueue, TheByteBoundHoldsPushesBackAndHalfOfItWakesTheConsumer) {
  BoundedQueue<std::string> queue(100, 10, [](const std::string& s) { return s.size(); });
  EXPECT_EQ(queue.byte_capacity(), 10u);
  ASSERT_TRUE(queue.push("aaaa"));
  ASSERT_TRUE(queue.push("bbbbbb"));  // 10 bytes: full, though 2 items of 100
  std::atomic<bool> pushed{false};
  std::thread producer([&] {
    EXPECT_TRUE(queue.push("c"));  // 11 > 10: waits
    pushed = true;
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_FALSE(pushed.load());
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

/// A store whose final publish takes `publish_ms`: the wait at a sweep's end.
class SlowPublishStore final : public RunStore {
 public:
  explicit SlowPublishStore(int publish_ms) : publish_ms_(publish_ms) {}
  bool is_complete(const std::string&) override { return false; }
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
  EXPECT_FALSE(again->is_complete(runs[0].key)) << "garbage";
  EXPECT_FALSE(again->is_complete(runs[1].key)) << "truncated";
  EXPECT_FALSE(again->is_complete(runs[2].key)) << "format_version " << kRunFormatVersion - 1;
  EXPECT_TRUE(again->is_complete(runs[3].key));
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
