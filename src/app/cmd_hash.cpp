// `ilgm hash FILE...`: content hash of every dataset of HDF5 files, to compare runs bit for bit
// (across thread counts, shards, machines). Provenance (times, host, build) is left out.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <iostream>

#include "cli.hpp"
#include "commands.hpp"
#include "ilgm/core/error.hpp"
#include "ilgm/store/run_file.hpp"

namespace ilgm::app {
namespace {

/// The hash lines of one file. A file in a results folder (with its completion record beside it)
/// is checked against the record first, so damaged bytes are reported, not parsed. Any other
/// file is parsed in a child process: libhdf5 can crash on damaged metadata, and then only the
/// child dies and the file is reported by name.
std::string hash_lines(const std::string& file) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::path path = fs::absolute(file, ec);
  path = (ec ? fs::path(file) : path).lexically_normal();
  const std::string key = path.stem().string();
  // The run file of a results folder: <dir>/runs/<ab>/<key>.h5, or <dir>/runs/<key>.h5 in a
  // folder of the flat layout.
  for (const fs::path& dir : {path.parent_path().parent_path().parent_path(),
                              path.parent_path().parent_path()}) {
    if (path.extension() != ".h5" ||
        fs::path(engine::found_run_path(engine::run_file_path(dir.string(), key))) != path) {
      continue;
    }
    if (fs::exists(fs::symlink_status(
            engine::found_run_path(engine::run_record_path(dir.string(), key))))) {
      const engine::RunStatus status = engine::run_status(dir.string(), key);
      if (!status.complete()) throw InputError(status.reason);
    }
    break;
  }
  int fds[2];
  if (::pipe(fds) != 0) throw RunError(std::string("pipe: ") + std::strerror(errno));
  std::cout.flush();
  const pid_t child = ::fork();
  if (child < 0) throw RunError(std::string("fork: ") + std::strerror(errno));
  if (child == 0) {
    ::close(fds[0]);
    std::string out;
    int code = 0;
    try {
      for (const auto& [dataset, hash] : engine::dataset_hashes(file)) {
        out += hash + "  " + file + ':' + dataset + '\n';
      }
    } catch (const std::exception& e) {
      out = e.what();
      code = 3;
    }
    std::size_t done = 0;
    while (done < out.size()) {
      const ssize_t n = ::write(fds[1], out.data() + done, out.size() - done);
      if (n <= 0) ::_exit(4);
      done += static_cast<std::size_t>(n);
    }
    ::_exit(code);
  }
  ::close(fds[1]);
  std::string text;
  char buffer[65536];
  for (;;) {
    const ssize_t n = ::read(fds[0], buffer, sizeof buffer);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    text.append(buffer, static_cast<std::size_t>(n));
  }
  ::close(fds[0]);
  int raw = 0;
  while (::waitpid(child, &raw, 0) < 0 && errno == EINTR) {
  }
  if (WIFSIGNALED(raw)) {
    throw InputError(file + ": cannot be read: libhdf5 failed on its bytes (" +
                     ::strsignal(WTERMSIG(raw)) + "); the file is damaged");
  }
  if (!WIFEXITED(raw) || WEXITSTATUS(raw) != 0) {
    throw InputError(text.empty() ? file + ": cannot be read" : text);
  }
  return text;
}

}  // namespace

int cmd_hash(const Args& args) {
  std::vector<std::string> files;
  CommandLine line(
      "hash",
      "usage: ilgm hash FILE...\n"
      "Prints '<sha256>  <file>:<dataset>' for every dataset of each HDF5 file, and\n"
      "'<sha256>  <file>:<object>@attrs' for the attributes of each object, sorted by\n"
      "path. The hash covers datatype, shape and data bytes; /provenance and the\n"
      "root attribute 'sweep' are left out, so two runs are bit-identical exactly\n"
      "when their lines agree (e.g. diff <(ilgm hash a.h5 | cut -d' ' -f1) ...).\n"
      "A run file with a completion record beside it must match it; a damaged file\n"
      "is reported by name (exit status 2), never parsed.\n");
  line.add_positionals("FILE", files);
  if (!line.parse(args)) return 0;
  if (files.empty()) throw InputError("no file given (usage: ilgm hash FILE...)");
  for (const auto& file : files) std::cout << hash_lines(file);
  return 0;
}

}  // namespace ilgm::app
