// src/store/h5.hpp — small RAII handles and checked helpers over the HDF5 C API (internal to
// the engine's storage code: run files, index.h5, dataset hashes).
//
// Every HDF5 call of the engine goes through these helpers, so that
// * every identifier is closed exactly once (Handle),
// * every failing call becomes an exception whose message names the file, the object and the
//   operation, followed by HDF5's own most specific reason (automatic error printing is off),
// * calls are serialised by one process-wide mutex (Debian's libhdf5 is the serial build, which
//   must never be entered by two threads at once).
#pragma once

#include <hdf5.h>

#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

namespace ilgm::engine::h5 {

/// The lock every public storage function holds while it calls HDF5.
std::recursive_mutex& library_mutex();

/// Turns HDF5's automatic error-stack printing off (once per process) and returns the lock
/// guard callers keep for the duration of their HDF5 work.
std::unique_lock<std::recursive_mutex> enter();

/// The most specific message on HDF5's current error stack ("" if none); clears the stack.
std::string last_error();

/// Throws RunError "<where>: <operation> failed (<HDF5 reason>)".
[[noreturn]] void fail(const std::string& where, const std::string& operation);

inline hid_t check_id(hid_t id, const std::string& where, const char* operation) {
  if (id < 0) fail(where, operation);
  return id;
}
inline herr_t check(herr_t status, const std::string& where, const char* operation) {
  if (status < 0) fail(where, operation);
  return status;
}

/// Owns one HDF5 identifier and closes it with the matching H5?close.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& other) noexcept : id_(other.id_), closer_(other.closer_) {
    other.id_ = H5I_INVALID_HID;
  }
  Handle& operator=(Handle&& other) noexcept;
  ~Handle() { reset(); }

  hid_t get() const { return id_; }
  operator hid_t() const { return id_; }  // NOLINT: handles are passed straight to H5 calls
  bool valid() const { return id_ >= 0; }
  /// Gives up ownership: returns the identifier, which is no longer closed by this handle.
  hid_t release() noexcept {
    const hid_t id = id_;
    id_ = H5I_INVALID_HID;
    return id;
  }
  /// Closes now, ignoring a failure (destructor path).
  void reset() noexcept;
  /// Closes now and throws on failure (a failing H5Fclose means data may not be on disk).
  void close(const std::string& where);

 private:
  hid_t id_ = H5I_INVALID_HID;
  Closer closer_ = nullptr;
};

// ---- checked constructors ------------------------------------------------------------------
Handle file_handle(hid_t id, const std::string& where, const char* operation);
Handle group_handle(hid_t id, const std::string& where, const char* operation);
Handle dataset_handle(hid_t id, const std::string& where, const char* operation);
Handle attribute_handle(hid_t id, const std::string& where, const char* operation);
Handle space_handle(hid_t id, const std::string& where, const char* operation);
Handle type_handle(hid_t id, const std::string& where, const char* operation);
Handle plist_handle(hid_t id, const std::string& where, const char* operation);

Handle open_group(hid_t loc, const std::string& name, const std::string& where);
Handle create_group(hid_t loc, const std::string& name, const std::string& where);
Handle open_dataset(hid_t loc, const std::string& name, const std::string& where);
/// A simple dataspace of `dims` (maxdims = dims, or unlimited along axis 0 when extendible).
Handle simple_space(const std::vector<hsize_t>& dims, const std::string& where,
                    bool extendible = false);
bool link_exists(hid_t loc, const std::string& name);
bool attribute_exists(hid_t loc, const std::string& name);

// ---- types ---------------------------------------------------------------------------------
/// Variable-length UTF-8 string type (h5py reads attributes of it as str).
Handle string_type();
/// h5py's boolean: enum of int8 {FALSE = 0, TRUE = 1} (h5py reads it as numpy.bool_).
Handle bool_type();
/// An enum over int8 with the given (name, value) members.
Handle enum_type(const std::vector<std::pair<std::string, int>>& members, const std::string& where);

// ---- attributes ----------------------------------------------------------------------------
/// Writes (creating or replacing) attribute `name` on object `loc`.
void write_attr(hid_t loc, const std::string& name, const std::string& value,
                const std::string& where);
void write_attr(hid_t loc, const std::string& name, const char* value, const std::string& where);
void write_attr(hid_t loc, const std::string& name, std::int64_t value, const std::string& where);
void write_attr(hid_t loc, const std::string& name, std::uint64_t value, const std::string& where);
void write_attr(hid_t loc, const std::string& name, double value, const std::string& where);
void write_attr_int8(hid_t loc, const std::string& name, std::int8_t value,
                     const std::string& where);
void write_attr_bool(hid_t loc, const std::string& name, bool value, const std::string& where);
void write_attr(hid_t loc, const std::string& name, const std::vector<double>& values,
                const std::string& where);
void write_attr(hid_t loc, const std::string& name, const std::vector<std::string>& values,
                const std::string& where);

/// Writes a new value into the existing scalar attribute `name` of `loc` (its type and space
/// stay): cheaper than replacing it, and the attribute keeps its place in the object header.
void rewrite_attr(hid_t loc, const std::string& name, const std::string& value,
                  const std::string& where);
void rewrite_attr(hid_t loc, const std::string& name, std::int64_t value, const std::string& where);
void rewrite_attr(hid_t loc, const std::string& name, std::uint64_t value,
                  const std::string& where);

/// Reads a scalar string attribute (variable- or fixed-length).
std::string read_attr_string(hid_t loc, const std::string& name, const std::string& where);
/// A 1-D array attribute of variable-length strings (as write_attr of a vector writes it).
std::vector<std::string> read_attr_strings(hid_t loc, const std::string& name,
                                           const std::string& where);
double read_attr_double(hid_t loc, const std::string& name, const std::string& where);

// ---- datasets ------------------------------------------------------------------------------
/// Dimensions of a dataset's dataspace.
std::vector<hsize_t> dataset_dims(hid_t dataset, const std::string& where);
/// Reads a whole numeric dataset converted to float64 (row-major).
std::vector<double> read_doubles(hid_t dataset, const std::string& where);
/// Creates the contiguous dataset `name` of `loc` with `dims`, writes `data` (of `mem_type`,
/// row-major) and its `description` and `units` attributes, and returns it open.
Handle write_dataset(hid_t loc, const std::string& name, hid_t file_type, hid_t mem_type,
                     const std::vector<hsize_t>& dims, const void* data, const std::string& units,
                     const std::string& description, const std::string& where);
/// Writes a scalar variable-length UTF-8 string dataset.
void write_string_dataset(hid_t loc, const std::string& name, const std::string& value,
                          const std::string& where);

// ---- dimension scales (H5DS), as netCDF-4 readers (h5netcdf, xarray) read them -------------
/// A dimension without coordinate values: the empty, extendible dataset `name` of `loc`, a
/// dimension scale whose NAME says it is "a netCDF dimension but not a netCDF variable"; its
/// length is that of the datasets attached to it. Returned open.
Handle create_dimension(hid_t loc, const std::string& name, const std::string& where);
/// A dimension with string coordinates (the names of a table's columns, the keys of runs): the
/// 1-D variable-length string dataset `name` of `loc`, a dimension scale of that name, with its
/// `description`. Returned open.
Handle create_string_coordinate(hid_t loc, const std::string& name,
                                const std::vector<std::string>& values,
                                const std::string& description, const std::string& where);
/// Attaches `scales[i]` to axis i of `dataset` (one per axis).
void attach_dimensions(hid_t dataset, const std::vector<hid_t>& scales, const std::string& where);

/// File access properties shared by every file ilgm writes: strong close degree (closing the
/// file closes every object in it), the given lowest library format version.
Handle file_access(H5F_libver_t low, const std::string& where);

}  // namespace ilgm::engine::h5
