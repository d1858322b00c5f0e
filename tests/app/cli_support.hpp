// tests/app/cli_support.hpp — running the built `ilgm` program from a test: in the foreground
// with its output captured, in the background for signals, and the content hashes of a sweep's
// run files for bit-for-bit comparisons.
#pragma once

#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "ilgm/store/run_file.hpp"
#include "ilgm/sweep/manifest.hpp"

namespace ilgm::engine::cli_test {

namespace fs = std::filesystem;
inline const std::string kIlgm = std::string(ILGM_BINARY_DIR) + "/src/app/ilgm";

struct Result {
  int status = -1;  ///< exit code, or 128 + signal
  std::string output;
};

/// Runs the program with `args`, stdout and stderr captured together.
inline Result run_ilgm(const std::vector<std::string>& args) {
  std::string command = kIlgm;
  for (const auto& a : args) command += " '" + a + "'";
  command += " 2>&1";
  Result r;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return r;
  char buffer[4096];
  while (std::fgets(buffer, sizeof buffer, pipe) != nullptr) r.output += buffer;
  const int raw = pclose(pipe);
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : 128 + WTERMSIG(raw);
  return r;
}

/// Starts the program in the background (output to `log`), returns its pid.
inline pid_t spawn_ilgm(const std::vector<std::string>& args, const std::string& log) {
  const pid_t pid = fork();
  if (pid == 0) {
    FILE* out = std::freopen(log.c_str(), "w", stdout);
    (void)out;
    dup2(fileno(stdout), STDERR_FILENO);
    std::vector<char*> argv{const_cast<char*>(kIlgm.c_str())};
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(kIlgm.c_str(), argv.data());
    _exit(127);
  }
  return pid;
}

/// Files of `dir` and its subfolders whose names end exactly in `suffix`; for a `runs/` folder,
/// those of the run subfolders (and of the flat layout), not those of private directories.
inline int count_files(const std::string& dir, const std::string& suffix) {
  int n = 0;
  std::error_code ec;
  if (!fs::exists(dir, ec)) return 0;
  for (fs::recursive_directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.rfind(kPrivateDirPrefix, 0) == 0) it.disable_recursion_pending();
    if (name.size() >= suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0) ++n;
  }
  return n;
}

/// Private directories (ilgm/core/safe_file.hpp) in `dir`.
inline int count_private_dirs(const std::string& dir) {
  int n = 0;
  if (!std::filesystem::exists(dir)) return 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (e.path().filename().string().rfind(kPrivateDirPrefix, 0) == 0) ++n;
  }
  return n;
}

/// Polls `done` every 2 ms until it is true or `timeout` has passed; returns the last value.
inline bool wait_for(const std::function<bool()>& done, std::chrono::seconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!done()) {
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return true;
}

/// The whole text of a file ("" if it cannot be read).
inline std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

/// dataset hashes of every run file of the sweep in `dir`, by run key (empty for a missing file).
inline std::map<std::string, std::map<std::string, std::string>> sweep_hashes(const std::string& dir) {
  std::map<std::string, std::map<std::string, std::string>> all;
  for (const auto& run : read_manifest(dir).sweep.runs) {
    const std::string path = found_run_path(run_file_path(dir, run.key));
    all[run.key] = fs::exists(path) ? dataset_hashes(path) : std::map<std::string, std::string>{};
  }
  return all;
}

/// What identifies one file on disk and its last write: a file replaced by a rename (as a rerun
/// publishes its result) gets another inode, one written in place another mtime.
struct FileStamp {
  ino_t inode = 0;
  std::int64_t mtime_ns = 0;
  std::string bytes;
  bool operator==(const FileStamp& o) const {
    return inode == o.inode && mtime_ns == o.mtime_ns && bytes == o.bytes;
  }
};

inline FileStamp stamp_of(const std::string& path) {
  FileStamp s;
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return s;
  s.inode = st.st_ino;
  s.mtime_ns = std::int64_t(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec;
  s.bytes = read_text(path);
  return s;
}

}  // namespace ilgm::engine::cli_test
