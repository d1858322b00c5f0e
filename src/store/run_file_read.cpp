// Reading run files without trusting them: completion and structure checks, run status in a
// results directory, and content hashes of every dataset.
#include <sys/stat.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <unordered_map>
#include <vector>

#include <hdf5_hl.h>

#include "h5.hpp"
#include "ilgm/core/error.hpp"
#include "ilgm/core/hash.hpp"
#include "ilgm/core/safe_file.hpp"
#include "ilgm/store/run_file.hpp"
#include "run_file_layout.hpp"

namespace ilgm::engine {

namespace fs = std::filesystem;

const char* run_state_name(RunState state) {
  switch (state) {
    case RunState::kComplete:
      return "complete";
    case RunState::kIncomplete:
      return "incomplete";
    case RunState::kFailed:
      return "failed";
    case RunState::kCorrupt:
      return "corrupt";
    case RunState::kMissing:
      return "missing";
  }
  return "?";
}

// ---- verified digests ------------------------------------------------------------------------

namespace {

/// A run file as it was when its bytes last matched its record.
struct Verified {
  std::uint64_t key = 0;  ///< the run key's bits
  std::uint64_t ino = 0, size = 0;
  std::int64_t mtime_ns = 0, ctime_ns = 0;
  std::uint64_t sha = 0;  ///< the record's SHA-256, first 16 hex digits
  bool operator<(const Verified& o) const { return key < o.key; }
};

std::int64_t nanoseconds(const struct timespec& t) {
  return static_cast<std::int64_t>(t.tv_sec) * 1'000'000'000 + t.tv_nsec;
}

Verified verified_of(const std::string& key, const struct stat& st, const std::string& sha256) {
  // A run key is 16 hex digits; another name (tests) by its hash, equally unique here.
  return {parse_hex16(key).value_or(sha256_u64(key)),
          static_cast<std::uint64_t>(st.st_ino),
          static_cast<std::uint64_t>(st.st_size),
          nanoseconds(st.st_mtim),
          nanoseconds(st.st_ctim),
          parse_hex16(std::string_view(sha256).substr(0, 16)).value_or(0)};
}

bool same_file(const Verified& a, const Verified& b) {
  return a.ino == b.ino && a.size == b.size && a.mtime_ns == b.mtime_ns &&
         a.ctime_ns == b.ctime_ns && a.sha == b.sha;
}

constexpr const char* kVerifiedHeader = "ilgm-verified-digests 1";

/// The verified digests of one results folder: those read from its file (sorted by key, 48
/// bytes a run) and those verified since (by key).
class VerifiedDigests {
 public:
  explicit VerifiedDigests(const std::string& results_dir)
      : path_((fs::path(results_dir) / ".verified-digests").string()) {
    std::string text;
    try {
      text = read_small_file(path_, std::size_t{1} << 30);  // refuses a link, never follows it
    } catch (const std::exception&) {
      return;  // none yet, or unreadable: every file is hashed
    }
    std::istringstream in(text);
    std::string line;
    if (!std::getline(in, line) || line != kVerifiedHeader) return;
    for (std::string key, sha; std::getline(in, line);) {
      std::istringstream fields(line);
      Verified v;
      if (!(fields >> key >> v.ino >> v.size >> v.mtime_ns >> v.ctime_ns >> sha)) continue;
      const auto k = parse_hex16(key), h = parse_hex16(sha);
      if (!k || !h) continue;
      v.key = *k;
      v.sha = *h;
      loaded_.push_back(v);
    }
    std::sort(loaded_.begin(), loaded_.end());
  }
  bool known(const Verified& v) const {
    std::lock_guard<std::mutex> lock(mutex_);
    if (const auto r = recent_.find(v.key); r != recent_.end()) return same_file(r->second, v);
    const auto it = std::lower_bound(loaded_.begin(), loaded_.end(), v);
    return it != loaded_.end() && it->key == v.key && same_file(*it, v);
  }
  void add(const Verified& v) {
    std::lock_guard<std::mutex> lock(mutex_);
    recent_[v.key] = v;
  }
  /// Writes loaded + recent (the recent one of a key wins), if anything was added.
  void save(const std::string& results_dir) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (recent_.empty()) return;
    std::vector<Verified> recent;
    recent.reserve(recent_.size());
    for (const auto& [key, v] : recent_) recent.push_back(v);
    std::sort(recent.begin(), recent.end());
    std::vector<Verified> merged;
    merged.reserve(loaded_.size() + recent.size());
    std::size_t a = 0, b = 0;
    while (a < loaded_.size() || b < recent.size()) {
      if (b == recent.size() || (a < loaded_.size() && loaded_[a].key < recent[b].key)) {
        merged.push_back(loaded_[a++]);
        continue;
      }
      if (a < loaded_.size() && loaded_[a].key == recent[b].key) ++a;
      merged.push_back(recent[b++]);
    }
    std::ostringstream out;
    out << kVerifiedHeader << '\n';
    for (const Verified& v : merged) {
      out << hex16(v.key) << ' ' << v.ino << ' ' << v.size << ' ' << v.mtime_ns << ' ' << v.ctime_ns
          << ' ' << hex16(v.sha) << '\n';
    }
    try {
      remove_stale_private_dirs(results_dir, std::chrono::seconds(600));
      const PrivateDir workspace(results_dir);
      publish_file(workspace.path(), path_, out.str());
    } catch (const std::exception&) {  // read-only, full: the next command hashes again
      return;
    }
    loaded_ = std::move(merged);
    recent_.clear();
  }

 private:
  std::string path_;
  std::vector<Verified> loaded_;
  mutable std::mutex mutex_;
  std::unordered_map<std::uint64_t, Verified> recent_;  ///< by key
};

std::atomic<std::uint64_t> files_hashed{0}, files_unchanged{0};

VerifiedDigests& verified_digests(const std::string& results_dir) {
  static std::mutex mutex;
  static std::map<std::string, std::unique_ptr<VerifiedDigests>> folders;
  std::lock_guard<std::mutex> lock(mutex);
  auto& d = folders[results_dir];
  if (!d) d = std::make_unique<VerifiedDigests>(results_dir);
  return *d;
}

}  // namespace

DigestCounts digest_counts() { return {files_hashed.load(), files_unchanged.load()}; }

void note_verified(const std::string& results_dir, const std::string& key, const std::string& path,
                   const std::string& sha256) {
  struct stat st {};
  if (::lstat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode))
    verified_digests(results_dir).add(verified_of(key, st, sha256));
}

void save_verified_digests(const std::string& results_dir) {
  verified_digests(results_dir).save(results_dir);
}

RunStatus run_status(const std::string& results_dir, const std::string& key, DigestCheck check) {
  const std::string dir = run_dir(results_dir, key);
  struct stat st {};
  if (::lstat(dir.c_str(), &st) == 0 && !S_ISDIR(st.st_mode)) {
    return {RunState::kCorrupt, dir + (S_ISLNK(st.st_mode) ? ": is a symbolic link (never followed)"
                                                           : ": not a directory")};
  }
  const std::string fanned = run_file_path(results_dir, key);
  const std::string path = found_run_path(fanned);
  if (::lstat(path.c_str(), &st) == 0) {
    const struct stat file = st;  // as it is before it is hashed: a later change makes it differ
    if (S_ISLNK(st.st_mode)) return {RunState::kCorrupt, path + ": is a symbolic link (never followed)"};
    if (!S_ISREG(st.st_mode)) return {RunState::kCorrupt, path + ": not a regular file"};
    // The record beside the file, which alone vouches for it.
    const std::string record_path = path == fanned
                                        ? run_record_path(results_dir, key)
                                        : flat_run_path(run_record_path(results_dir, key));
    try {
      if (::lstat(record_path.c_str(), &st) != 0) {
        return {RunState::kCorrupt,
                path + ": no completion record (" + fs::path(record_path).filename().string() +
                    "): not published by this ilgm, or its publication was cut short; rerun it"};
      }
      const CompletionRecord r =
          parse_completion_record(read_small_file(record_path, 64 * 1024), record_path);
      if (r.key != key || r.file != fs::path(path).filename().string()) {
        return {RunState::kCorrupt, record_path + ": records run " + r.key + ", expected " + key};
      }
      if (r.format_version != kRunFormatVersion) {
        return {RunState::kCorrupt,
                path + ": format_version " + std::to_string(r.format_version) +
                    " (this ilgm writes and reads " + std::to_string(kRunFormatVersion) +
                    "; rerun it)"};
      }
      // Known: the bytes of this inode at this size and these times matched this SHA-256.
      const Verified now = verified_of(key, file, r.digest.sha256);
      VerifiedDigests& verified = verified_digests(results_dir);
      if (check == DigestCheck::kUnchanged && verified.known(now)) {
        ++files_unchanged;
        return {RunState::kComplete, ""};
      }
      ++files_hashed;
      const FileDigest d = file_digest(path);
      if (d.bytes == r.digest.bytes && d.sha256 == r.digest.sha256) verified.add(now);
      if (d.bytes != r.digest.bytes || d.sha256 != r.digest.sha256) {
        return {RunState::kCorrupt,
                path + ": damaged: its bytes (" + std::to_string(d.bytes) +
                    ", SHA-256 " + d.sha256.substr(0, 12) + "...) differ from those recorded at " +
                    "publication (" + std::to_string(r.digest.bytes) + ", " +
                    r.digest.sha256.substr(0, 12) + "...)"};
      }
      return {RunState::kComplete, ""};
    } catch (const std::exception& e) {
      return {RunState::kCorrupt, e.what()};
    }
  }
  if (auto failure = read_failure(results_dir, key)) {
    return {RunState::kFailed, failure->reason};
  }
  if (auto claim = read_claim(results_dir, key)) {
    return {RunState::kIncomplete, claim->stale ? "interrupted (" + claim->describe() + ")"
                                                : "running (" + claim->describe() + ")"};
  }
  return {RunState::kMissing, "not run yet"};
}

// ---- content hashes --------------------------------------------------------------------------

namespace {

h5::Handle open_read_only(const std::string& path) {
  h5::Handle fapl = h5::file_access(H5F_LIBVER_EARLIEST, path);
  return h5::file_handle(H5Fopen(path.c_str(), H5F_ACC_RDONLY, fapl), path, "open file");
}

std::string type_signature(hid_t type, const std::string& where);

std::string order_text(hid_t type) { return H5Tget_order(type) == H5T_ORDER_BE ? "be" : "le"; }

std::string member_signatures(hid_t type, const std::string& where) {
  std::string out;
  const int n = h5::check(H5Tget_nmembers(type), where, "H5Tget_nmembers");
  for (int i = 0; i < n; ++i) {
    char* name = H5Tget_member_name(type, static_cast<unsigned>(i));
    if (name == nullptr) h5::fail(where, "H5Tget_member_name");
    out += std::string(name) + ":";
    H5free_memory(name);
    h5::Handle member = h5::type_handle(H5Tget_member_type(type, static_cast<unsigned>(i)), where,
                                        "H5Tget_member_type");
    out += type_signature(member, where) + "@" +
           std::to_string(H5Tget_member_offset(type, static_cast<unsigned>(i))) + ";";
  }
  return out;
}

/// A canonical text of a datatype: class, size, sign, byte order and members.
std::string type_signature(hid_t type, const std::string& where) {
  const std::size_t size = H5Tget_size(type);
  const std::string bits = std::to_string(8 * size);
  switch (H5Tget_class(type)) {
    case H5T_INTEGER:
      return (H5Tget_sign(type) == H5T_SGN_NONE ? "uint" : "int") + bits + order_text(type);
    case H5T_FLOAT:
      return "float" + bits + order_text(type);
    case H5T_STRING:
      return std::string(H5Tis_variable_str(type) > 0 ? "vstring"
                                                      : "string" + std::to_string(size)) +
             (H5Tget_cset(type) == H5T_CSET_UTF8 ? "-utf8" : "-ascii");
    case H5T_ENUM: {
      h5::Handle base = h5::type_handle(H5Tget_super(type), where, "H5Tget_super");
      std::string out = "enum(" + type_signature(base, where) + "){";
      const int n = h5::check(H5Tget_nmembers(type), where, "H5Tget_nmembers");
      for (int i = 0; i < n; ++i) {
        char* name = H5Tget_member_name(type, static_cast<unsigned>(i));
        if (name == nullptr) h5::fail(where, "H5Tget_member_name");
        std::vector<unsigned char> value(size);
        h5::check(H5Tget_member_value(type, static_cast<unsigned>(i), value.data()), where,
                  "H5Tget_member_value");
        out += std::string(name) + "=" + to_hex(value.data(), value.size()) + ";";
        H5free_memory(name);
      }
      return out + "}";
    }
    case H5T_COMPOUND:
      return "compound" + std::to_string(size) + "{" + member_signatures(type, where) + "}";
    case H5T_ARRAY: {
      const int rank = h5::check(H5Tget_array_ndims(type), where, "H5Tget_array_ndims");
      std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
      h5::check(H5Tget_array_dims2(type, dims.data()), where, "H5Tget_array_dims2");
      std::string out = "array[";
      for (hsize_t d : dims) out += std::to_string(d) + ",";
      h5::Handle base = h5::type_handle(H5Tget_super(type), where, "H5Tget_super");
      return out + "](" + type_signature(base, where) + ")";
    }
    default:
      return "class" + std::to_string(static_cast<int>(H5Tget_class(type))) + "-" + bits;
  }
}

/// True if raw bytes of `type` hold pointers or references (their hash would mean nothing).
bool has_variable_data(hid_t type, const std::string& where) {
  switch (H5Tget_class(type)) {
    case H5T_STRING:
      return H5Tis_variable_str(type) > 0;
    case H5T_VLEN:
    case H5T_REFERENCE:
      return true;
    case H5T_COMPOUND: {
      const int n = h5::check(H5Tget_nmembers(type), where, "H5Tget_nmembers");
      for (int i = 0; i < n; ++i) {
        h5::Handle member = h5::type_handle(H5Tget_member_type(type, static_cast<unsigned>(i)),
                                            where, "H5Tget_member_type");
        if (has_variable_data(member, where)) return true;
      }
      return false;
    }
    case H5T_ARRAY: {
      h5::Handle base = h5::type_handle(H5Tget_super(type), where, "H5Tget_super");
      return has_variable_data(base, where);
    }
    default:
      return false;
  }
}

void hash_shape(Sha256& sha, const std::vector<hsize_t>& dims) {
  std::string text = "shape[";
  for (hsize_t d : dims) text += std::to_string(d) + ",";
  sha.update(text + "]\n");
}

void hash_u64(Sha256& sha, std::uint64_t value) {
  unsigned char bytes[8];
  for (int i = 0; i < 8; ++i) bytes[i] = static_cast<unsigned char>(value >> (8 * i));
  sha.update(bytes, 8);
}

/// The reader of one dataset or attribute: whole for strings, in slabs along axis 0 else.
struct Source {
  hid_t id;
  bool attribute;
  std::string where;
};

void hash_values(Sha256& sha, const Source& src) {
  using h5::Handle;
  Handle type = h5::type_handle(src.attribute ? H5Aget_type(src.id) : H5Dget_type(src.id),
                                src.where, "get type");
  Handle space = h5::space_handle(src.attribute ? H5Aget_space(src.id) : H5Dget_space(src.id),
                                  src.where, "get space");
  const int rank = h5::check(H5Sget_simple_extent_ndims(space), src.where, "rank");
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  if (rank > 0)
    h5::check(H5Sget_simple_extent_dims(space, dims.data(), nullptr), src.where, "dims");
  const hssize_t points = H5Sget_simple_extent_npoints(space);
  h5::check(static_cast<herr_t>(points < 0 ? -1 : 0), src.where, "npoints");

  sha.update(type_signature(type, src.where) + "\n");
  hash_shape(sha, dims);
  if (points == 0) return;

  if (H5Tget_class(type) == H5T_STRING && H5Tis_variable_str(type) > 0) {
    Handle mem = h5::string_type();
    std::vector<char*> texts(static_cast<std::size_t>(points), nullptr);
    h5::check(src.attribute ? H5Aread(src.id, mem, texts.data())
                            : H5Dread(src.id, mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, texts.data()),
              src.where, "read strings");
    for (char* t : texts) {
      const std::size_t n = t != nullptr ? std::strlen(t) : 0;
      hash_u64(sha, n);
      if (n > 0) sha.update(t, n);
    }
    H5Dvlen_reclaim(mem, space, H5P_DEFAULT, texts.data());
    return;
  }
  if (has_variable_data(type, src.where)) {
    throw RunError(src.where + ": datatype not supported by the content hash");
  }
  const std::size_t element = H5Tget_size(type);
  if (src.attribute || rank == 0) {
    std::vector<unsigned char> bytes(static_cast<std::size_t>(points) * element);
    h5::check(src.attribute ? H5Aread(src.id, type, bytes.data())
                            : H5Dread(src.id, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, bytes.data()),
              src.where, "read");
    sha.update(bytes.data(), bytes.size());
    return;
  }
  // Datasets: slabs of whole rows along axis 0, at most ~16 MiB each.
  std::size_t row_bytes = element;
  for (std::size_t i = 1; i < dims.size(); ++i) row_bytes *= static_cast<std::size_t>(dims[i]);
  const hsize_t rows_per_slab = std::max<hsize_t>(
      1, static_cast<hsize_t>((std::size_t{16} << 20) / std::max<std::size_t>(row_bytes, 1)));
  std::vector<unsigned char> buffer;
  for (hsize_t row = 0; row < dims[0]; row += rows_per_slab) {
    std::vector<hsize_t> start(dims.size(), 0), count = dims;
    start[0] = row;
    count[0] = std::min(rows_per_slab, dims[0] - row);
    h5::check(
        H5Sselect_hyperslab(space, H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr),
        src.where, "select slab");
    Handle mem = h5::simple_space(count, src.where);
    buffer.resize(static_cast<std::size_t>(count[0]) * row_bytes);
    h5::check(H5Dread(src.id, type, mem, space, H5P_DEFAULT, buffer.data()), src.where, "read");
    sha.update(buffer.data(), buffer.size());
  }
}

std::string digest_hex(Sha256& sha) {
  const auto digest = sha.finish();
  return to_hex(digest.data(), digest.size());
}

struct AttrWalk {
  hid_t object;
  bool root;
  std::string where;
  std::vector<std::string> names;
};

herr_t collect_attribute(hid_t, const char* name, const H5A_info_t*, void* data) {
  static_cast<AttrWalk*>(data)->names.emplace_back(name);
  return 0;
}

herr_t scale_name(hid_t, unsigned, hid_t scale, void* data) {
  char name[1024] = "";
  H5Iget_name(scale, name, sizeof name);
  *static_cast<std::string*>(data) += std::string(name) + ";";
  return 0;
}

/// The paths of the dimension scales attached to each axis of a dataset, as text.
std::string dimension_names(hid_t dataset, const std::string& where) {
  std::string out;
  const auto dims = h5::dataset_dims(dataset, where);
  for (unsigned axis = 0; axis < dims.size(); ++axis) {
    out += "axis" + std::to_string(axis) + ":";
    h5::check(H5DSiterate_scales(dataset, axis, nullptr, scale_name, &out), where,
              "H5DSiterate_scales");
    out += "\n";
  }
  return out;
}

/// Hash over all attributes of one object (sorted by name), or nullopt if it has none to hash.
std::optional<std::string> attributes_hash(hid_t object, bool root, const std::string& where) {
  AttrWalk walk{object, root, where, {}};
  hsize_t index = 0;
  h5::check(H5Aiterate2(object, H5_INDEX_NAME, H5_ITER_INC, &index, collect_attribute, &walk),
            where, "iterate attributes");
  std::sort(walk.names.begin(), walk.names.end());
  Sha256 sha;
  bool any = false;
  for (const auto& name : walk.names) {
    if (root && name == "sweep") continue;  // context, not data: see dataset_hashes()
    // A scale's list of the datasets attached to it holds object references (file addresses):
    // the same attachments are hashed from the datasets' side, by the scales' names.
    if (name == "REFERENCE_LIST") continue;
    const std::string w = where + ": attribute '" + name + "'";
    sha.update(name + "\n");
    any = true;
    if (name == "DIMENSION_LIST") {
      sha.update(dimension_names(object, w));
      continue;
    }
    h5::Handle attr = h5::attribute_handle(H5Aopen(object, name.c_str(), H5P_DEFAULT), w, "open");
    hash_values(sha, {attr, true, w});
  }
  if (!any) return std::nullopt;
  return digest_hex(sha);
}

struct LinkWalk {
  std::vector<std::string> paths;  ///< hard links, in visiting order
};

herr_t collect_link(hid_t, const char* name, const H5L_info_t* info, void* data) {
  if (info->type == H5L_TYPE_HARD)
    static_cast<LinkWalk*>(data)->paths.push_back(std::string("/") + name);
  return 0;
}

bool in_provenance(const std::string& path) {
  return path == "/provenance" || path.rfind("/provenance/", 0) == 0;
}

}  // namespace

std::map<std::string, std::string> dataset_hashes(const std::string& path) {
  auto lock = h5::enter();
  std::map<std::string, std::string> hashes;
  try {
    std::error_code ec;
    if (!fs::exists(path, ec)) throw RunError(path + ": no such file");
    if (H5Fis_hdf5(path.c_str()) <= 0) {
      h5::last_error();
      throw RunError(path + ": not an HDF5 file");
    }
    h5::Handle file = open_read_only(path);
    LinkWalk walk;
    h5::check(H5Lvisit(file, H5_INDEX_NAME, H5_ITER_INC, collect_link, &walk), path, "visit links");
    if (auto h = attributes_hash(file, true, path + ": /")) hashes["/@attrs"] = *h;
    for (const auto& object_path : walk.paths) {
      if (in_provenance(object_path)) continue;
      const std::string w = path + ": " + object_path;
      h5::Handle object(h5::check_id(H5Oopen(file, object_path.c_str(), H5P_DEFAULT), w, "open"),
                        H5Oclose);
      const H5I_type_t kind = H5Iget_type(object);
      if (kind == H5I_DATASET) {
        Sha256 sha;
        hash_values(sha, {object, false, w});
        hashes[object_path] = digest_hex(sha);
      }
      if (kind == H5I_DATASET || kind == H5I_GROUP) {
        if (auto h = attributes_hash(object, false, w)) hashes[object_path + "@attrs"] = *h;
      }
    }
  } catch (const RunError& e) {
    h5::last_error();
    throw InputError(e.what());
  }
  return hashes;
}

}  // namespace ilgm::engine
