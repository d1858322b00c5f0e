// Resume as a cluster job meets it, through the real program and the real HDF5 store: a SIGKILL
// after some runs were published (their files must survive untouched and be skipped), a
// SIGTERM (Slurm's preemption signal: a clean stop with status 128 + 15), and final files that
// must not be trusted (garbage, truncated, an older format_version) — each resumed to results
// bit-identical to a clean run. And the run identity end to end: replicates of a configuration
// learn differently, while the same run in another sweep is the same run.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <signal.h>
#include <sys/wait.h>

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "cli_support.hpp"
#include "flat_layout.hpp"
#include "ilgm/store/run_file.hpp"
#include "ilgm/sweep/manifest.hpp"
#include "temp_dir.hpp"

namespace ilgm::engine {
namespace {

using namespace cli_test;

// 6 runs of a small SE1a: 2 Randomness values x 3 replicates. (The signal tests have their
// own sweep of as many runs, signal_sweep() below.)
const char* kSweep = R"(name = "cli-resume"
base = "SE1a"
master_seed = 11
[set]
MAXBABBLE = 120
snapshot_every = 40
curve_block = 40
test_attempts = 20
record_attempts = true
posture_samples = 4
[product]
Randomness = [0.85, 1.0]
[seeds]
replicates = 3
)";
constexpr int kRuns = 6;

/// Five short runs and a long one, of `long_attempts`. The runner starts the longest run first:
/// with two threads, one learns the long run while the other does the short ones, which are
/// published within about a second (the HDF5 store's groups, hdf5_store.cpp) while the long run
/// goes on. A signal sent when the first final file appears lands between the two.
std::string signal_sweep(int long_attempts) {
  return R"(name = "cli-signals"
base = "SE1a"
master_seed = 11
[set]
snapshot_every = 300
curve_block = 100
test_attempts = 20
record_attempts = true
posture_samples = 4
[[zip]]
Randomness = [0.5, 0.6, 0.7, 0.8, 0.9, 1.0]
MAXBABBLE = [300, 300, 300, 300, 300, )" +
         std::to_string(long_attempts) + "]\n";
}

class CliResume : public ::testing::Test {
 protected:
  void SetUp() override { sweep_ = tmp_.write("small.toml", kSweep); }
  std::string dir(const std::string& name) const { return tmp_.path(name); }
  /// `ilgm run` of `sweep` (default: the small one) into `out` with 2 threads.
  std::vector<std::string> run_args(const std::string& out, const std::string& sweep = "") const {
    return {"run", sweep.empty() ? sweep_ : sweep, "--output", dir(out), "--threads", "2"};
  }
  /// The runs whose final file exists, by key, with what identifies each file on disk.
  std::map<std::string, FileStamp> published(const std::string& out) const {
    std::map<std::string, FileStamp> files;
    for (const auto& run : read_manifest(dir(out)).sweep.runs) {
      const std::string path = run_file_path(dir(out), run.key);
      if (fs::exists(path)) files[run.key] = stamp_of(path);
    }
    return files;
  }

  struct Interrupted {
    std::string sweep;  ///< the sweep file that was run
    int raw = 0;        ///< its wait status
    std::map<std::string, FileStamp> published;  ///< the final files it left
  };
  /// Runs signal_sweep() into `out` and sends `signal` once a run is published (only final
  /// names count: runs/<ab>/<key>.h5). Publishing waits for the disk (one syncfs per group), which
  /// on a busy machine can take longer than the long run: then the long run is made twice as
  /// long and the sweep run again, until the signal lands before the last run is published.
  Interrupted interrupt(const std::string& out, int signal) {
    Interrupted r;
    for (int attempts = 4000; attempts <= 32000; attempts *= 2) {
      fs::remove_all(dir(out));
      r.sweep = tmp_.write("signals-" + std::to_string(attempts) + ".toml", signal_sweep(attempts));
      const pid_t pid = spawn_ilgm(run_args(out, r.sweep), dir(out + ".log"));
      const bool one = wait_for([&] { return count_files(dir(out) + "/runs", ".h5") >= 1; },
                                std::chrono::seconds(120));
      EXPECT_EQ(kill(pid, signal), 0);
      waitpid(pid, &r.raw, 0);
      if (!one) {
        ADD_FAILURE() << "no run was published within 2 minutes\n" << read_text(dir(out + ".log"));
        return r;
      }
      r.published = published(out);
      const bool finished = WIFEXITED(r.raw) && WEXITSTATUS(r.raw) == 0;
      if (!finished && r.published.size() < std::size_t(kRuns)) return r;
    }
    ADD_FAILURE() << "the sweep published every run before the signal, even with long runs";
    return r;
  }
  ilgm::test::TempDir tmp_;
  std::string sweep_;
};

TEST_F(CliResume, ASigkillAfterARunIsPublishedKeepsItsFileAndTheResumeSkipsIt) {
  const Interrupted killed = interrupt("killed", SIGKILL);
  ASSERT_TRUE(WIFSIGNALED(killed.raw) && WTERMSIG(killed.raw) == SIGKILL);
  const std::map<std::string, FileStamp>& before = killed.published;
  const int kept = static_cast<int>(before.size());
  ASSERT_GE(kept, 1);
  ASSERT_LT(kept, kRuns);
  for (const auto& [key, stamp] : before) {
    EXPECT_TRUE(run_status(dir("killed"), key).complete()) << key << " was published half-done";
  }
  const Result status = run_ilgm({"status", dir("killed")});
  EXPECT_EQ(status.status, 1) << status.output;
  EXPECT_NE(status.output.find("done     " + std::to_string(kept) + "\n"), std::string::npos)
      << status.output;

  const Result resumed = run_ilgm(run_args("killed", killed.sweep));
  ASSERT_EQ(resumed.status, 0) << resumed.output;
  EXPECT_NE(resumed.output.find(std::to_string(kRuns - kept) + " done, " + std::to_string(kept) +
                                " already complete"),
            std::string::npos)
      << resumed.output;
  // Skipped, not rerun: a rerun would publish a new file under the name (another inode, other
  // provenance times), even with the same results.
  for (const auto& [key, stamp] : before) {
    EXPECT_TRUE(stamp_of(run_file_path(dir("killed"), key)) == stamp)
        << key << ": a run complete before the kill was written again";
  }
  EXPECT_EQ(count_files(dir("killed") + "/runs", ".h5"), kRuns);
  const Result reference = run_ilgm(run_args("ref", killed.sweep));
  ASSERT_EQ(reference.status, 0) << reference.output;
  EXPECT_EQ(sweep_hashes(dir("killed")), sweep_hashes(dir("ref")));
}

TEST_F(CliResume, SigtermStopsCleanlyWithItsExitStatusAndAResumeIsBitIdentical) {
  // Once a run is published the stop has both kinds of run to handle: finished and running.
  const Interrupted term = interrupt("term", SIGTERM);
  const std::string log = read_text(dir("term.log"));
  // docs/EXECUTION.md, "Exit status": 128 + signal, by exit() after a clean stop, not by dying
  // of the signal.
  ASSERT_TRUE(WIFEXITED(term.raw)) << "killed by signal "
                                   << (WIFSIGNALED(term.raw) ? WTERMSIG(term.raw) : 0) << "\n"
                                   << log;
  EXPECT_EQ(WEXITSTATUS(term.raw), 128 + SIGTERM) << log;
  EXPECT_NE(log.find("stopped by signal " + std::to_string(SIGTERM)), std::string::npos) << log;

  // Every run that finished is published: the files are there and complete, and no other run
  // counts as complete.
  const std::map<std::string, FileStamp>& before = term.published;
  const int kept = static_cast<int>(before.size());
  ASSERT_GE(kept, 1);
  ASSERT_LT(kept, kRuns);
  int complete = 0;
  for (const auto& run : read_manifest(dir("term")).sweep.runs) {
    complete += run_status(dir("term"), run.key).complete();
  }
  EXPECT_EQ(complete, kept);
  const Result status = run_ilgm({"status", dir("term")});
  EXPECT_EQ(status.status, 1) << status.output;
  EXPECT_NE(status.output.find("done     " + std::to_string(kept) + "\n"), std::string::npos)
      << status.output;

  const Result resumed = run_ilgm(run_args("term", term.sweep));
  ASSERT_EQ(resumed.status, 0) << resumed.output;
  EXPECT_NE(resumed.output.find(std::to_string(kept) + " already complete"), std::string::npos)
      << resumed.output;
  for (const auto& [key, stamp] : before) {
    EXPECT_TRUE(stamp_of(run_file_path(dir("term"), key)) == stamp) << key << " was rerun";
  }
  const Result reference = run_ilgm(run_args("ref", term.sweep));
  ASSERT_EQ(reference.status, 0) << reference.output;
  EXPECT_EQ(sweep_hashes(dir("term")), sweep_hashes(dir("ref")));
}

/// Rewrites the root attribute `format_version` of a run file in place, as an older ilgm would
/// have written it.
void set_format_version(const std::string& path, std::int64_t version) {
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(file, 0) << path;
  const hid_t attr = H5Aopen(file, "format_version", H5P_DEFAULT);
  ASSERT_GE(attr, 0) << path;
  EXPECT_GE(H5Awrite(attr, H5T_NATIVE_INT64, &version), 0);
  H5Aclose(attr);
  H5Fclose(file);
}

TEST_F(CliResume, CorruptTruncatedAndOlderFormatFinalFilesAreRerunToTheCleanResults) {
  const Result clean = run_ilgm(run_args("r"));
  ASSERT_EQ(clean.status, 0) << clean.output;
  const auto clean_hashes = sweep_hashes(dir("r"));
  const auto runs = read_manifest(dir("r")).sweep.runs;
  ASSERT_EQ(runs.size(), std::size_t(kRuns));

  // Damage three final files, each in a way a crashed disk, a bad copy or an old ilgm leaves.
  const std::string garbage = run_file_path(dir("r"), runs[0].key);
  std::ofstream(garbage, std::ios::binary | std::ios::trunc) << std::string(4096, '\x5a');
  const std::string truncated = run_file_path(dir("r"), runs[1].key);
  fs::resize_file(truncated, fs::file_size(truncated) / 2);
  const std::string older = run_file_path(dir("r"), runs[2].key);
  set_format_version(older, kRunFormatVersion - 1);
  ASSERT_FALSE(run_status(dir("r"), runs[2].key).complete()) << "the rewrite did not take";
  std::map<std::string, FileStamp> intact;
  for (std::size_t i = 3; i < runs.size(); ++i) {
    intact[runs[i].key] = stamp_of(run_file_path(dir("r"), runs[i].key));
  }

  const Result status = run_ilgm({"status", dir("r")});
  EXPECT_NE(status.status, 0) << status.output;
  EXPECT_NE(status.output.find("done     3\n"), std::string::npos) << status.output;
  EXPECT_NE(status.output.find("corrupt  3\n"), std::string::npos) << status.output;

  const Result resumed = run_ilgm(run_args("r"));
  ASSERT_EQ(resumed.status, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("3 done, 3 already complete"), std::string::npos)
      << resumed.output;
  EXPECT_EQ(sweep_hashes(dir("r")), clean_hashes);
  for (const auto& [key, stamp] : intact) {
    EXPECT_TRUE(stamp_of(run_file_path(dir("r"), key)) == stamp) << key << " was rerun";
  }
  const Result after = run_ilgm({"status", dir("r")});
  EXPECT_EQ(after.status, 0) << after.output;
  EXPECT_NE(after.output.find("done     6\n"), std::string::npos) << after.output;
}

// A folder written by an older version, every run's files in runs/ itself (the flat layout):
// status, verify, index and hash read it, and a resume skips its complete runs, leaving their
// files in place, and publishes the others into their subfolders.
TEST_F(CliResume, AFolderOfTheFlatLayoutIsReadAndItsCompleteRunsAreSkipped) {
  const Result clean = run_ilgm(run_args("flat"));
  ASSERT_EQ(clean.status, 0) << clean.output;
  const auto clean_hashes = sweep_hashes(dir("flat"));
  const auto runs = read_manifest(dir("flat")).sweep.runs;
  ASSERT_EQ(runs.size(), std::size_t(kRuns));
  std::map<std::string, FileStamp> kept;
  for (const auto& run : runs) {
    ilgm::test::move_to_flat_layout(dir("flat"), run.key);
    const std::string flat = found_run_path(run_file_path(dir("flat"), run.key));
    ASSERT_EQ(flat, (fs::path(dir("flat")) / "runs" / (run.key + ".h5")).string());
    kept[run.key] = stamp_of(flat);
  }
  // Run 0 was never run.
  const std::string missing = runs[0].key;
  fs::remove(found_run_path(run_file_path(dir("flat"), missing)));
  fs::remove(found_run_path(run_record_path(dir("flat"), missing)));
  kept.erase(missing);

  const Result status = run_ilgm({"status", dir("flat")});
  EXPECT_EQ(status.status, 1) << status.output;
  EXPECT_NE(status.output.find("done     5\n"), std::string::npos) << status.output;
  const Result verify = run_ilgm({"verify", dir("flat")});
  EXPECT_EQ(verify.status, 0) << verify.output;
  EXPECT_NE(verify.output.find("6 runs, 5 intact, 0 damaged"), std::string::npos) << verify.output;
  EXPECT_EQ(verify.output.find("unknown"), std::string::npos) << verify.output;
  const Result index = run_ilgm({"index", dir("flat")});
  EXPECT_EQ(index.status, 0) << index.output;
  EXPECT_NE(index.output.find("5 of 6 runs complete"), std::string::npos) << index.output;
  const std::string first = found_run_path(run_file_path(dir("flat"), runs[1].key));
  const Result hash = run_ilgm({"hash", first});
  EXPECT_EQ(hash.status, 0) << hash.output;
  const std::string curve_line =
      clean_hashes.at(runs[1].key).at("/curve") + "  " + first + ":/curve\n";
  EXPECT_NE(hash.output.find(curve_line), std::string::npos) << hash.output;

  const Result resumed = run_ilgm(run_args("flat"));
  ASSERT_EQ(resumed.status, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("1 done, 5 already complete"), std::string::npos) << resumed.output;
  for (const auto& [key, stamp] : kept) {
    EXPECT_TRUE(stamp_of(found_run_path(run_file_path(dir("flat"), key))) == stamp)
        << key << " was rerun or moved";
  }
  EXPECT_TRUE(fs::is_regular_file(run_file_path(dir("flat"), missing)));
  EXPECT_EQ(sweep_hashes(dir("flat")), clean_hashes);
  const Result after = run_ilgm({"status", dir("flat")});
  EXPECT_EQ(after.status, 0) << after.output;

  // A flat file is checked against its record like any other.
  std::string bytes = read_text(first);
  bytes[bytes.size() / 2] ^= 1;
  std::ofstream(first, std::ios::binary | std::ios::trunc) << bytes;
  EXPECT_EQ(run_ilgm({"hash", first}).status, 2);
  const Result damaged = run_ilgm({"verify", dir("flat")});
  EXPECT_EQ(damaged.status, 1) << damaged.output;
  EXPECT_NE(damaged.output.find("damaged " + runs[1].key), std::string::npos) << damaged.output;
}

/// Hashes of the datasets that hold what a run learned: its babbling curve, its tests and its
/// final weights.
std::map<std::string, std::string> learned(const std::map<std::string, std::string>& hashes) {
  std::map<std::string, std::string> out;
  for (const auto& [name, hash] : hashes) {
    const bool attrs = name.find('@') != std::string::npos;  // descriptions, units
    if (!attrs && (name == "/curve" || name == "/test" || name.rfind("/weights/W_", 0) == 0)) {
      out[name] = hash;
    }
  }
  return out;
}

TEST(CliReplicates, ReplicatesLearnDifferentlyAndARunIsTheSameRunInAnySweep) {
  ilgm::test::TempDir tmp;
  // One configuration, two replicates.
  const std::string one = tmp.write("one.toml", R"(name = "replicates"
base = "SE1a"
master_seed = 11
[set]
MAXBABBLE = 200
snapshot_every = 100
curve_block = 50
test_attempts = 20
Randomness = 1.0
[seeds]
replicates = 2
)");
  // Another sweep (another name, another axis) holding replicate 1 of that configuration, at
  // another place in its list of runs (third, not second).
  const std::string other = tmp.write("other.toml", R"(name = "elsewhere"
base = "SE1a"
master_seed = 11
[set]
MAXBABBLE = 200
snapshot_every = 100
curve_block = 50
test_attempts = 20
[product]
Randomness = [0.85, 0.9, 1.0]
[seeds]
list = [1]
)");
  const Result a = run_ilgm({"run", one, "--output", tmp.path("a"), "--threads", "2"});
  ASSERT_EQ(a.status, 0) << a.output;
  const Result b = run_ilgm({"run", other, "--output", tmp.path("b"), "--threads", "1"});
  ASSERT_EQ(b.status, 0) << b.output;

  const auto runs_a = read_manifest(tmp.path("a")).sweep.runs;
  ASSERT_EQ(runs_a.size(), 2u);
  EXPECT_NE(runs_a[0].seed, runs_a[1].seed);
  const auto hashes_a = sweep_hashes(tmp.path("a"));
  const auto r0 = learned(hashes_a.at(runs_a[0].key)), r1 = learned(hashes_a.at(runs_a[1].key));
  ASSERT_GE(r0.size(), 3u);
  ASSERT_EQ(r0.size(), r1.size());
  for (const auto& [name, hash] : r0) {
    EXPECT_NE(hash, r1.at(name)) << name << " is the same in replicates 0 and 1";
  }

  const auto hashes_b = sweep_hashes(tmp.path("b"));
  ASSERT_EQ(hashes_b.size(), 3u);
  const std::string& shared = runs_a[1].key;
  ASSERT_EQ(hashes_b.count(shared), 1u) << "replicate 1 of Randomness = 1.0 has another key";
  EXPECT_EQ(hashes_b.at(shared), hashes_a.at(shared)) << "one run, two sweeps, two results";
  for (const auto& [key, hashes] : hashes_b) {
    if (key != shared) {
      EXPECT_NE(learned(hashes), learned(hashes_a.at(shared)));
    }
  }
}

}  // namespace
}  // namespace ilgm::engine
