// ilgm/core/safe_file.hpp — creating and replacing files in a directory that other users may
// write to (a results folder on a shared file system), without following a link planted there.
//
// The rules every file ilgm writes into a results folder follows:
// * It is written under a temporary name inside a PrivateDir (mode 0700, made by mkdtemp, so no
//   other user can plant a name in it), then renamed to its final name. rename(2) replaces a
//   symbolic link found at the final name; it never writes through it.
// * A file created outside a PrivateDir (a claim) is created with O_CREAT | O_EXCL | O_NOFOLLOW:
//   any name already there, a link too, makes the creation fail.
// * Files are read with O_NOFOLLOW: a link at a name ilgm reads is reported, not followed.
// Errors throw RunError naming the path and the errno text.
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace ilgm {

/// A process, as far as another process can tell whether it still runs: the host, the pid and
/// the pid's start time (clock ticks after boot, /proc/<pid>/stat field 22), so that a pid
/// reused by a later process is not taken for the one that wrote a claim.
struct ProcessId {
  std::string host;
  std::int64_t pid = 0;
  std::uint64_t start_ticks = 0;  ///< 0 when /proc does not tell
};
/// This process.
const ProcessId& this_process();
/// Whether `p` still runs: known only on this host (kUnknown elsewhere).
enum class Liveness { kAlive, kGone, kUnknown };
Liveness process_liveness(const ProcessId& p);
/// {"host":..,"pid":..,"start_ticks":..} and back (nullopt for text that is not that).
std::string process_json(const ProcessId& p);
std::optional<ProcessId> parse_process_json(std::string_view text);

/// Creates `path` with O_CREAT | O_EXCL | O_NOFOLLOW and writes `bytes` to it, fsynced when
/// `durable`. Throws RunError if the name exists (a link included) or the write fails (the
/// partial file is then removed).
void write_new_file(const std::string& path, std::string_view bytes, bool durable);
/// The whole content of a regular file, opened with O_NOFOLLOW; at most `limit` bytes (more is
/// an error). Throws RunError naming the path (a link: "is a symbolic link").
std::string read_small_file(const std::string& path, std::size_t limit = 1 << 20);
/// fsync(2) of a file or a directory, opened with O_NOFOLLOW. A directory that cannot be
/// fsynced (EINVAL on some file systems) is accepted.
void fsync_path(const std::string& path, bool directory);
/// rename(2) `from` to `to` (replacing a file or a link at `to`, never following it).
void rename_path(const std::string& from, const std::string& to);
/// lstat(2): a symbolic link at `path`.
bool is_symlink(const std::string& path);
/// Makes sure `path` is a directory, not a link to one: creates it (and its parents) when
/// missing; throws RunError for a link or a file there.
void ensure_real_directory(const std::string& path);

/// Size and SHA-256 (lower-case hex) of a regular file's bytes, read with O_NOFOLLOW in blocks.
struct FileDigest {
  std::uint64_t bytes = 0;
  std::string sha256;
};
FileDigest file_digest(const std::string& path);

/// A directory of this process's own inside `parent` (mode 0700, created by mkdtemp as
/// `.ilgm-tmp-<host>-<pid>-<start_ticks>-XXXXXX`, the host as the first 8 hex digits of its
/// SHA-256, holding a file `owner` with process_json(this_process())). Removed with its contents
/// on destruction. One left behind by a killed process is removed by
/// remove_stale_private_dirs(), which reads the owner from the name when the process was killed
/// before it wrote `owner` or while it removed the directory.
class PrivateDir {
 public:
  explicit PrivateDir(const std::string& parent);
  ~PrivateDir();
  PrivateDir(const PrivateDir&) = delete;
  PrivateDir& operator=(const PrivateDir&) = delete;
  const std::string& path() const { return path_; }
  /// `path()/name`.
  std::string file(const std::string& name) const;

 private:
  std::string path_;
};

/// Prefix of a PrivateDir's name.
inline constexpr const char* kPrivateDirPrefix = ".ilgm-tmp-";

/// Removes the PrivateDirs in `parent` whose owner (its `owner` file, else its name) is gone (on
/// this host), or, owned on another host or by no owner that can be read, last modified more
/// than `lease` ago. Returns how
/// many were removed. Best effort: never throws.
int remove_stale_private_dirs(const std::string& parent, std::chrono::seconds lease);

/// Writes `bytes` to `final_path` atomically: a new file in `private_dir` (a PrivateDir's path,
/// in the same file system), fsynced, renamed to `final_path`, and the final directory
/// fsynced. A link at `final_path` is replaced, never followed.
void publish_file(const std::string& private_dir, const std::string& final_path,
                  std::string_view bytes);

}  // namespace ilgm
