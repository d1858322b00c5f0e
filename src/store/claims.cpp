#include "ilgm/store/claims.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "ilgm/core/error.hpp"
#include "ilgm/store/run_file.hpp"

namespace ilgm::engine {
namespace fs = std::filesystem;

namespace {

struct Observed {
  ClaimInfo info;
  dev_t dev = 0;
  ino_t ino = 0;
};

/// Reads the claim at `path`: nullopt if there is none. A symbolic link there is no claim of
/// anyone's; it is reported as a stale, unreadable claim, so that it is taken over (renamed
/// aside, never followed).
std::optional<Observed> observe(const std::string& path, std::chrono::seconds lease) {
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) return std::nullopt;
  Observed o;
  o.dev = st.st_dev;
  o.ino = st.st_ino;
  const auto age = std::chrono::system_clock::now() -
                   std::chrono::system_clock::from_time_t(st.st_mtim.tv_sec);
  const bool old = age > lease;
  if (S_ISLNK(st.st_mode) || !S_ISREG(st.st_mode)) {
    o.info.stale = true;
    return o;
  }
  try {
    const auto j = nlohmann::json::parse(read_small_file(path, 4096), nullptr, false);
    if (j.is_object() && j.contains("owner")) {
      o.info.owner = parse_process_json(j["owner"].dump());
      o.info.since = j.value("since", std::string());
    }
  } catch (const std::exception&) {  // vanished or replaced meanwhile: judged by its age
  }
  if (!o.info.owner) {
    o.info.stale = true;  // claims appear whole (RunClaim::acquire): this one is damaged
  } else {
    switch (process_liveness(*o.info.owner)) {
      case Liveness::kAlive: o.info.stale = false; break;
      case Liveness::kGone: o.info.stale = true; break;
      case Liveness::kUnknown: o.info.stale = old; break;
    }
  }
  return o;
}

/// Moves the claim at `path` judged stale (`seen`) aside and removes it. Another process may
/// have taken it over and claimed the run since, so what was moved is checked; someone else's
/// claim is put back. False when the claim had gone already.
bool remove_judged(const std::string& path, const Observed& seen) {
  static std::atomic<std::uint64_t> counter{0};
  const std::string aside =
      path + ".stale." + std::to_string(this_process().pid) + "." + std::to_string(++counter);
  if (std::rename(path.c_str(), aside.c_str()) != 0) {
    if (errno == ENOENT) return false;
    throw RunError(path + ": cannot take over a stale claim: " + std::strerror(errno));
  }
  struct stat st {};
  const bool judged =
      ::lstat(aside.c_str(), &st) == 0 && st.st_dev == seen.dev && st.st_ino == seen.ino;
  if (!judged) {
    // link() does not replace a claim made in the meantime: then that one stands, and the
    // claimant of the one moved finds at publication that it lost it.
    (void)::link(aside.c_str(), path.c_str());
  }
  ::unlink(aside.c_str());
  return true;
}

std::string claim_text() {
  nlohmann::json j;
  j["owner"] = nlohmann::json::parse(process_json(this_process()));
  j["since"] = iso8601_utc(std::chrono::system_clock::now());
  return j.dump() + "\n";
}

}  // namespace

std::string run_claim_path(const std::string& results_dir, const std::string& key) {
  return (fs::path(run_dir(results_dir, key)) / (key + ".claim")).string();
}

std::string ClaimInfo::describe() const {
  std::string who = owner ? "pid " + std::to_string(owner->pid) + " on host " + owner->host
                          : std::string("an unreadable claim");
  if (stale) return "stale claim (" + who + ", no longer running)";
  return "held by " + who + (since.empty() ? "" : " since " + since);
}

std::optional<ClaimInfo> read_claim(const std::string& results_dir, const std::string& key,
                                    std::chrono::seconds lease) {
  auto o = observe(found_run_path(run_claim_path(results_dir, key)), lease);
  if (!o) return std::nullopt;
  return o->info;
}

bool remove_stale_claim(const std::string& results_dir, const std::string& key,
                        std::chrono::seconds lease) {
  const std::string path = found_run_path(run_claim_path(results_dir, key));
  const auto seen = observe(path, lease);
  return seen && seen->info.stale && remove_judged(path, *seen);
}

RunClaim::RunClaim(std::string path, int fd) : path_(std::move(path)), fd_(fd) {
  struct stat st {};
  if (::fstat(fd_, &st) == 0) {
    dev_ = st.st_dev;
    ino_ = st.st_ino;
  }
}

RunClaim::~RunClaim() { release(); }

std::variant<std::unique_ptr<RunClaim>, ClaimInfo> RunClaim::acquire(const std::string& results_dir,
                                                                     const std::string& key,
                                                                     std::chrono::seconds lease) {
  const std::string path = run_claim_path(results_dir, key);
  const std::string text = claim_text();
  // Each round either creates the claim, finds a live one, or removes a stale one; a few rounds
  // cover the races of several processes taking over the same stale claim.
  // The claim is written whole in this process's private directory and then linked to its
  // name: link(2) fails if the name exists (a link there too) and is atomic on NFS, and no
  // process ever sees a claim half-written, so a claim that does not parse is stale.
  const std::string temp =
      (fs::path(run_workspace(results_dir)) / (key + ".claim")).string();
  ensure_run_dir(run_dir(results_dir, key));
  ::unlink(temp.c_str());
  write_new_file(temp, text, false);
  const int fd = ::open(temp.c_str(), O_RDONLY | O_NOFOLLOW | O_CLOEXEC);
  if (fd < 0) {
    const int err = errno;
    ::unlink(temp.c_str());
    throw RunError(temp + ": cannot open the claim: " + std::strerror(err));
  }
  std::unique_ptr<RunClaim> mine(new RunClaim(path, fd));
  struct Unlink {
    const std::string& p;
    ~Unlink() { ::unlink(p.c_str()); }
  } remove_temp{temp};
  for (int round = 0; round < 8; ++round) {
    if (::link(temp.c_str(), path.c_str()) == 0) return mine;
    if (errno != EEXIST) {
      const int err = errno;
      mine->abandon();
      throw RunError(path + ": cannot create the claim: " + std::strerror(err));
    }
    const auto seen = observe(path, lease);
    if (!seen) continue;  // released meanwhile
    if (!seen->info.stale) {
      mine->abandon();
      return seen->info;
    }
    remove_judged(path, *seen);  // taken over: the next round claims the run
  }
  mine->abandon();
  const auto seen = observe(path, lease);
  if (seen) return seen->info;
  throw RunError(path + ": the claim keeps changing hands; try again");
}

bool RunClaim::held() const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (fd_ < 0) return false;
  struct stat st {};
  return ::lstat(path_.c_str(), &st) == 0 && st.st_dev == dev_ && st.st_ino == ino_;
}

void RunClaim::renew() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (fd_ >= 0) (void)::futimens(fd_, nullptr);
}

void RunClaim::abandon() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

void RunClaim::release() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (fd_ < 0) return;
  struct stat st {};
  if (::lstat(path_.c_str(), &st) == 0 && st.st_dev == dev_ && st.st_ino == ino_) {
    ::unlink(path_.c_str());
  }
  ::close(fd_);
  fd_ = -1;
}

}  // namespace ilgm::engine
