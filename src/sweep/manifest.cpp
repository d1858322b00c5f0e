// manifest.json of a results directory; see ilgm/sweep/manifest.hpp.
#include "ilgm/sweep/manifest.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <map>
#include <set>
#include <sstream>

#include "ilgm/core/hash.hpp"
#include "ilgm/core/safe_file.hpp"
#include "ilgm/core/rng.hpp"
#include "ilgm/sweep/sweep.hpp"

namespace ilgm::engine {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using nlohmann::ordered_json;

constexpr const char* kFormat = "ilgm-manifest";
// 2: run keys and seeds derive from the Science keys only (identity_json); version 1's from
// every key, so its runs cannot be resumed under today's keys.
constexpr int kFormatVersion = 2;

ordered_json run_json(const RunSpec& run) {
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
  j["config"] = ordered_json::parse(run.config_json);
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

/// The manifest text: the sweep pretty-printed, one run per line (greppable by key).
std::string manifest_text(const Manifest& m) {
  const Sweep& s = m.sweep;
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
  std::ostringstream out;
  out << "{\n \"format\": \"" << kFormat << "\",\n \"format_version\": " << kFormatVersion
      << ",\n \"sweep\": " << sweep.dump() << ",\n \"invocations\": [";
  for (std::size_t i = 0; i < m.invocations.size(); ++i)
    out << (i ? ",\n  " : "\n  ") << invocation_json(m.invocations[i]).dump();
  out << (m.invocations.empty() ? "]" : "\n ]") << ",\n \"run_count\": " << s.runs.size()
      << ",\n \"earlier_run_count\": " << m.earlier_runs.size() << ",\n";
  auto list = [&out](const char* name, const std::vector<RunSpec>& runs, bool last) {
    out << " \"" << name << "\": [";
    for (std::size_t i = 0; i < runs.size(); ++i)
      out << (i ? ",\n  " : "\n  ") << run_json(runs[i]).dump();
    out << (runs.empty() ? "]" : "\n ]") << (last ? "\n" : ",\n");
  };
  list("runs", s.runs, false);
  list("earlier_runs", m.earlier_runs, true);
  out << "}\n";
  return out.str();
}

std::string read_file_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in.is_open())
    throw InputError(SourceLocation{path.string(), 0, ""}, "cannot open the manifest");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

RunSpec run_from_json(const json& j, std::uint64_t master_seed, const SourceLocation& where) {
  const Config config = config_from_json(j.at("config").dump(), where);
  RunSpec run = make_run(config, j.at("replicate").get<std::int64_t>(), master_seed);
  const std::string key = j.at("key").get<std::string>();
  if (run.key != key || run.seed != j.at("seed").get<std::uint64_t>()) {
    const std::size_t stored_keys = j.at("config").size();
    const std::string why =
        stored_keys != config_keys().size()
            ? "the manifest was written by an ilgm with other configuration keys (" +
                  std::to_string(stored_keys) + " there, " +
                  std::to_string(config_keys().size()) +
                  " in this one): use a new --output directory, or rerun with that ilgm"
            : "the manifest was edited or damaged";
    throw InputError(where, "run " + key +
                                ": its configuration, replicate and master seed do not "
                                "give its key and seed (" + why + ")");
  }
  for (const auto& [name, x] : j.at("varied").items()) {
    const KeySpec* spec = find_key(name);
    if (spec == nullptr)
      throw InputError(SourceLocation{where.file, 0, name}, "unknown varied key in run " + key);
    switch (spec->type) {
      case ValueType::Bool:
        run.varied[name] = x.get<bool>();
        break;
      case ValueType::Int:
        run.varied[name] = x.get<std::int64_t>();
        break;
      case ValueType::Real:
        run.varied[name] = x.get<double>();
        break;
      case ValueType::String:
        run.varied[name] = x.get<std::string>();
        break;
      case ValueType::RealList:
        run.varied[name] = x.get<std::vector<double>>();
        break;
    }
  }
  return run;
}

/// Through a file in a directory of this process's own, renamed into place: a link planted at
/// manifest.json is replaced, never written through.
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

Manifest read_manifest(const std::filesystem::path& dir) {
  const fs::path path = manifest_path(dir);
  const SourceLocation where{path.string(), 0, ""};
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(where, "no manifest: the directory holds no sweep");
  if (is_symlink(path.string())) throw InputError(where, "is a symbolic link (never followed)");
  json j;
  try {
    j = json::parse(read_file_text(path));
  } catch (const json::exception& e) {
    throw InputError(where, std::string("the manifest is not valid JSON: ") + e.what());
  }
  try {
    if (j.value("format", std::string()) != kFormat)
      throw InputError(where, "not an ilgm manifest");
    if (j.at("format_version").get<int>() != kFormatVersion) {
      throw InputError(where, "manifest format version " + j.at("format_version").dump() +
                                  " is not supported (this ilgm reads version " +
                                  std::to_string(kFormatVersion) +
                                  ", whose run keys leave out the run options): use a new "
                                  "--output directory, or the ilgm that wrote it");
    }
    Manifest m;
    const json& s = j.at("sweep");
    m.sweep.name = s.at("name").get<std::string>();
    m.sweep.file = s.at("file").get<std::string>();
    m.sweep.base = s.at("base").get<std::string>();
    m.sweep.description = s.at("description").get<std::string>();
    m.sweep.master_seed = s.at("master_seed").get<std::uint64_t>();
    m.sweep.axes = s.at("axes").get<std::vector<std::string>>();
    const json& o = s.at("output");
    m.sweep.output.dir = o.at("dir").get<std::string>();
    m.sweep.output.enabled = o.at("enabled").get<bool>();
    m.sweep.output.write_weights = o.at("weights").get<bool>();
    m.sweep.output.compression = o.at("compression").get<int>();
    m.sweep.output.weights_compression = o.at("weights_compression").get<int>();
    // Manifests written before these fields were recorded have none: read as "".
    m.sweep.source_text = s.value("text", std::string());
    m.sweep.expanded = s.value("expanded", std::string());
    if (j.contains("invocations")) {
      for (const auto& i : j.at("invocations")) m.invocations.push_back(invocation_from_json(i));
    }
    for (const auto& r : j.at("runs"))
      m.sweep.runs.push_back(run_from_json(r, m.sweep.master_seed, where));
    for (const auto& r : j.at("earlier_runs"))
      m.earlier_runs.push_back(run_from_json(r, m.sweep.master_seed, where));
    return m;
  } catch (const json::exception& e) {
    throw InputError(where, std::string("the manifest is incomplete: ") + e.what());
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
  Manifest m{sweep, {}, {}};
  std::string existing;
  if (fs::exists(path, ec)) {
    const Manifest old = read_manifest(dir);
    if (old.sweep.name != sweep.name) {
      throw InputError("results directory '" + dir.string() + "' belongs to sweep '" +
                       old.sweep.name + "', not to sweep '" + sweep.name + "' (" + sweep.file +
                       "): choose another --output directory");
    }
    if (old.sweep.master_seed != sweep.master_seed) {
      throw InputError("results directory '" + dir.string() + "': sweep '" + sweep.name +
                       "' was run with master_seed " + std::to_string(old.sweep.master_seed) +
                       ", now it has " + std::to_string(sweep.master_seed) +
                       " (the runs would keep their keys but change their seeds): restore the "
                       "master seed or choose another --output directory");
    }
    if (old.sweep.output.enabled && sweep.output.enabled) {
      refuse_changed_output(dir, old.sweep.output, sweep.output);
    }
    std::map<std::string, const RunSpec*> current;
    for (const auto& r : sweep.runs) current.emplace(r.key, &r);
    for (const auto* list : {&old.sweep.runs, &old.earlier_runs}) {
      for (const auto& r : *list) {
        const auto it = current.find(r.key);
        if (it != current.end()) refuse_changed_run_options(dir, r, *it->second);
      }
    }
    for (const auto* list : {&old.sweep.runs, &old.earlier_runs}) {
      for (const auto& r : *list) {
        if (current.emplace(r.key, &r).second) m.earlier_runs.push_back(r);
      }
    }
    m.invocations = old.invocations;
    existing = read_file_text(path);
  }
  const std::string text = manifest_text(m);
  if (text != existing) write_atomically(path, text);
  if (!sweep.expanded.empty()) {
    const fs::path sweep_file = expanded_sweep_path(dir);
    std::error_code exists_ec;
    const bool same = fs::exists(sweep_file, exists_ec) && !is_symlink(sweep_file.string()) &&
                      read_file_text(sweep_file) == sweep.expanded;
    if (!same) write_atomically(sweep_file, sweep.expanded);
  }
  return m;
}

void record_invocation(const std::filesystem::path& dir, const Invocation& invocation) {
  const ManifestLock lock(dir);
  Manifest m = read_manifest(dir);
  bool found = false;
  for (auto& i : m.invocations) {
    if (same_invocation(i, invocation)) i = invocation, found = true;
  }
  if (!found) m.invocations.push_back(invocation);
  write_atomically(manifest_path(dir), manifest_text(m));
}

}  // namespace ilgm::engine
