#include "ilgm/store/hdf5_store.hpp"

#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <map>
#include <optional>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

#include "ilgm/store/claims.hpp"

#include "ilgm/store/run_file.hpp"

namespace ilgm::engine {
namespace {

constexpr std::chrono::milliseconds kPublishDelay{1000};
constexpr std::size_t kPublishBatch = 64;

class Hdf5Output final : public RunOutput {
 public:
  Hdf5Output(const std::string& dir, const RunSpec& run, const std::string& sweep,
             const OutputSettings& output, std::vector<ClosedRunFile>& closed,
             std::shared_ptr<RunClaim> claim)
      : writer_(dir, run, sweep, output), closed_(closed), claim_(std::move(claim)) {}
  void on_block(const learn::BlockStats& b) override { writer_.on_block(b); }
  void on_test(const learn::TestPoint& t) override { writer_.on_test(t); }
  void on_snapshot(const learn::WeightSnapshot& s) override { writer_.on_snapshot(s); }
  void on_attempt(const learn::AttemptRecord& a) override { writer_.on_attempt(a); }
  void on_posture(const learn::PostureSample& p) override { writer_.on_posture(p); }
  void finish(std::chrono::system_clock::time_point start, std::chrono::system_clock::time_point end,
              double wall_seconds) override {
    ClosedRunFile file = writer_.close(RunTimes{start, end, wall_seconds});
    file.claim = claim_;
    closed_.push_back(std::move(file));
  }
  void abort() override { writer_.abort(); }

 private:
  RunFileWriter writer_;
  std::vector<ClosedRunFile>& closed_;  ///< the store's, waiting to be published
  std::shared_ptr<RunClaim> claim_;
};

class Hdf5Store final : public RunStore {
 public:
  Hdf5Store(std::string dir, std::string sweep, OutputSettings output)
      : dir_(std::move(dir)), sweep_(std::move(sweep)), output_(std::move(output)),
        renewer_([this] { renew_loop(); }) {}
  ~Hdf5Store() override {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    renewer_.join();
    (void)publish(true);
    std::lock_guard<std::mutex> lock(mutex_);
    for (auto& [key, claim] : claims_) claim->release();
  }
  bool is_complete(const std::string& key) override {
    if (!run_status(dir_, key).complete()) return false;
    // A claimant killed after publishing, before releasing its claim, leaves the claim behind.
    remove_stale_claim(dir_, key);
    return true;
  }
  ClaimResult claim(const RunSpec& run) override {
    auto got = RunClaim::acquire(dir_, run.key);
    if (auto* held = std::get_if<ClaimInfo>(&got)) return {ClaimOutcome::kHeld, held->describe()};
    std::shared_ptr<RunClaim> claim = std::move(std::get<std::unique_ptr<RunClaim>>(got));
    // Published by another process since this one planned the sweep (its claim is gone, so
    // this one could be made): a cheap check first, the full one only for a file there.
    if (fs_exists(run_record_path(dir_, run.key)) && run_status(dir_, run.key).complete()) {
      claim->release();
      return {ClaimOutcome::kComplete, ""};
    }
    std::lock_guard<std::mutex> lock(mutex_);
    claims_[run.key] = std::move(claim);
    return {};
  }
  void release(const RunSpec& run) override {
    if (auto claim = take_claim(run.key)) claim->release();
  }
  std::unique_ptr<RunOutput> open(const RunSpec& run) override {
    std::shared_ptr<RunClaim> claim;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (auto it = claims_.find(run.key); it != claims_.end()) claim = it->second;
    }
    return std::make_unique<Hdf5Output>(dir_, run, sweep_, output_, closed_, std::move(claim));
  }
  void record_failure(const RunSpec& run, const std::string& reason) override {
    const std::shared_ptr<RunClaim> claim = take_claim(run.key);
    if (claim && !claim->held()) return;  // another process's run now
    write_failure(dir_, run, reason);
    if (claim) claim->release();
  }
  /// Nothing to do here: publish_run_files() removes the stale failure record once the run's
  /// file is published, so that a record never goes before the result that replaces it.
  void clear_failure(const RunSpec&) override {}
  /// Closed files wait until the oldest has waited kPublishDelay (or kPublishBatch are
  /// waiting), then are published together: one syncfs and one directory fsync for the group.
  /// For runs of ~0.1 s, an fsync per file and directory would be most of what their output
  /// costs. A file that waits is still under its temporary name, so a SIGKILL or a crash of the
  /// machine loses it like a run in progress (a rerun runs it again); SIGINT/SIGTERM and the
  /// sweep's end publish everything (`all`).
  std::vector<PublishFailure> publish(bool all) override {
    const auto now = std::chrono::steady_clock::now();
    if (closed_.empty()) {
      waiting_since_.reset();
    } else if (!waiting_since_) {
      waiting_since_ = now;
    }
    std::vector<PublishFailure> failures;
    if (!closed_.empty() && (all || closed_.size() >= kPublishBatch ||
                             now - *waiting_since_ >= kPublishDelay)) {
      std::vector<ClosedRunFile> group;
      group.swap(closed_);
      waiting_since_.reset();
      failures = publish_run_files(group);
    }
    std::lock_guard<std::mutex> lock(mutex_);
    // Published runs released their claims; a failed one keeps its claim for record_failure().
    for (auto it = claims_.begin(); it != claims_.end();) {
      it = it->second->held() ? std::next(it) : claims_.erase(it);
    }
    return failures;
  }

 private:
  static bool fs_exists(const std::string& path) {
    std::error_code ec;
    return std::filesystem::exists(std::filesystem::symlink_status(path, ec));
  }
  std::shared_ptr<RunClaim> take_claim(const std::string& key) {
    std::lock_guard<std::mutex> lock(mutex_);
    auto it = claims_.find(key);
    if (it == claims_.end()) return nullptr;
    std::shared_ptr<RunClaim> claim = std::move(it->second);
    claims_.erase(it);
    return claim;
  }
  /// Keeps the claims live for processes on other hosts (ilgm/store/claims.hpp): each is
  /// touched every quarter of the lease.
  void renew_loop() {
    std::unique_lock<std::mutex> lock(mutex_);
    while (!wake_.wait_for(lock, kClaimLease / 4, [&] { return stop_; })) {
      for (auto& [key, claim] : claims_) claim->renew();
    }
  }

  std::string dir_, sweep_;
  OutputSettings output_;
  std::vector<ClosedRunFile> closed_;  ///< closed by the writer thread, not yet published
  std::optional<std::chrono::steady_clock::time_point> waiting_since_;  ///< closed_'s oldest
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_ = false;
  std::map<std::string, std::shared_ptr<RunClaim>> claims_;  ///< claimed, not yet published
  std::thread renewer_;  // last: starts after every member above is ready
};

}  // namespace

std::unique_ptr<RunStore> make_hdf5_store(const std::string& results_dir,
                                          const std::string& sweep_name,
                                          const OutputSettings& output) {
  return std::make_unique<Hdf5Store>(results_dir, sweep_name, output);
}

}  // namespace ilgm::engine
