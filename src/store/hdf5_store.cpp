#include "ilgm/store/hdf5_store.hpp"

#include <chrono>
#include <utility>
#include <vector>

#include "ilgm/store/publisher.hpp"
#include "ilgm/store/run_file.hpp"

namespace ilgm::engine {
namespace {

class Hdf5Output final : public RunOutput {
 public:
  Hdf5Output(const std::string& dir, const RunSpec& run, const std::string& sweep,
             const OutputSettings& output, RunPublisher& publisher)
      : writer_(dir, run, sweep, output), publisher_(publisher) {}
  void on_block(const learn::BlockStats& b) override { writer_.on_block(b); }
  void on_test(const learn::TestPoint& t) override { writer_.on_test(t); }
  void on_snapshot(const learn::WeightSnapshot& s) override { writer_.on_snapshot(s); }
  void on_attempt(const learn::AttemptRecord& a) override { writer_.on_attempt(a); }
  void on_attempt_chunk(const AttemptChunk& c) override { writer_.on_attempt_chunk(c); }
  void on_posture(const learn::PostureSample& p) override { writer_.on_posture(p); }
  void finish(std::chrono::system_clock::time_point start, std::chrono::system_clock::time_point end,
              double wall_seconds) override {
    publisher_.add(writer_.close(RunTimes{start, end, wall_seconds}));
  }
  void abort() override { writer_.abort(); }
  void start_writeback() override { (void)writer_.start_writeback(); }

 private:
  RunFileWriter writer_;
  RunPublisher& publisher_;
};

class Hdf5Store final : public RunStore {
 public:
  Hdf5Store(std::string dir, std::string sweep, OutputSettings output)
      : dir_(std::move(dir)), sweep_(std::move(sweep)), output_(std::move(output)) {}
  bool is_complete(const RunSpec& run) override { return run_status(dir_, run.key).complete(); }
  std::unique_ptr<RunOutput> open(const RunSpec& run) override {
    return std::make_unique<Hdf5Output>(dir_, run, sweep_, output_, publisher_);
  }
  void record_failure(const RunSpec& run, const std::string& reason) override {
    write_failure(dir_, run, reason);
  }
  /// Nothing to do here: publish_run_files() removes the stale failure record once the run's
  /// file is published, so that a record never goes before the result that replaces it.
  void clear_failure(const RunSpec&) override {}
  std::vector<PublishFailure> publish(bool all) override {
    if (all) publisher_.drain();
    return publisher_.take_failures();
  }
  double thread_cpu_seconds() const override { return publisher_.cpu_seconds(); }
  std::optional<int> attempt_chunk_compression() const override { return output_.compression; }
  /// Closed files are published at once from now on, and the open ones written back as they
  /// grow: the end of the sweep then waits for the last few records, not for the last runs'
  /// files and the group that finished before them.
  void last_runs_started() override { publisher_.publish_at_once(); }

 private:
  std::string dir_, sweep_;
  OutputSettings output_;
  RunPublisher publisher_;  // publishes the closed files in groups, on its own thread
};

}  // namespace

std::unique_ptr<RunStore> make_hdf5_store(const std::string& results_dir,
                                          const std::string& sweep_name,
                                          const OutputSettings& output) {
  return std::make_unique<Hdf5Store>(results_dir, sweep_name, output);
}

}  // namespace ilgm::engine
