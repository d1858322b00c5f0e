// The bytes of a few small real runs, pinned: every sweep tests/app/pinned/NAME.toml is run and
// the content hashes of its run files (those of `ilgm hash`: datasets and attributes, without
// /provenance and the root attribute `sweep`, the only content that differs between identical
// runs) must equal tests/app/pinned/NAME.txt line for line.
//
// The other tests compare runs with each other (threads, shards, resume); a change that moves
// every run alike — a seed derivation, a sign in a learning rule, a default, a column — passes
// them all and is caught here. When such a change is deliberate, regenerate the files with
//   scripts/update-pinned-hashes.sh [BUILD_DIR]
// and commit them with it (docs/EXECUTION.md, "Pinned results").
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "cli_support.hpp"
#include "ilgm/store/run_file.hpp"
#include "temp_dir.hpp"

namespace ilgm::engine {
namespace {

using namespace cli_test;

const fs::path kPinned = fs::path(ILGM_SOURCE_DIR) / "tests" / "app" / "pinned";

/// The lines of `path` that are not comments.
std::vector<std::string> expected_lines(const fs::path& path) {
  std::vector<std::string> lines;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) {
    if (!line.empty() && line[0] != '#') lines.push_back(line);
  }
  return lines;
}

/// `<hash>  <key>:<object>` for every hash of every run file in `dir`, in key order (the order
/// of the script's `runs/*/*.h5`) and, within a file, in `ilgm hash`'s order.
std::vector<std::string> actual_lines(const std::string& dir) {
  std::set<std::string> keys;
  for (const auto& e : fs::recursive_directory_iterator(fs::path(dir) / "runs")) {
    const std::string name = e.path().filename().string();
    if (name.size() > 3 && name.compare(name.size() - 3, 3, ".h5") == 0) {
      keys.insert(name.substr(0, name.size() - 3));
    }
  }
  std::vector<std::string> lines;
  for (const auto& key : keys) {
    for (const auto& [object, hash] : dataset_hashes(run_file_path(dir, key))) {
      lines.push_back(hash + "  " + key + ":" + object);
    }
  }
  return lines;
}

TEST(PinnedHashes, SmallRealRunsStoreExactlyThePinnedBytes) {
  std::vector<fs::path> sweeps;
  for (const auto& e : fs::directory_iterator(kPinned)) {
    if (e.path().extension() == ".toml") sweeps.push_back(e.path());
  }
  std::sort(sweeps.begin(), sweeps.end());
  ASSERT_GE(sweeps.size(), 1u) << "no pinned sweeps in " << kPinned;
  ilgm::test::TempDir tmp;
  for (const auto& sweep : sweeps) {
    const std::string name = sweep.stem().string();
    SCOPED_TRACE(name);
    const fs::path pinned = kPinned / (name + ".txt");
    ASSERT_TRUE(fs::exists(pinned)) << pinned << " is missing: run scripts/update-pinned-hashes.sh";
    const std::string out = tmp.path(name);
    const Result r = run_ilgm({"run", sweep.string(), "--output", out, "--threads", "2", "--no-index"});
    ASSERT_EQ(r.status, 0) << r.output;
    const std::vector<std::string> expected = expected_lines(pinned), actual = actual_lines(out);
    ASSERT_GT(expected.size(), 10u) << pinned;
    if (actual == expected) continue;
    // Name what changed, not only that something did.
    std::ostringstream diff;
    const std::set<std::string> e(expected.begin(), expected.end()), a(actual.begin(), actual.end());
    for (const auto& line : expected) {
      if (a.count(line) == 0) diff << "- " << line << '\n';
    }
    for (const auto& line : actual) {
      if (e.count(line) == 0) diff << "+ " << line << '\n';
    }
    ADD_FAILURE() << "the runs of " << sweep << " differ from " << pinned << " (- pinned, + now):\n"
                  << diff.str()
                  << "If the change is deliberate, run scripts/update-pinned-hashes.sh and commit "
                     "the new hashes with it.";
  }
}

}  // namespace
}  // namespace ilgm::engine
