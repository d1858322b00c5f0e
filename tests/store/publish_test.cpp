// Publishing closed run files: in groups, durable before visible, one failure alone; the HDF5
// store's groups and the store through the runner.
#include "ilgm/store/run_file.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <thread>

#include "ilgm/exec/runner.hpp"  // run_all: a sweep through the HDF5 store
#include "ilgm/store/claims.hpp"
#include "ilgm/store/hdf5_store.hpp"
#include "store_test_util.hpp"

namespace ilgm::engine {
namespace {

using namespace ilgm::engine::testing;

Config tiny_config() {
  Config c = preset("SE1a");
  c.MAXBABBLE = 120;
  c.curve_block = 40;
  c.snapshot_every = 60;
  c.test_attempts = 10;
  return c;
}

/// Writes run `replicate` of tiny_config() and closes it unpublished.
ClosedRunFile closed_run(const std::string& dir, std::int64_t replicate) {
  const RunSpec spec = make_spec(tiny_config(), replicate);
  RunFileWriter writer(dir, spec, "publish", OutputSettings{});
  feed(writer, synthesize(spec.config, 100 + static_cast<std::uint64_t>(replicate)));
  return writer.close(times_at(1700000000, 0.5));
}

TEST(PublishRunFiles, CloseLeavesACompleteTemporaryThatNoOneTakesForDone) {
  TempDir dir("close");
  const ClosedRunFile f = closed_run(dir.str(), 0);
  EXPECT_EQ(f.final_path, run_file_path(dir.str(), f.key));
  EXPECT_EQ(f.temp_path, run_temp_path(dir.str(), f.key));
  EXPECT_TRUE(fs::exists(f.temp_path));
  EXPECT_FALSE(fs::exists(f.final_path));
  // Unpublished, it is in no one's view: the run is not complete, and not even begun.
  const RunStatus s = run_status(dir.str(), f.key);
  EXPECT_EQ(s.state, RunState::kMissing) << s.reason;
}

TEST(PublishRunFiles, SeveralArePublishedAtOnceAndTheirFailureRecordsGo) {
  TempDir dir("group");
  std::vector<ClosedRunFile> files;
  for (int r = 0; r < 5; ++r) {  // more than kSyncFileSystemFrom: the syncfs path
    files.push_back(closed_run(dir.str(), r));
    write_failure(dir.str(), make_spec(tiny_config(), r), "an earlier failure");
  }
  static_assert(kSyncFileSystemFrom <= 5);
  EXPECT_TRUE(publish_run_files(files).empty());
  for (const auto& f : files) {
    const RunStatus s = run_status(dir.str(), f.key);
    EXPECT_TRUE(s.complete()) << f.key << ": " << run_state_name(s.state) << " " << s.reason;
    EXPECT_FALSE(fs::exists(f.temp_path));
    EXPECT_FALSE(fs::exists(f.failure_path));
  }
  // One file alone takes the fsync path and is published the same way.
  const ClosedRunFile one = closed_run(dir.str(), 9);
  EXPECT_TRUE(publish_run_files({one}).empty());
  EXPECT_TRUE(run_status(dir.str(), one.key).complete());
}

TEST(PublishRunFiles, AFileThatCannotBeRenamedFailsAloneAndIsDeleted) {
  TempDir dir("rename");
  std::vector<ClosedRunFile> files;
  for (int r = 0; r < 4; ++r) files.push_back(closed_run(dir.str(), r));
  // A non-empty directory where run 2's file should go: rename(2) cannot replace it.
  fs::create_directories(fs::path(files[2].final_path) / "occupied");
  const std::vector<PublishFailure> failures = publish_run_files(files);
  ASSERT_EQ(failures.size(), 1u);
  EXPECT_EQ(failures[0].key, files[2].key);
  EXPECT_NE(
      failures[0].reason.find(files[2].temp_path + ": cannot rename to " + files[2].final_path),
      std::string::npos)
      << failures[0].reason;
  EXPECT_FALSE(fs::exists(files[2].temp_path));
  for (const int r : {0, 1, 3}) EXPECT_TRUE(run_status(dir.str(), files[r].key).complete()) << r;
}

TEST(PublishRunFiles, FinishIsCloseAndPublish) {
  TempDir dir("finish");
  const RunSpec spec = make_spec(tiny_config(), 0);
  const std::string path = write_run(dir.str(), spec, synthesize(spec.config, 5));
  EXPECT_TRUE(run_status(dir.str(), spec.key).complete());
  EXPECT_FALSE(fs::exists(run_temp_path(dir.str(), spec.key)));
  // The same content as a file closed and published separately.
  TempDir other("finish2");
  RunFileWriter writer(other.str(), spec, "test", OutputSettings{});
  feed(writer, synthesize(spec.config, 5));
  ASSERT_TRUE(publish_run_files({writer.close(times_at(1700000000, 1.25))}).empty());
  EXPECT_EQ(dataset_hashes(path), dataset_hashes(run_file_path(other.str(), spec.key)));
}

// A published file's bytes were hashed for its record: run_status() trusts it while it is
// unchanged (same inode, size, times), hashes it when asked to (verify) or once it changed.
TEST(VerifiedDigests, APublishedFileIsHashedOnlyWhenItChangedOrWhenAsked) {
  TempDir dir("verified");
  const ClosedRunFile f = closed_run(dir.str(), 0);
  ASSERT_TRUE(publish_run_files({f}).empty());
  const DigestCounts before = digest_counts();
  EXPECT_TRUE(run_status(dir.str(), f.key).complete());
  EXPECT_EQ(digest_counts().hashed, before.hashed);
  EXPECT_EQ(digest_counts().unchanged, before.unchanged + 1);
  EXPECT_TRUE(run_status(dir.str(), f.key, DigestCheck::kRehash).complete());
  EXPECT_EQ(digest_counts().hashed, before.hashed + 1);

  save_verified_digests(dir.str());
  const std::string cache = (dir.path() / ".verified-digests").string();
  std::ifstream in(cache);
  std::string header, line;
  std::getline(in, header);
  std::getline(in, line);
  EXPECT_EQ(header, "ilgm-verified-digests 1");
  EXPECT_EQ(std::count(line.begin(), line.end(), ' '), 5) << line;  // key ino size mtime ctime sha

  // One byte changed in place, the size kept: hashed again, found damaged.
  {
    std::fstream file(f.final_path, std::ios::in | std::ios::out | std::ios::binary);
    file.seekp(100);
    file.put('\x7f');
  }
  const RunStatus damaged = run_status(dir.str(), f.key);
  EXPECT_EQ(damaged.state, RunState::kCorrupt) << damaged.reason;
  EXPECT_EQ(digest_counts().hashed, before.hashed + 2);
}

/// Opens, feeds and finishes run `replicate` of tiny_config() through `store`'s interface.
RunSpec finish_through(RunStore& store, std::int64_t replicate) {
  const RunSpec spec = make_spec(tiny_config(), replicate);
  std::unique_ptr<RunOutput> out = store.open(spec);
  feed(*out, synthesize(spec.config, 200 + static_cast<std::uint64_t>(replicate)));
  out->finish(std::chrono::system_clock::now(), std::chrono::system_clock::now(), 0.5);
  return spec;
}

TEST(Hdf5Store, AFinishedRunWaitsForItsGroupUntilTheDelayOrTheEnd) {
  TempDir dir("group");
  auto store = make_hdf5_store(dir.str(), "publish", OutputSettings{});
  const RunSpec a = finish_through(*store, 0);
  EXPECT_TRUE(store->publish(false).empty());
  EXPECT_EQ(run_status(dir.str(), a.key).state, RunState::kMissing) << "published at once";
  // Once the oldest has waited the delay (one second), the next call publishes the group.
  const RunSpec b = finish_through(*store, 1);
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  EXPECT_TRUE(store->publish(false).empty());
  EXPECT_TRUE(run_status(dir.str(), a.key).complete());
  EXPECT_TRUE(run_status(dir.str(), b.key).complete());
  // The sweep's end publishes what waits, however young.
  const RunSpec c = finish_through(*store, 2);
  EXPECT_TRUE(store->publish(true).empty());
  EXPECT_TRUE(run_status(dir.str(), c.key).complete());
}

TEST(Hdf5Store, TheStorePublishesWhatWaitsWhenItIsDestroyed) {
  TempDir dir("destroyed");
  RunSpec a;
  {
    auto store = make_hdf5_store(dir.str(), "publish", OutputSettings{});
    a = finish_through(*store, 0);
  }
  EXPECT_TRUE(run_status(dir.str(), a.key).complete());
}

// A claimant killed between publishing a run and releasing its claim leaves the claim beside a
// complete result. The next sweep finds the run complete and removes the stale claim; a live
// claim (another process between its two steps) stays.
TEST(Hdf5Store, ARunFoundCompleteLosesAStaleClaimAndKeepsALiveOne) {
  TempDir dir("leftover");
  const RunSpec stale = make_spec(tiny_config(), 0), live = make_spec(tiny_config(), 1);
  write_run(dir.str(), stale, synthesize(stale.config, 1));
  write_run(dir.str(), live, synthesize(live.config, 2));
  write_stale_claim(dir.str(), stale.key);
  auto held = RunClaim::acquire(dir.str(), live.key);
  ASSERT_TRUE(std::holds_alternative<std::unique_ptr<RunClaim>>(held));
  auto store = make_hdf5_store(dir.str(), "publish", OutputSettings{});
  EXPECT_TRUE(store->is_complete(stale.key));
  EXPECT_TRUE(store->is_complete(live.key));
  EXPECT_FALSE(fs::exists(run_claim_path(dir.str(), stale.key)));
  EXPECT_TRUE(std::get<std::unique_ptr<RunClaim>>(held)->held());
  EXPECT_FALSE(remove_stale_claim(dir.str(), live.key));
  // An incomplete run's stale claim is the take-over's business (RunClaim::acquire), not this.
  const RunSpec interrupted = make_spec(tiny_config(), 2);
  write_stale_claim(dir.str(), interrupted.key);
  EXPECT_FALSE(store->is_complete(interrupted.key));
  EXPECT_TRUE(fs::exists(run_claim_path(dir.str(), interrupted.key)));
  for (const auto& e : fs::recursive_directory_iterator(dir.path())) {
    EXPECT_EQ(e.path().filename().string().find(".stale."), std::string::npos) << e.path();
  }
}

/// A learner that reports a tiny run (the HDF5 store needs nothing more).
void tiny_learner(const RunSpec& run, learn::ResultSink& sink, const std::atomic<bool>&,
                  const std::function<void(std::int64_t)>& progress) {
  learn::BlockStats b;
  b.attempts = run.config.curve_block;
  b.successes = run.replicate % 3;
  sink.on_block(b);
  progress(run.config.MAXBABBLE);
}

TEST(Hdf5Store, EveryRunIsPublishedWhenTheSweepEndsAndAPublishFailureFailsItsRun) {
  TempDir dir("store");
  std::vector<RunSpec> runs;
  for (int r = 0; r < 6; ++r) runs.push_back(make_spec(tiny_config(), r));
  // Run 4's published name is taken by a directory: its publication fails.
  fs::create_directories(fs::path(run_file_path(dir.str(), runs[4].key)) / "occupied");
  // Run 0 failed in an earlier sweep: its record goes when its file is published.
  write_failure(dir.str(), runs[0], "an earlier failure");
  auto store = make_hdf5_store(dir.str(), "publish", OutputSettings{});
  std::atomic<bool> stop{false};
  RunnerOptions options;
  options.threads = 2;
  const SweepReport report = run_all(runs, *store, tiny_learner, options, stop);
  EXPECT_EQ(report.done, 5);
  ASSERT_EQ(report.failed, 1);
  EXPECT_EQ(report.runs[4].status, RunEnd::kFailed);
  EXPECT_NE(report.runs[4].reason.find("cannot rename"), std::string::npos)
      << report.runs[4].reason;
  for (int r = 0; r < 6; ++r) {
    if (r == 4) continue;
    // Published before run_all returned, well within the store's one-second delay.
    EXPECT_TRUE(run_status(dir.str(), runs[r].key).complete()) << r;
  }
  EXPECT_FALSE(read_failure(dir.str(), runs[0].key).has_value());
  EXPECT_EQ(run_status(dir.str(), runs[4].key).state, RunState::kCorrupt);  // a directory there
  EXPECT_TRUE(read_failure(dir.str(), runs[4].key).has_value());
}

}  // namespace
}  // namespace ilgm::engine
