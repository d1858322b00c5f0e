#include "ilgm/core/safe_file.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include <nlohmann/json.hpp>

#include "ilgm/core/error.hpp"
#include "ilgm/core/hash.hpp"

namespace ilgm {
namespace fs = std::filesystem;

namespace {

[[noreturn]] void fail(const std::string& path, const std::string& what, int err) {
  throw RunError(path + ": " + what + ": " + std::strerror(err));
}

/// From /proc/<pid>/stat: the state (field 3) and the start time (field 22); {0, 0} if it
/// cannot be read. The command (field 2) is in parentheses and may hold spaces, so fields are
/// counted after its closing parenthesis.
struct ProcStat {
  char state = 0;
  std::uint64_t start_ticks = 0;
};
ProcStat proc_stat(std::int64_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto close = text.rfind(')');
  ProcStat st;
  if (close == std::string::npos) return st;
  std::istringstream rest(text.substr(close + 1));
  std::string field;
  for (int i = 3; i <= 22 && rest >> field; ++i) {
    if (i == 3) st.state = field.empty() ? 0 : field[0];
    if (i == 22) st.start_ticks = std::strtoull(field.c_str(), nullptr, 10);
  }
  return st;
}

int open_nofollow(const std::string& path, int flags) {
  int fd;
  do {
    fd = ::open(path.c_str(), flags | O_NOFOLLOW | O_CLOEXEC, 0666);  // mode: with O_CREAT, less the umask
  } while (fd < 0 && errno == EINTR);
  return fd;
}

std::string open_error(const std::string& path, int err) {
  return err == ELOOP ? path + ": is a symbolic link (never followed)"
                      : path + ": cannot open: " + std::strerror(err);
}

/// Opens a regular file to read, O_NOFOLLOW; throws RunError naming it.
int open_regular(const std::string& path) {
  const int fd = open_nofollow(path, O_RDONLY | O_NONBLOCK);
  if (fd < 0) throw RunError(open_error(path, errno));
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(fd);
    throw RunError(path + ": not a regular file");
  }
  return fd;
}

/// Reads `fd` to its end in blocks, giving each to `take`; closes it, also on a throw.
template <class F>
void read_blocks(int fd, const std::string& path, std::size_t block, F take) {
  std::vector<char> buf(block);
  try {
    for (;;) {
      const ssize_t n = ::read(fd, buf.data(), buf.size());
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) fail(path, "cannot read", errno);
      if (n == 0) break;
      take(buf.data(), static_cast<std::size_t>(n));
    }
  } catch (...) {
    ::close(fd);
    throw;
  }
  ::close(fd);
}


void write_all(int fd, const std::string& path, std::string_view bytes) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) fail(path, "cannot write", n < 0 ? errno : EIO);
    done += static_cast<std::size_t>(n);
  }
}

}  // namespace

const ProcessId& this_process() {
  static const ProcessId self = [] {
    ProcessId p;
    std::array<char, 256> host{};
    if (::gethostname(host.data(), host.size() - 1) != 0) std::strcpy(host.data(), "unknown");
    p.host = host.data();
    p.pid = ::getpid();
    p.start_ticks = proc_stat(p.pid).start_ticks;
    return p;
  }();
  return self;
}

Liveness process_liveness(const ProcessId& p) {
  if (p.host != this_process().host) return Liveness::kUnknown;
  if (p.pid <= 0) return Liveness::kGone;
  if (::kill(static_cast<pid_t>(p.pid), 0) != 0 && errno == ESRCH) return Liveness::kGone;
  // The pid exists; it is the claimant only if it started when the claimant did, and it no
  // longer runs once it is a zombie (killed, not yet reaped by its parent).
  const ProcStat now = proc_stat(p.pid);
  if (now.state == 'Z' || now.state == 'X') return Liveness::kGone;
  if (p.start_ticks != 0 && now.start_ticks != 0 && now.start_ticks != p.start_ticks) {
    return Liveness::kGone;
  }
  return Liveness::kAlive;
}

std::string process_json(const ProcessId& p) {
  return nlohmann::json{{"host", p.host}, {"pid", p.pid}, {"start_ticks", p.start_ticks}}.dump();
}

std::optional<ProcessId> parse_process_json(std::string_view text) {
  const auto j = nlohmann::json::parse(text, nullptr, false);
  if (!j.is_object()) return std::nullopt;
  const auto host = j.find("host"), pid = j.find("pid"), start = j.find("start_ticks");
  if (host == j.end() || pid == j.end() || start == j.end() || !host->is_string() ||
      !pid->is_number_integer() || !start->is_number_unsigned()) {
    return std::nullopt;
  }
  return ProcessId{host->get<std::string>(), pid->get<std::int64_t>(),
                   start->get<std::uint64_t>()};
}

void write_new_file(const std::string& path, std::string_view bytes, bool durable) {
  const int fd = open_nofollow(path, O_WRONLY | O_CREAT | O_EXCL);
  if (fd < 0) {
    fail(path, "cannot create", errno);
  }
  try {
    write_all(fd, path, bytes);
    if (durable && ::fsync(fd) != 0) fail(path, "fsync failed", errno);
  } catch (...) {
    ::close(fd);
    ::unlink(path.c_str());
    throw;
  }
  if (::close(fd) != 0) {
    const int err = errno;
    ::unlink(path.c_str());
    fail(path, "cannot write", err);
  }
}

std::string read_small_file(const std::string& path, std::size_t limit) {
  std::string out;
  read_blocks(open_regular(path), path, 8192, [&](const char* data, std::size_t n) {
    out.append(data, n);
    if (out.size() > limit) throw RunError(path + ": larger than " + std::to_string(limit) + " bytes");
  });
  return out;
}

void fsync_path(const std::string& path, bool directory) {
  const int fd = open_nofollow(path, directory ? (O_RDONLY | O_DIRECTORY) : O_RDONLY);
  if (fd < 0) throw RunError(open_error(path, errno) + " (for fsync)");
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (rc != 0 && !(directory && err == EINVAL)) fail(path, "fsync failed", err);
}

void rename_path(const std::string& from, const std::string& to) {
  if (std::rename(from.c_str(), to.c_str()) != 0) {
    fail(from, "cannot rename to " + to, errno);
  }
}

bool is_symlink(const std::string& path) {
  struct stat st {};
  return ::lstat(path.c_str(), &st) == 0 && S_ISLNK(st.st_mode);
}

void ensure_real_directory(const std::string& path) {
  struct stat st {};
  if (::lstat(path.c_str(), &st) == 0) {
    if (S_ISLNK(st.st_mode)) throw RunError(path + ": is a symbolic link (never followed)");
    if (!S_ISDIR(st.st_mode)) throw RunError(path + ": exists and is not a directory");
    return;
  }
  std::error_code ec;
  fs::create_directories(path, ec);
  if (ec) throw RunError(path + ": cannot create directory: " + ec.message());
  if (is_symlink(path)) throw RunError(path + ": is a symbolic link (never followed)");
}

FileDigest file_digest(const std::string& path) {
  Sha256 sha;
  FileDigest d;
  read_blocks(open_regular(path), path, 1 << 20, [&](const char* data, std::size_t n) {
    sha.update(data, n);
    d.bytes += n;
  });
  const auto digest = sha.finish();
  d.sha256 = to_hex(digest.data(), digest.size());
  return d;
}

namespace {

/// Removes a private directory with the `owner` file last, so that a process killed while it
/// removes one leaves a directory that still names its (gone) owner, and is removed later.
/// remove_all removes links themselves, never what they point to.
bool remove_private_dir(const fs::path& dir) {
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    if (it->path().filename() == "owner") continue;
    std::error_code e2;
    fs::remove_all(it->path(), e2);
  }
  fs::remove(dir / "owner", ec);
  return fs::remove(dir, ec) && !ec;
}

/// "<host>-<pid>-<start_ticks>-" of `p`, the host as the first 8 hex digits of its SHA-256 (a
/// fixed alphabet, whatever the host's name): the owner as a private directory's name tells it.
std::string owner_tag(const ProcessId& p) {
  return sha256_hex(p.host).substr(0, 8) + "-" + std::to_string(p.pid) + "-" +
         std::to_string(p.start_ticks) + "-";
}

/// The owner that a private directory's name tells (owner_tag), for a directory without a
/// readable `owner` file: one whose process was killed between making it and writing the file,
/// or while removing it. Its host is known only if it is this one (else process_liveness says
/// kUnknown). nullopt for another name.
std::optional<ProcessId> owner_from_name(const std::string& name) {
  const std::string tag = name.substr(std::min(name.size(), std::strlen(kPrivateDirPrefix)));
  const auto a = tag.find('-'), b = tag.find('-', a + 1), c = tag.find('-', b + 1);
  if (a != 8 || b == std::string::npos || c == std::string::npos) return std::nullopt;
  ProcessId p;
  const std::string host_hash = tag.substr(0, 8);
  p.host = host_hash == sha256_hex(this_process().host).substr(0, 8) ? this_process().host
                                                                      : "host#" + host_hash;
  try {
    p.pid = std::stoll(tag.substr(a + 1, b - a - 1));
    p.start_ticks = std::stoull(tag.substr(b + 1, c - b - 1));
  } catch (const std::exception&) {
    return std::nullopt;
  }
  return p;
}

}  // namespace

PrivateDir::PrivateDir(const std::string& parent) {
  std::string templ = (fs::path(parent) / (std::string(kPrivateDirPrefix) +
                                           owner_tag(this_process()) + "XXXXXX"))
                          .string();
  if (::mkdtemp(templ.data()) == nullptr) fail(parent, "cannot create a private directory", errno);
  path_ = templ;
  try {
    write_new_file(file("owner"), process_json(this_process()), false);
  } catch (...) {
    remove_private_dir(path_);
    throw;
  }
}


PrivateDir::~PrivateDir() { remove_private_dir(path_); }

std::string PrivateDir::file(const std::string& name) const {
  return (fs::path(path_) / name).string();
}

int remove_stale_private_dirs(const std::string& parent, std::chrono::seconds lease) {
  int removed = 0;
  std::error_code ec;
  fs::directory_iterator it(parent, ec), end;
  for (; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.rfind(kPrivateDirPrefix, 0) != 0) continue;
    std::error_code e2;
    if (!it->is_directory(e2) || it->is_symlink(e2)) continue;
    bool stale = false;
    std::optional<ProcessId> owner;
    try {
      owner = parse_process_json(read_small_file((it->path() / "owner").string(), 4096));
    } catch (const std::exception&) {
    }
    if (!owner) owner = owner_from_name(name);
    const Liveness live = owner ? process_liveness(*owner) : Liveness::kUnknown;
    if (live == Liveness::kGone) {
      stale = true;
    } else if (live == Liveness::kUnknown) {
      const auto mtime = fs::last_write_time(it->path(), e2);
      stale = !e2 && fs::file_time_type::clock::now() - mtime > lease;
    }
    if (owner && owner->host == this_process().host && owner->pid == this_process().pid &&
        owner->start_ticks == this_process().start_ticks) {
      stale = false;  // one of this process's own
    }
    if (stale && remove_private_dir(it->path())) ++removed;
  }
  return removed;
}

void publish_file(const std::string& private_dir, const std::string& final_path,
                  std::string_view bytes) {
  static std::atomic<std::uint64_t> counter{0};
  const std::string temp = (fs::path(private_dir) / (fs::path(final_path).filename().string() +
                                                     "." + std::to_string(++counter)))
                               .string();
  write_new_file(temp, bytes, true);
  try {
    rename_path(temp, final_path);
  } catch (...) {
    ::unlink(temp.c_str());
    throw;
  }
  fsync_path(fs::path(final_path).parent_path().empty()
                 ? std::string(".")
                 : fs::path(final_path).parent_path().string(),
             true);
}

}  // namespace ilgm
