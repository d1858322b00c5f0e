// Private directories: named after their owner, so that one whose process was killed before it
// wrote its `owner` file (or while it removed the directory) is still known to be stale.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "ilgm/core/hash.hpp"
#include "ilgm/core/safe_file.hpp"

namespace ilgm {
namespace {

namespace fs = std::filesystem;

struct Scratch {
  fs::path dir;
  Scratch() {
    std::string templ = (fs::temp_directory_path() / "ilgm-private-dir-test-XXXXXX").string();
    dir = ::mkdtemp(templ.data());
  }
  ~Scratch() { fs::remove_all(dir); }
};

/// The pid of a process that has exited and been reaped.
pid_t gone_pid() {
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  int status = 0;
  ::waitpid(child, &status, 0);
  return child;
}

std::string host_tag(const std::string& host) { return sha256_hex(host).substr(0, 8); }

/// A directory as a process killed right after mkdtemp leaves it: the name, no `owner`.
fs::path ownerless(const fs::path& parent, const std::string& tag) {
  const fs::path d = parent / (std::string(kPrivateDirPrefix) + tag + "AbCdEf");
  fs::create_directory(d);
  return d;
}

TEST(PrivateDir, NameTellsItsOwnerAndTheOwnerFileToo) {
  Scratch s;
  std::string path;
  {
    PrivateDir d(s.dir.string());
    path = d.path();
    const ProcessId& me = this_process();
    const std::string name = fs::path(path).filename().string();
    const std::string expected = std::string(kPrivateDirPrefix) + host_tag(me.host) + "-" +
                                 std::to_string(me.pid) + "-" + std::to_string(me.start_ticks) +
                                 "-";
    EXPECT_EQ(name.rfind(expected, 0), 0u) << name;
    EXPECT_EQ(name.size(), expected.size() + 6) << name;
    EXPECT_TRUE(fs::exists(fs::path(path) / "owner"));
    struct stat st {};
    ASSERT_EQ(::stat(path.c_str(), &st), 0);
    EXPECT_EQ(st.st_mode & 0777, 0700u);
    EXPECT_EQ(remove_stale_private_dirs(s.dir.string(), std::chrono::seconds(0)), 0)
        << "its own directory is never stale";
  }
  EXPECT_FALSE(fs::exists(path));
}

TEST(PrivateDir, OwnerlessDirectoryOfAGoneProcessIsRemovedAtOnce) {
  Scratch s;
  const ProcessId& me = this_process();
  const fs::path gone = ownerless(s.dir, host_tag(me.host) + "-" + std::to_string(gone_pid()) + "-0-");
  const fs::path alive = ownerless(s.dir, host_tag(me.host) + "-" + std::to_string(me.pid) + "-" +
                                              std::to_string(me.start_ticks) + "-");
  EXPECT_EQ(remove_stale_private_dirs(s.dir.string(), std::chrono::hours(1)), 1);
  EXPECT_FALSE(fs::exists(gone));
  EXPECT_TRUE(fs::exists(alive)) << "a live owner's directory stays, owner file or not";
}

TEST(PrivateDir, OwnerlessDirectoryOfAnotherHostOrNoTagWaitsForTheLease) {
  Scratch s;
  const fs::path other = ownerless(s.dir, host_tag("some-other-host") + "-1-0-");
  const fs::path untagged = ownerless(s.dir, "");
  EXPECT_EQ(remove_stale_private_dirs(s.dir.string(), std::chrono::hours(1)), 0);
  EXPECT_TRUE(fs::exists(other));
  EXPECT_TRUE(fs::exists(untagged));
  // Older than the lease: removed, since no live owner can be known.
  const auto old = fs::file_time_type::clock::now() - std::chrono::hours(2);
  fs::last_write_time(other, old);
  fs::last_write_time(untagged, old);
  EXPECT_EQ(remove_stale_private_dirs(s.dir.string(), std::chrono::hours(1)), 2);
  EXPECT_FALSE(fs::exists(other));
  EXPECT_FALSE(fs::exists(untagged));
}

}  // namespace
}  // namespace ilgm
