#include "h5.hpp"

#include <hdf5_hl.h>

#include <cstring>
#include <memory>

#include "ilgm/core/error.hpp"

namespace ilgm::engine::h5 {

std::recursive_mutex& library_mutex() {
  static std::recursive_mutex mutex;
  return mutex;
}

std::unique_lock<std::recursive_mutex> enter() {
  std::unique_lock<std::recursive_mutex> lock(library_mutex());
  // libhdf5's exit handler closes every file still open, and crashes (SIGSEGV in
  // H5F__close_cb) on one whose close failed for a full disk. ilgm closes every file it keeps
  // before exit, and a file left open is a failed run's temporary, deleted anyway: the handler
  // is not installed. Effective only before the library's first use, which this is.
  static const bool no_atexit = [] { return H5dont_atexit() >= 0; }();
  (void)no_atexit;
  // Errors are reported through exceptions with the stack's message; nothing is printed.
  // A thread-safe libhdf5 (Debian's) keeps this setting per thread, so every thread that calls
  // HDF5 turns printing off once.
  thread_local bool quiet = false;
  if (!quiet) {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    quiet = true;
  }
  return lock;
}

namespace {

herr_t collect_innermost(unsigned n, const H5E_error2_t* error, void* data) {
  auto* out = static_cast<std::string*>(data);
  if (n == 0 && error->desc != nullptr) *out = error->desc;  // upward walk: 0 = most specific
  return 0;
}

}  // namespace

std::string last_error() {
  std::string message;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, collect_innermost, &message);
  H5Eclear2(H5E_DEFAULT);
  return message;
}

void fail(const std::string& where, const std::string& operation) {
  const std::string reason = last_error();
  throw RunError(where + ": " + operation + " failed" +
                 (reason.empty() ? "" : " (" + reason + ")"));
}

Handle& Handle::operator=(Handle&& other) noexcept {
  if (this != &other) {
    reset();
    id_ = other.id_;
    closer_ = other.closer_;
    other.id_ = H5I_INVALID_HID;
  }
  return *this;
}

void Handle::reset() noexcept {
  if (id_ >= 0 && closer_ != nullptr) {
    if (closer_(id_) < 0) H5Eclear2(H5E_DEFAULT);
  }
  id_ = H5I_INVALID_HID;
}

void Handle::close(const std::string& where) {
  if (id_ < 0) return;
  const hid_t id = id_;
  id_ = H5I_INVALID_HID;
  check(closer_(id), where, "close");
}

Handle file_handle(hid_t id, const std::string& where, const char* operation) {
  return Handle(check_id(id, where, operation), H5Fclose);
}
Handle group_handle(hid_t id, const std::string& where, const char* operation) {
  return Handle(check_id(id, where, operation), H5Gclose);
}
Handle dataset_handle(hid_t id, const std::string& where, const char* operation) {
  return Handle(check_id(id, where, operation), H5Dclose);
}
Handle attribute_handle(hid_t id, const std::string& where, const char* operation) {
  return Handle(check_id(id, where, operation), H5Aclose);
}
Handle space_handle(hid_t id, const std::string& where, const char* operation) {
  return Handle(check_id(id, where, operation), H5Sclose);
}
Handle type_handle(hid_t id, const std::string& where, const char* operation) {
  return Handle(check_id(id, where, operation), H5Tclose);
}
Handle plist_handle(hid_t id, const std::string& where, const char* operation) {
  return Handle(check_id(id, where, operation), H5Pclose);
}

Handle open_group(hid_t loc, const std::string& name, const std::string& where) {
  return group_handle(H5Gopen2(loc, name.c_str(), H5P_DEFAULT), where + ": group '" + name + "'",
                      "open");
}

Handle create_group(hid_t loc, const std::string& name, const std::string& where) {
  const std::string w = where + ": group '" + name + "'";
  static const Handle gcpl = [&] {  // made once per process, as in write_string_dataset
    Handle p = plist_handle(H5Pcreate(H5P_GROUP_CREATE), w, "H5Pcreate");
    check(H5Pset_obj_track_times(p, false), w, "H5Pset_obj_track_times");
    return p;
  }();
  return group_handle(H5Gcreate2(loc, name.c_str(), H5P_DEFAULT, gcpl, H5P_DEFAULT), w, "create");
}

Handle open_dataset(hid_t loc, const std::string& name, const std::string& where) {
  return dataset_handle(H5Dopen2(loc, name.c_str(), H5P_DEFAULT),
                        where + ": dataset '" + name + "'", "open");
}

Handle simple_space(const std::vector<hsize_t>& dims, const std::string& where, bool extendible) {
  if (dims.empty()) return space_handle(H5Screate(H5S_SCALAR), where, "H5Screate");
  std::vector<hsize_t> maxdims = dims;
  if (extendible) maxdims[0] = H5S_UNLIMITED;
  return space_handle(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), maxdims.data()),
                      where, "H5Screate_simple");
}

bool link_exists(hid_t loc, const std::string& name) {
  // H5Lexists fails (rather than answering false) when an intermediate group is missing, so
  // check every prefix of the path.
  std::size_t pos = 0;
  while (true) {
    pos = name.find('/', pos + 1);
    const std::string prefix = name.substr(0, pos);
    if (!prefix.empty() && prefix != "/") {
      const htri_t exists = H5Lexists(loc, prefix.c_str(), H5P_DEFAULT);
      if (exists <= 0) {
        H5Eclear2(H5E_DEFAULT);
        return false;
      }
    }
    if (pos == std::string::npos) return true;
  }
}

bool attribute_exists(hid_t loc, const std::string& name) {
  const htri_t exists = H5Aexists(loc, name.c_str());
  if (exists < 0) H5Eclear2(H5E_DEFAULT);
  return exists > 0;
}

Handle string_type() {
  Handle type = type_handle(H5Tcopy(H5T_C_S1), "string type", "H5Tcopy");
  check(H5Tset_size(type, H5T_VARIABLE), "string type", "H5Tset_size");
  check(H5Tset_cset(type, H5T_CSET_UTF8), "string type", "H5Tset_cset");
  return type;
}

Handle enum_type(const std::vector<std::pair<std::string, int>>& members,
                 const std::string& where) {
  Handle type = type_handle(H5Tenum_create(H5T_NATIVE_INT8), where, "H5Tenum_create");
  for (const auto& [name, value] : members) {
    const std::int8_t v = static_cast<std::int8_t>(value);
    check(H5Tenum_insert(type, name.c_str(), &v), where, "H5Tenum_insert");
  }
  return type;
}

Handle bool_type() { return enum_type({{"FALSE", 0}, {"TRUE", 1}}, "bool type"); }

namespace {

std::string attr_where(const std::string& where, const std::string& name) {
  return where + ": attribute '" + name + "'";
}

/// Types and the scalar space every attribute write uses, made once and shared: a run file
/// has ~230 attributes, and with its own type and space a scalar string attribute would take
/// 10 library calls (type, space, existence check, create, write, three closes), a number 6;
/// with the shared ones each takes 3. The types are locked (read-only; the library closes them at
/// exit) and the space is never modified, so they stay valid for the life of the process.
hid_t locked(Handle type, const char* what) {
  check(H5Tlock(type), what, "H5Tlock");
  return type.release();
}
hid_t shared_string_type() {
  static const hid_t type = locked(string_type(), "string type");
  return type;
}
hid_t shared_bool_type() {
  static const hid_t type = locked(bool_type(), "bool type");
  return type;
}
hid_t shared_scalar_space() {
  static const hid_t space = check_id(H5Screate(H5S_SCALAR), "scalar space", "H5Screate");
  return space;
}

/// Creates attribute `name` (replacing an existing one) and writes `data` of `type`. The create
/// comes first: on a new object, as for every attribute of a run file, the name is free and
/// H5Acreate2 checks that itself, so the existence check and delete run only when it fails.
void put_attr(hid_t loc, const std::string& name, hid_t file_type, hid_t mem_type,
              const std::vector<hsize_t>& dims, const void* data, const std::string& where) {
  Handle own_space;
  if (!dims.empty()) own_space = simple_space(dims, attr_where(where, name));
  const hid_t space = dims.empty() ? shared_scalar_space() : own_space.get();
  hid_t id = H5Acreate2(loc, name.c_str(), file_type, space, H5P_DEFAULT, H5P_DEFAULT);
  if (id < 0) {
    H5Eclear2(H5E_DEFAULT);
    const std::string w = attr_where(where, name);
    if (attribute_exists(loc, name)) check(H5Adelete(loc, name.c_str()), w, "delete");
    id = check_id(H5Acreate2(loc, name.c_str(), file_type, space, H5P_DEFAULT, H5P_DEFAULT), w,
                  "create");
  }
  Handle attr(id, H5Aclose);
  std::size_t count = 1;
  for (hsize_t d : dims) count *= static_cast<std::size_t>(d);
  if (count > 0 && H5Awrite(attr, mem_type, data) < 0) fail(attr_where(where, name), "write");
}

}  // namespace

namespace {

void overwrite_attr(hid_t loc, const std::string& name, hid_t mem_type, const void* data,
                    const std::string& where) {
  const std::string w = attr_where(where, name);
  Handle attr = attribute_handle(H5Aopen(loc, name.c_str(), H5P_DEFAULT), w, "open");
  check(H5Awrite(attr, mem_type, data), w, "write");
}

}  // namespace

void rewrite_attr(hid_t loc, const std::string& name, const std::string& value,
                  const std::string& where) {
  const char* text = value.c_str();
  overwrite_attr(loc, name, shared_string_type(), &text, where);
}
void rewrite_attr(hid_t loc, const std::string& name, std::int64_t value,
                  const std::string& where) {
  overwrite_attr(loc, name, H5T_NATIVE_INT64, &value, where);
}
void rewrite_attr(hid_t loc, const std::string& name, std::uint64_t value,
                  const std::string& where) {
  overwrite_attr(loc, name, H5T_NATIVE_UINT64, &value, where);
}

void write_attr(hid_t loc, const std::string& name, const std::string& value,
                const std::string& where) {
  const char* text = value.c_str();
  put_attr(loc, name, shared_string_type(), shared_string_type(), {}, &text, where);
}
void write_attr(hid_t loc, const std::string& name, const char* value, const std::string& where) {
  put_attr(loc, name, shared_string_type(), shared_string_type(), {}, &value, where);
}
void write_attr(hid_t loc, const std::string& name, std::int64_t value, const std::string& where) {
  put_attr(loc, name, H5T_STD_I64LE, H5T_NATIVE_INT64, {}, &value, where);
}
void write_attr(hid_t loc, const std::string& name, std::uint64_t value, const std::string& where) {
  put_attr(loc, name, H5T_STD_U64LE, H5T_NATIVE_UINT64, {}, &value, where);
}
void write_attr(hid_t loc, const std::string& name, double value, const std::string& where) {
  put_attr(loc, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {}, &value, where);
}
void write_attr_int8(hid_t loc, const std::string& name, std::int8_t value,
                     const std::string& where) {
  put_attr(loc, name, H5T_STD_I8LE, H5T_NATIVE_INT8, {}, &value, where);
}
void write_attr_bool(hid_t loc, const std::string& name, bool value, const std::string& where) {
  const std::int8_t v = value ? 1 : 0;
  put_attr(loc, name, shared_bool_type(), shared_bool_type(), {}, &v, where);
}
void write_attr(hid_t loc, const std::string& name, const std::vector<double>& values,
                const std::string& where) {
  put_attr(loc, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {values.size()}, values.data(), where);
}
void write_attr(hid_t loc, const std::string& name, const std::vector<std::string>& values,
                const std::string& where) {
  std::vector<const char*> texts;
  for (const auto& v : values) texts.push_back(v.c_str());
  put_attr(loc, name, shared_string_type(), shared_string_type(), {values.size()}, texts.data(),
           where);
}

namespace {

Handle open_attr(hid_t loc, const std::string& name, const std::string& where) {
  return attribute_handle(H5Aopen(loc, name.c_str(), H5P_DEFAULT), attr_where(where, name), "open");
}

void require_scalar(hid_t attr, const std::string& w) {
  Handle space = space_handle(H5Aget_space(attr), w, "H5Aget_space");
  if (H5Sget_simple_extent_npoints(space) != 1) throw RunError(w + ": not a scalar");
}

template <class T>
T read_scalar(hid_t loc, const std::string& name, hid_t mem_type, H5T_class_t expected,
              const std::string& where) {
  const std::string w = attr_where(where, name);
  Handle attr = open_attr(loc, name, where);
  Handle type = type_handle(H5Aget_type(attr), w, "H5Aget_type");
  const H5T_class_t cls = H5Tget_class(type);
  if (cls != expected && !(expected == H5T_FLOAT && cls == H5T_INTEGER)) {
    throw RunError(w + ": unexpected datatype");
  }
  require_scalar(attr, w);
  T value{};
  check(H5Aread(attr, mem_type, &value), w, "read");
  return value;
}

}  // namespace

std::string read_attr_string(hid_t loc, const std::string& name, const std::string& where) {
  const std::string w = attr_where(where, name);
  Handle attr = open_attr(loc, name, where);
  Handle type = type_handle(H5Aget_type(attr), w, "H5Aget_type");
  if (H5Tget_class(type) != H5T_STRING) throw RunError(w + ": not a string");
  require_scalar(attr, w);
  const htri_t variable = H5Tis_variable_str(type);
  check(variable, w, "H5Tis_variable_str");
  if (variable > 0) {
    Handle mem = string_type();
    char* text = nullptr;
    check(H5Aread(attr, mem, &text), w, "read");
    std::string value = text != nullptr ? text : "";
    H5free_memory(text);
    return value;
  }
  const std::size_t size = H5Tget_size(type);
  std::string value(size, '\0');
  check(H5Aread(attr, type, value.data()), w, "read");
  value.resize(std::strlen(value.c_str()));
  return value;
}

std::vector<std::string> read_attr_strings(hid_t loc, const std::string& name,
                                           const std::string& where) {
  const std::string w = attr_where(where, name);
  Handle attr = open_attr(loc, name, where);
  Handle type = type_handle(H5Aget_type(attr), w, "H5Aget_type");
  if (H5Tget_class(type) != H5T_STRING) throw RunError(w + ": not a string");
  const htri_t variable = H5Tis_variable_str(type);
  check(variable, w, "H5Tis_variable_str");
  if (variable <= 0) throw RunError(w + ": not a variable-length string");
  Handle space = space_handle(H5Aget_space(attr), w, "H5Aget_space");
  const int rank = check(H5Sget_simple_extent_ndims(space), w, "H5Sget_simple_extent_ndims");
  if (rank != 1) throw RunError(w + ": not a 1-D array of strings");
  const hssize_t n = H5Sget_simple_extent_npoints(space);
  if (n < 0) fail(w, "H5Sget_simple_extent_npoints");
  std::vector<char*> texts(static_cast<std::size_t>(n), nullptr);
  Handle mem = string_type();
  if (n > 0) check(H5Aread(attr, mem, texts.data()), w, "read");
  std::vector<std::string> values;
  values.reserve(texts.size());
  for (char* text : texts) {
    values.emplace_back(text != nullptr ? text : "");
    H5free_memory(text);
  }
  return values;
}

double read_attr_double(hid_t loc, const std::string& name, const std::string& where) {
  return read_scalar<double>(loc, name, H5T_NATIVE_DOUBLE, H5T_FLOAT, where);
}

Handle create_dimension(hid_t loc, const std::string& name, const std::string& where) {
  const std::string w = where + ": dimension '" + name + "'";
  Handle space = simple_space({0}, w, true);
  Handle dcpl = plist_handle(H5Pcreate(H5P_DATASET_CREATE), w, "H5Pcreate");
  check(H5Pset_obj_track_times(dcpl, false), w, "H5Pset_obj_track_times");
  const hsize_t chunk[1] = {1};
  check(H5Pset_chunk(dcpl, 1, chunk), w, "H5Pset_chunk");
  Handle dset = dataset_handle(H5Dcreate2(loc, name.c_str(), H5T_IEEE_F32LE, space, H5P_DEFAULT,
                                          dcpl, H5P_DEFAULT),
                               w, "create");
  // netCDF-4's text for a dimension without a coordinate variable (h5netcdf looks for it).
  check(H5DSset_scale(dset, "This is a netCDF dimension but not a netCDF variable.         0"), w,
        "H5DSset_scale");
  write_attr(dset, "description",
             "dimension scale without values: its length is that of the datasets attached", w);
  write_attr(dset, "units", "", w);
  return dset;
}

Handle create_string_coordinate(hid_t loc, const std::string& name,
                                const std::vector<std::string>& values,
                                const std::string& description, const std::string& where) {
  const std::string w = where + ": coordinate '" + name + "'";
  std::vector<const char*> texts;
  for (const auto& v : values) texts.push_back(v.c_str());
  Handle type = string_type();
  Handle dset = write_dataset(loc, name, type, type, {values.size()}, texts.data(), "",
                              description, w);
  check(H5DSset_scale(dset, name.c_str()), w, "H5DSset_scale");
  return dset;
}

void attach_dimensions(hid_t dataset, const std::vector<hid_t>& scales, const std::string& where) {
  for (std::size_t i = 0; i < scales.size(); ++i) {
    check(H5DSattach_scale(dataset, scales[i], static_cast<unsigned>(i)), where,
          "H5DSattach_scale");
  }
}

Handle write_dataset(hid_t loc, const std::string& name, hid_t file_type, hid_t mem_type,
                     const std::vector<hsize_t>& dims, const void* data, const std::string& units,
                     const std::string& description, const std::string& where) {
  Handle space = simple_space(dims, where);
  Handle dcpl = plist_handle(H5Pcreate(H5P_DATASET_CREATE), where, "H5Pcreate");
  check(H5Pset_obj_track_times(dcpl, false), where, "H5Pset_obj_track_times");
  Handle dset = dataset_handle(
      H5Dcreate2(loc, name.c_str(), file_type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT), where,
      "create dataset");
  std::size_t n = 1;
  for (hsize_t d : dims) n *= static_cast<std::size_t>(d);
  if (n > 0) check(H5Dwrite(dset, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), where, "write");
  write_attr(dset, "description", description, where);
  write_attr(dset, "units", units, where);
  return dset;
}

std::vector<hsize_t> dataset_dims(hid_t dataset, const std::string& where) {
  Handle space = space_handle(H5Dget_space(dataset), where, "H5Dget_space");
  const int rank = H5Sget_simple_extent_ndims(space);
  check(rank, where, "H5Sget_simple_extent_ndims");
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  if (rank > 0) check(H5Sget_simple_extent_dims(space, dims.data(), nullptr), where, "dims");
  return dims;
}

std::vector<double> read_doubles(hid_t dataset, const std::string& where) {
  std::size_t n = 1;
  for (hsize_t d : dataset_dims(dataset, where)) n *= static_cast<std::size_t>(d);
  std::vector<double> values(n);
  if (n > 0) {
    check(H5Dread(dataset, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()), where,
          "read");
  }
  return values;
}

namespace {

/// Transfer properties for writing one element: no 1 MiB conversion buffer (the default,
/// cleared on every write). Made once per process; callers hold enter()'s lock.
hid_t one_element_transfer(const std::string& where) {
  static const Handle dxpl = [&] {
    Handle p = plist_handle(H5Pcreate(H5P_DATASET_XFER), where, "H5Pcreate");
    check(H5Pset_buffer(p, 4096, nullptr, nullptr), where, "H5Pset_buffer");
    return p;
  }();
  return dxpl;
}

}  // namespace

void write_string_dataset(hid_t loc, const std::string& name, const std::string& value,
                          const std::string& where) {
  const std::string w = where + ": dataset '" + name + "'";
  Handle type = string_type();
  Handle space = simple_space({}, w);
  // The property lists are made once per process: made and closed per call, the property
  // lists of a run file would cost the writer about 5 % more instructions per short run's file
  // (counted with bench/engine/writer_instructions.sh). Callers hold enter()'s lock.
  static const Handle dcpl = [&] {
    Handle p = plist_handle(H5Pcreate(H5P_DATASET_CREATE), w, "H5Pcreate");
    check(H5Pset_obj_track_times(p, false), w, "H5Pset_obj_track_times");
    return p;
  }();
  Handle dset = dataset_handle(
      H5Dcreate2(loc, name.c_str(), type, space, H5P_DEFAULT, dcpl, H5P_DEFAULT), w, "create");
  const char* text = value.c_str();
  check(H5Dwrite(dset, type, H5S_ALL, H5S_ALL, one_element_transfer(w), &text), w, "write");
}

Handle file_access(H5F_libver_t low, const std::string& where) {
  Handle fapl = plist_handle(H5Pcreate(H5P_FILE_ACCESS), where, "H5Pcreate(file access)");
  check(H5Pset_fclose_degree(fapl, H5F_CLOSE_STRONG), where, "H5Pset_fclose_degree");
  check(H5Pset_libver_bounds(fapl, low, H5F_LIBVER_LATEST), where, "H5Pset_libver_bounds");
  return fapl;
}

}  // namespace ilgm::engine::h5
