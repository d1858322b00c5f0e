// manifest.json of a results directory; see ilgm/sweep/manifest.hpp.
#include "ilgm/sweep/manifest.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "ilgm/core/hash.hpp"
#include "ilgm/core/rng.hpp"
#include "ilgm/core/safe_file.hpp"
#include "ilgm/sweep/sweep.hpp"

namespace ilgm::engine {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using nlohmann::ordered_json;

constexpr const char* kFormat = "ilgm-manifest";
// 3: a run line holds its varied values, not its configuration (the base configuration is
// written once), and the invocations are in invocations.jsonl, so that a resume or a shard
// neither holds nor rewrites a list of every configuration. 2: every run with its
// configuration, invocations inside; still read. Version 1's keys derived from every key, so
// its runs cannot be resumed under today's keys.
constexpr int kFormatVersion = 3;
constexpr int kOldestReadable = 2;

/// A run's line: its key first, so that a reader finds the key without parsing the line.
ordered_json run_json(const RunId& run, const std::string* config_json) {
  ordered_json j;
  j["key"] = run.key;
  j["replicate"] = run.replicate;
  j["seed"] = run.seed;
  j["config_hash"] = run.config_hash;
  ordered_json varied = ordered_json::object();
  for (const auto& entry : run.varied) {
    const std::string& k = entry.first;  // clang 14 cannot capture a structured binding
    std::visit([&](const auto& x) { varied[k] = x; }, entry.second);
  }
  j["varied"] = std::move(varied);
  if (config_json) j["config"] = ordered_json::parse(*config_json);
  return j;
}

ordered_json invocation_json(const Invocation& i) {
  ordered_json j;
  j["command"] = i.command;
  j["cwd"] = i.cwd;
  j["ilgm_version"] = i.version;
  j["git_commit"] = i.git_commit;
  j["git_dirty"] = i.git_dirty;
  j["host"] = i.host;
  j["pid"] = i.pid;
  j["sweep_file"] = i.sweep_file;
  j["sweep_sha256"] = i.sweep_sha256;
  j["started"] = i.started;
  j["ended"] = i.ended;
  j["exit_status"] = i.exit_status;
  return j;
}

Invocation invocation_from_json(const json& j) {
  Invocation i;
  i.command = j.value("command", std::string());
  i.cwd = j.value("cwd", std::string());
  i.version = j.value("ilgm_version", std::string());
  i.git_commit = j.value("git_commit", std::string());
  i.git_dirty = j.value("git_dirty", -1);
  i.host = j.value("host", std::string());
  i.pid = j.value("pid", std::int64_t{0});
  i.sweep_file = j.value("sweep_file", std::string());
  i.sweep_sha256 = j.value("sweep_sha256", std::string());
  i.started = j.value("started", std::string());
  i.ended = j.value("ended", std::string());
  i.exit_status = j.value("exit_status", -1);
  return i;
}

bool same_invocation(const Invocation& a, const Invocation& b) {
  return a.host == b.host && a.pid == b.pid && a.started == b.started;
}

/// An advisory lock on <dir>/.manifest.lock for one read-check-write of the manifest: without
/// it, two shards starting together would each write the manifest they read plus their own
/// invocation, and one invocation would be lost. Where the file system has no locks (some NFS
/// mounts), it goes on without: the runs are the same either way, only an invocation may be
/// lost.
class ManifestLock {
 public:
  explicit ManifestLock(const fs::path& dir) {
    const std::string path = (dir / ".manifest.lock").string();
    fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_NOFOLLOW | O_CLOEXEC, 0644);
    if (fd_ < 0) return;
    while (::flock(fd_, LOCK_EX) != 0) {
      if (errno != EINTR) break;
    }
    // A line that says what the file is: an empty file in a results folder is taken for the
    // remains of a failed write. Best effort (on a full disk the lock works all the same).
    struct stat st {};
    if (::fstat(fd_, &st) == 0 && st.st_size == 0) {
      static constexpr char kNote[] =
          "lock file of manifest.json: ilgm run holds it while it reads and rewrites the manifest\n";
      [[maybe_unused]] const ssize_t n = ::write(fd_, kNote, sizeof kNote - 1);
    }
  }
  ~ManifestLock() {
    if (fd_ >= 0) ::close(fd_);  // closing releases the lock
  }
  ManifestLock(const ManifestLock&) = delete;
  ManifestLock& operator=(const ManifestLock&) = delete;

 private:
  int fd_ = -1;
};

/// Reads `path` line by line through one file descriptor, knowing each line's offset.
class LineReader {
 public:
  explicit LineReader(int fd) : fd_(fd) {}
  /// The next line without its '\n'; false at the end.
  bool next(std::string& line, std::uint64_t& offset) {
    line.clear();
    offset = position_;
    for (;;) {
      if (at_ == size_) {
        const ssize_t n = ::read(fd_, buffer_, sizeof buffer_);
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) throw std::system_error(errno, std::generic_category(), "read");
        if (n == 0) return !line.empty();
        at_ = 0;
        size_ = static_cast<std::size_t>(n);
      }
      const char* begin = buffer_ + at_;
      const void* nl = std::memchr(begin, '\n', size_ - at_);
      const std::size_t take = nl ? static_cast<const char*>(nl) - begin : size_ - at_;
      line.append(begin, take);
      at_ += take;
      position_ += take;
      if (nl) {
        ++at_;
        ++position_;
        return true;
      }
    }
  }

 private:
  int fd_;
  char buffer_[1 << 16];
  std::size_t at_ = 0, size_ = 0;
  std::uint64_t position_ = 0;
};

/// An open manifest, shared by the run tables read from it: a later rewrite of the file
/// (another shard) replaces its name, never these bytes.
struct OpenFile {
  explicit OpenFile(std::string p) : path(std::move(p)) {}
  ~OpenFile() {
    if (fd >= 0) ::close(fd);
  }
  OpenFile(const OpenFile&) = delete;
  OpenFile& operator=(const OpenFile&) = delete;
  std::string path;
  int fd = -1;

  /// The line that starts at `offset`.
  std::string line_at(std::uint64_t offset) const {
    std::string line;
    char buffer[8192];
    for (;;) {
      const ssize_t n =
          ::pread(fd, buffer, sizeof buffer, static_cast<off_t>(offset + line.size()));
      if (n < 0 && errno == EINTR) continue;
      if (n < 0)
        throw InputError(SourceLocation{path, 0, ""},
                         std::string("cannot read: ") + std::strerror(errno));
      const void* nl = std::memchr(buffer, '\n', static_cast<std::size_t>(n));
      if (nl) return line.append(buffer, static_cast<const char*>(nl) - buffer);
      if (n == 0) return line;
      line.append(buffer, static_cast<std::size_t>(n));
    }
  }
};

/// The text of a list item line: without its indentation and trailing comma.
std::string_view item_text(std::string_view line) {
  while (!line.empty() && line.front() == ' ') line.remove_prefix(1);
  if (!line.empty() && line.back() == ',') line.remove_suffix(1);
  return line;
}

/// The runs (or the earlier runs) of a manifest: each line's offset and key are kept; a run is
/// read from its line when it is asked for, and its configuration (the base configuration with
/// its varied values, or the line's own), key and seed are checked against each other then.
class ManifestRuns final : public RunTable::Source {
 public:
  /// `base_keys`: how many keys the base configuration's line holds.
  ManifestRuns(std::shared_ptr<const OpenFile> file, std::shared_ptr<const Config> base,
               std::size_t base_keys, std::uint64_t master_seed)
      : file_(std::move(file)),
        base_(std::move(base)),
        base_keys_(base_keys),
        master_seed_(master_seed) {}
  /// The next run: its line starts at `offset` (line number `line`) and holds `key`.
  void add(std::uint64_t offset, int line, std::uint64_t key) {
    if (offsets_.empty()) first_line_ = line;
    offsets_.push_back(offset);
    keys_.push_back(key);
  }

  std::size_t size() const override { return keys_.size(); }
  std::string key(std::size_t i) const override { return hex16(keys_[i]); }
  RunId id(std::size_t i) const override {
    const json j = parse(i);
    return read_id(j, i);
  }
  RunSpec run(std::size_t i) const override {
    const json j = parse(i);
    const SourceLocation where = at(i);
    RunSpec stored;
    static_cast<RunId&>(stored) = read_id(j, i);
    Config config;
    if (j.contains("config")) {
      config = config_from_json(j.at("config").dump(), where);
    } else if (base_) {
      config = *base_;
      for (const auto& [k, v] : stored.varied) set_value(config, k, v, where);
    } else {
      throw InputError(where, "run " + stored.key +
                                  " has no configuration (\"config\") and the "
                                  "manifest no base configuration (\"base_config\")");
    }
    RunSpec run = make_run(config, stored.replicate, master_seed_);
    if (run.key != stored.key || run.seed != stored.seed || run.config_hash != stored.config_hash) {
      const std::size_t stored_keys = j.contains("config") ? j.at("config").size() : base_keys_;
      const std::string why =
          stored_keys != config_keys().size()
              ? "the manifest was written by an ilgm with other configuration keys (" +
                    std::to_string(stored_keys) + " there, " +
                    std::to_string(config_keys().size()) +
                    " in this one): use a new --output directory, or rerun with that ilgm"
              : "the manifest was edited or damaged";
      throw InputError(where, "run " + stored.key +
                                  ": its configuration, replicate and master seed do not "
                                  "give its key, seed and configuration hash (" +
                                  why + ")");
    }
    run.varied = std::move(stored.varied);
    return run;
  }

 private:
  SourceLocation at(std::size_t i) const {
    return SourceLocation{file_->path, first_line_ + static_cast<int>(i), ""};  // a line each
  }
  json parse(std::size_t i) const {
    const json j = json::parse(item_text(file_->line_at(offsets_[i])), nullptr, false);
    if (!j.is_object()) throw InputError(at(i), "a run's line is not a JSON object");
    return j;
  }
  RunId read_id(const json& j, std::size_t i) const {
    const SourceLocation where = at(i);
    try {
      RunId id;
      id.key = j.at("key").get<std::string>();
      id.replicate = j.at("replicate").get<std::int64_t>();
      id.seed = j.at("seed").get<std::uint64_t>();
      id.config_hash = j.at("config_hash").get<std::uint64_t>();
      for (const auto& [name, x] : j.at("varied").items()) {
        const KeySpec* spec = find_key(name);
        if (spec == nullptr)
          throw InputError(SourceLocation{where.file, where.line, name},
                           "unknown varied key in run " + id.key);
        switch (spec->type) {
          case ValueType::Bool:
            id.varied[name] = x.get<bool>();
            break;
          case ValueType::Int:
            id.varied[name] = x.get<std::int64_t>();
            break;
          case ValueType::Real:
            id.varied[name] = x.get<double>();
            break;
          case ValueType::String:
            id.varied[name] = x.get<std::string>();
            break;
          case ValueType::RealList:
            id.varied[name] = x.get<std::vector<double>>();
            break;
        }
      }
      return id;
    } catch (const json::exception& e) {
      throw InputError(where, std::string("a run's line is incomplete: ") + e.what());
    }
  }

  std::shared_ptr<const OpenFile> file_;
  std::shared_ptr<const Config> base_;
  std::size_t base_keys_;
  std::uint64_t master_seed_;
  std::vector<std::uint64_t> offsets_, keys_;
  int first_line_ = 0;
};

void read_sweep_header(const json& s, Sweep& sweep) {
  sweep.name = s.at("name").get<std::string>();
  sweep.file = s.at("file").get<std::string>();
  sweep.base = s.at("base").get<std::string>();
  sweep.description = s.at("description").get<std::string>();
  sweep.master_seed = s.at("master_seed").get<std::uint64_t>();
  sweep.axes = s.at("axes").get<std::vector<std::string>>();
  const json& o = s.at("output");
  sweep.output.dir = o.at("dir").get<std::string>();
  sweep.output.enabled = o.at("enabled").get<bool>();
  sweep.output.write_weights = o.at("weights").get<bool>();
  sweep.output.compression = o.at("compression").get<int>();
  sweep.output.weights_compression = o.at("weights_compression").get<int>();
  // Manifests written before these fields were recorded have none: read as "".
  sweep.source_text = s.value("text", std::string());
  sweep.expanded = s.value("expanded", std::string());
}

ordered_json sweep_header(const Sweep& s) {
  ordered_json sweep;
  sweep["name"] = s.name;
  sweep["file"] = s.file;
  sweep["base"] = s.base;
  sweep["description"] = s.description;
  sweep["master_seed"] = s.master_seed;
  sweep["axes"] = s.axes;
  sweep["output"] = {{"dir", s.output.dir},
                     {"enabled", s.output.enabled},
                     {"weights", s.output.write_weights},
                     {"compression", s.output.compression},
                     {"weights_compression", s.output.weights_compression}};
  sweep["text"] = s.source_text;
  sweep["expanded"] = s.expanded;
  return sweep;
}

/// Writes a manifest's lines, a list item at a time (docs/SWEEPS.md "The manifest").
class ManifestWriter {
 public:
  ManifestWriter(std::ostream& out, const Sweep& sweep) : out_(out) {
    out_ << "{\n \"format\": \"" << kFormat << "\",\n \"format_version\": " << kFormatVersion
         << ",\n \"sweep\": " << sweep_header(sweep).dump()
         << ",\n \"base_config\": " << canonical_json(sweep.fixed)
         << ",\n \"run_count\": " << sweep.runs.size() << ",\n \"runs\": [";
    for (std::size_t i = 0; i < sweep.runs.size(); ++i)
      item(run_json(sweep.runs.id(i), nullptr).dump());
    out_ << "\n ],\n \"earlier_runs\": [";
    first_ = true;
  }
  void item(const std::string& text) {
    out_ << (first_ ? "\n  " : ",\n  ") << text;
    first_ = false;
  }
  void finish(std::size_t earlier_count) {
    out_ << "\n ],\n \"earlier_run_count\": " << earlier_count << "\n}\n";
  }

 private:
  std::ostream& out_;
  bool first_ = true;
};

std::string read_file_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in.is_open()) throw InputError(SourceLocation{path.string(), 0, ""}, "cannot open the file");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

/// An output that compares what is written with the file at `path` instead of writing it.
class ComparingBuffer final : public std::streambuf {
 public:
  explicit ComparingBuffer(const std::string& path) : in_(path, std::ios::binary) {
    same_ = bool(in_);
  }
  /// Whether everything written so far equals the file's start.
  bool same_so_far() const { return same_; }

 protected:
  std::streamsize xsputn(const char* s, std::streamsize n) override {
    if (same_) {
      buffer_.resize(static_cast<std::size_t>(n));
      in_.read(buffer_.data(), n);
      same_ = in_.gcount() == n && std::memcmp(buffer_.data(), s, static_cast<std::size_t>(n)) == 0;
    }
    return n;
  }
  int_type overflow(int_type c) override {
    if (c != traits_type::eof()) {
      const char ch = traits_type::to_char_type(c);
      xsputn(&ch, 1);
    }
    return traits_type::not_eof(c);
  }

 private:
  std::ifstream in_;
  std::vector<char> buffer_;
  bool same_ = true;
};

/// Through a file in a directory of this process's own, renamed into place: a link planted at
/// the final name is replaced, never written through.
void write_atomically(const fs::path& path, const std::string& text) {
  try {
    remove_stale_private_dirs(path.parent_path().string(), std::chrono::seconds(600));
    const PrivateDir workspace(path.parent_path().string());
    publish_file(workspace.path(), path.string(), text);
  } catch (const RunError& e) {
    throw InputError(SourceLocation{path.string(), 0, ""},
                     "cannot write " + path.filename().string() + ": " + e.what());
  }
}

/// Runs of one folder share the output settings, so that a reader never meets files with and
/// without weights (or chunked otherwise) side by side.
void refuse_changed_output(const fs::path& dir, const OutputSettings& before,
                           const OutputSettings& now) {
  auto refuse = [&](const char* key, const std::string& was, const std::string& is) {
    throw InputError("results directory '" + dir.string() + "' holds runs written with [output] " +
                     key + " = " + was + ", now it is " + is +
                     ": restore the value or choose another --output directory");
  };
  auto b = [](bool v) { return std::string(v ? "true" : "false"); };
  if (before.write_weights != now.write_weights) {
    refuse("weights", b(before.write_weights), b(now.write_weights));
  }
  if (before.compression != now.compression) {
    refuse("compression", std::to_string(before.compression), std::to_string(now.compression));
  }
  if (before.weights_compression != now.weights_compression) {
    refuse("weights_compression", std::to_string(before.weights_compression),
           std::to_string(now.weights_compression));
  }
}

/// A run keeps its key when only run options change, so a complete run file would be kept as
/// the result of options it was not made with: refuse, naming the first key that differs.
void refuse_changed_run_options(const fs::path& dir, const RunSpec& before, const RunSpec& now) {
  if (before.config_json == now.config_json) return;
  for (const auto& k : config_keys()) {
    const Value was = k.get(before.config), is = k.get(now.config);
    if (was == is) continue;
    throw InputError("results directory '" + dir.string() + "': run " + now.key + " was run with " +
                     k.name + " = " + format_value(was) + ", now it has " + format_value(is) +
                     " (a run option: the run keeps its key, so its finished file would stand "
                     "for the new value): restore the value or choose another --output directory");
  }
}

}  // namespace

std::filesystem::path manifest_path(const std::filesystem::path& dir) {
  return dir / "manifest.json";
}

std::filesystem::path invocations_path(const std::filesystem::path& dir) {
  return dir / "invocations.jsonl";
}

namespace {

/// `into` with the invocations of <dir>/invocations.jsonl: a line with the host, pid and start
/// of one already there replaces it (its end), any other is appended. A line that does not
/// parse (cut by a crash) is skipped.
void read_invocations(const fs::path& dir, std::vector<Invocation>& into) {
  const fs::path path = invocations_path(dir);
  std::error_code ec;
  if (!fs::exists(path, ec)) return;
  if (is_symlink(path.string()))
    throw InputError(SourceLocation{path.string(), 0, ""}, "is a symbolic link (never followed)");
  std::ifstream in(path, std::ios::binary);
  for (std::string line; std::getline(in, line);) {
    const json j = json::parse(line, nullptr, false);
    if (!j.is_object()) continue;
    const Invocation i = invocation_from_json(j);
    const auto it = std::find_if(into.begin(), into.end(),
                                 [&](const Invocation& x) { return same_invocation(x, i); });
    if (it != into.end())
      *it = i;
    else
      into.push_back(i);
  }
}

/// Appends `lines` to <dir>/invocations.jsonl (created if missing; a link there is refused),
/// after a newline if a crash left the last line unfinished.
void append_invocations(const fs::path& dir, const std::string& lines) {
  const std::string path = invocations_path(dir).string();
  const int fd = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CREAT | O_NOFOLLOW | O_CLOEXEC, 0644);
  auto fail = [&](int err) {
    throw InputError(SourceLocation{path, 0, ""},
                     std::string("cannot write invocations.jsonl: ") + std::strerror(err));
  };
  if (fd < 0) fail(errno);
  std::string text = lines;
  struct stat st {};
  char last = '\n';
  if (::fstat(fd, &st) == 0 && st.st_size > 0 && ::pread(fd, &last, 1, st.st_size - 1) == 1 &&
      last != '\n') {
    text.insert(text.begin(), '\n');
  }
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int err = errno;
      ::close(fd);
      fail(err);
    }
    done += static_cast<std::size_t>(n);
  }
  if (::close(fd) != 0) fail(errno);
}

}  // namespace

Manifest read_manifest(const std::filesystem::path& dir) {
  const fs::path path = manifest_path(dir);
  std::error_code ec;
  if (!fs::exists(path, ec))
    throw InputError(SourceLocation{path.string(), 0, ""},
                     "no manifest: the directory holds no sweep");
  if (is_symlink(path.string()))
    throw InputError(SourceLocation{path.string(), 0, ""}, "is a symbolic link (never followed)");
  auto file = std::make_shared<OpenFile>(path.string());
  file->fd = ::open(path.c_str(), O_RDONLY | O_NOFOLLOW | O_CLOEXEC);
  if (file->fd < 0) {
    throw InputError(SourceLocation{path.string(), 0, ""},
                     std::string("cannot open the manifest: ") + std::strerror(errno));
  }
  LineReader reader(file->fd);
  std::string line;
  std::uint64_t offset = 0;
  int number = 0;
  const auto fail = [&](const std::string& why) {
    throw InputError(SourceLocation{path.string(), number, ""}, why);
  };
  Manifest m;
  json fields = json::object();
  std::shared_ptr<ManifestRuns> lists[2];  // runs, earlier_runs
  std::shared_ptr<const Config> base;
  bool closed = false;
  try {
    while (!closed && reader.next(line, offset)) {
      ++number;
      if (number == 1) {
        if (line != "{") fail("not an ilgm manifest (a manifest's first line is '{')");
        continue;
      }
      if (line == "}") {
        closed = true;
        continue;
      }
      const std::size_t colon = line.find("\": ");
      if (line.rfind(" \"", 0) != 0 || colon == std::string::npos)
        fail("not laid out as ilgm writes a manifest (one field per line)");
      const std::string name = line.substr(2, colon - 2);
      const bool of_runs = name == "runs" || name == "earlier_runs";
      const bool one_line = line.back() != '[';
      if (one_line && !of_runs) {
        fields.update(json::parse("{" + std::string(item_text(line)) + "}"));
        continue;
      }
      if (one_line &&
          json::parse("{" + std::string(item_text(line)) + "}").at(name) != json::array())
        fail("not laid out as ilgm writes a manifest (one run per line)");
      // A list, one item per line (runs: an empty list may be on one line).
      std::shared_ptr<ManifestRuns> runs;
      if (of_runs) {
        if (fields.value("format", std::string()) != kFormat) fail("not an ilgm manifest");
        const int version = fields.value("format_version", 0);
        if (version < kOldestReadable || version > kFormatVersion) {
          fail("manifest format version " + std::to_string(version) +
               " is not supported (this ilgm reads versions " + std::to_string(kOldestReadable) +
               " to " + std::to_string(kFormatVersion) +
               "; version 1's run keys include the run options): use a new --output "
               "directory, or the ilgm that wrote it");
        }
        if (!fields.contains("sweep")) fail("the sweep's line comes after its runs");
        if (fields.contains("base_config") && !base) {
          base = std::make_shared<const Config>(config_from_json(
              fields.at("base_config").dump(), SourceLocation{path.string(), 0, "base_config"}));
        }
        runs = std::make_shared<ManifestRuns>(
            file, base, base ? fields.at("base_config").size() : 0,
            fields.at("sweep").at("master_seed").get<std::uint64_t>());
        lists[name == "runs" ? 0 : 1] = runs;
      }
      json items = json::array();
      for (; !one_line;) {
        if (!reader.next(line, offset))
          fail("the manifest is incomplete: the list '" + name + "' has no end");
        ++number;
        if (line == " ]" || line == " ],") break;
        const std::string_view text = item_text(line);
        if (!of_runs) {
          items.push_back(json::parse(text));
          continue;
        }
        // `{"key":"<16 hex digits>",...`: the key without parsing the line.
        constexpr std::string_view kPrefix = "{\"key\":\"";
        std::optional<std::uint64_t> key;
        if (text.rfind(kPrefix, 0) == 0 && text.size() > kPrefix.size() + 16)
          key = parse_hex16(text.substr(kPrefix.size(), 16));
        if (!key) fail("a run's line does not start with its key ({\"key\":\"<16 hex digits>\")");
        runs->add(offset, number, *key);
      }
      if (!of_runs) fields[name] = std::move(items);
    }
    if (!closed) fail("the manifest is incomplete (it ends before its closing '}')");
    if (fields.value("format", std::string()) != kFormat) fail("not an ilgm manifest");
    m.format_version = fields.at("format_version").get<int>();
    read_sweep_header(fields.at("sweep"), m.sweep);
    if (!lists[0] || !lists[1]) fail("the manifest is incomplete: no 'runs' or 'earlier_runs'");
    if (fields.contains("run_count") &&
        fields.at("run_count").get<std::size_t>() != lists[0]->size())
      fail("the manifest is incomplete: run_count is " + fields.at("run_count").dump() +
           ", it lists " + std::to_string(lists[0]->size()) + " runs");
    if (base) m.sweep.fixed = *base;
    m.sweep.runs = RunTable(lists[0]);
    m.earlier_runs = RunTable(lists[1]);
    if (fields.contains("invocations")) {
      for (const auto& i : fields.at("invocations"))
        m.invocations.push_back(invocation_from_json(i));
    }
  } catch (const json::exception& e) {
    fail(std::string("the manifest is incomplete or not valid JSON: ") + e.what());
  } catch (const std::system_error& e) {
    fail(std::string("cannot read the manifest: ") + e.what());
  }
  read_invocations(dir, m.invocations);
  return m;
}

void check_manifest_runs(const Manifest& m) {
  for (const RunTable* list : {&m.sweep.runs, &m.earlier_runs}) {
    for (std::size_t i = 0; i < list->size(); ++i) (void)(*list)[i];
  }
}

Manifest write_or_check_manifest(const std::filesystem::path& dir, const Sweep& sweep) {
  const fs::path path = manifest_path(dir);
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec)
    throw InputError(SourceLocation{dir.string(), 0, ""},
                     "cannot create the results directory: " + ec.message());
  const ManifestLock lock(dir);
  std::optional<Manifest> old;
  if (fs::exists(path, ec) || is_symlink(path.string())) {
    old = read_manifest(dir);
    if (old->sweep.name != sweep.name) {
      throw InputError("results directory '" + dir.string() + "' belongs to sweep '" +
                       old->sweep.name + "', not to sweep '" + sweep.name + "' (" + sweep.file +
                       "): choose another --output directory");
    }
    if (old->sweep.master_seed != sweep.master_seed) {
      throw InputError("results directory '" + dir.string() + "': sweep '" + sweep.name +
                       "' was run with master_seed " + std::to_string(old->sweep.master_seed) +
                       ", now it has " + std::to_string(sweep.master_seed) +
                       " (the runs would keep their keys but change their seeds): restore the "
                       "master seed or choose another --output directory");
    }
    if (old->sweep.output.enabled && sweep.output.enabled) {
      refuse_changed_output(dir, old->sweep.output, sweep.output);
    }
  }
  // The manifest's text, written to `out` a line at a time: the header and the sweep's runs,
  // then the old manifest's runs that the sweep no longer has (each with its configuration);
  // those it still has must have been made with its run options.
  const auto emit = [&](std::ostream& out) {
    ManifestWriter writer(out, sweep);
    std::size_t earlier = 0;
    if (old) {
      std::vector<std::pair<std::uint64_t, std::size_t>> current(sweep.runs.size());
      for (std::size_t i = 0; i < current.size(); ++i)
        current[i] = {*parse_hex16(sweep.runs.key(i)), i};
      std::sort(current.begin(), current.end());
      const bool same_base = old->format_version >= 3 &&
                             canonical_json(old->sweep.fixed) == canonical_json(sweep.fixed);
      for (const RunTable* list : {&old->sweep.runs, &old->earlier_runs}) {
        const bool by_base = list == &old->sweep.runs && same_base;
        for (std::size_t j = 0; j < list->size(); ++j) {
          const std::uint64_t key = *parse_hex16(list->key(j));
          const auto it =
              std::lower_bound(current.begin(), current.end(), std::make_pair(key, std::size_t{0}));
          if (it != current.end() && it->first == key) {
            // The base and the varied values give the configuration: equal, nothing to check.
            if (by_base && list->id(j).varied == sweep.runs.id(it->second).varied) continue;
            refuse_changed_run_options(dir, (*list)[j], sweep.runs[it->second]);
            continue;
          }
          const RunSpec run = (*list)[j];
          writer.item(run_json(run, &run.config_json).dump());
          ++earlier;
        }
      }
    }
    writer.finish(earlier);
  };
  // A resume of the same sweep writes nothing, and reads no run's line: when the header and
  // the sweep's runs are those of the old manifest, its runs are the sweep's and the rest of
  // it, the earlier runs (none of them in the sweep), stands as it is.
  bool unchanged = false;
  if (old) {
    ComparingBuffer compare(path.string());
    std::ostream out(&compare);
    const ManifestWriter head(out, sweep);
    out.flush();
    unchanged = compare.same_so_far();
  }
  if (!unchanged) {
    try {
      remove_stale_private_dirs(dir.string(), std::chrono::seconds(600));
      const PrivateDir workspace(dir.string());
      const std::string temp = workspace.file("manifest.json");
      {
        std::ofstream out(temp, std::ios::binary);
        if (!out) throw RunError(temp + ": cannot create");
        emit(out);
        out.close();
        if (!out) throw RunError(temp + ": cannot write: " + std::strerror(errno));
      }
      if (old && old->format_version < 3 && !old->invocations.empty()) {
        // Version 2 kept the invocations inside: they move to invocations.jsonl first.
        std::string lines;
        for (const auto& i : old->invocations) lines += invocation_json(i).dump() + "\n";
        write_atomically(invocations_path(dir), lines);
      }
      fsync_path(temp, false);
      rename_path(temp, path.string());
      fsync_path(dir.string(), true);
    } catch (const RunError& e) {
      throw InputError(SourceLocation{path.string(), 0, ""},
                       std::string("cannot write manifest.json: ") + e.what());
    }
  }
  if (!sweep.expanded.empty()) {
    const fs::path sweep_file = expanded_sweep_path(dir);
    std::error_code exists_ec;
    const bool same = fs::exists(sweep_file, exists_ec) && !is_symlink(sweep_file.string()) &&
                      read_file_text(sweep_file) == sweep.expanded;
    if (!same) write_atomically(sweep_file, sweep.expanded);
  }
  return unchanged ? std::move(*old) : read_manifest(dir);
}

void record_invocation(const std::filesystem::path& dir, const Invocation& invocation) {
  const ManifestLock lock(dir);
  const fs::path path = manifest_path(dir);
  std::error_code ec;
  if (!fs::exists(path, ec))
    throw InputError(SourceLocation{path.string(), 0, ""},
                     "no manifest: the directory holds no sweep");
  append_invocations(dir, invocation_json(invocation).dump() + "\n");
}

}  // namespace ilgm::engine
