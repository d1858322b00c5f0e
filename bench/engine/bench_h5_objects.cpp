// What the objects of a run file cost in libhdf5 itself, apart from ilgm's writer: the floor
// under the per-file cost of the documented layout (docs/HDF5.md), and what other layouts of the
// same columns would save (bench/README.md, "engine: libhdf5's objects"). Plain HDF5 calls, one
// file per iteration in the system temporary directory, created and closed (no fsync).
#include <benchmark/benchmark.h>
#include <hdf5.h>

#include <filesystem>
#include <string>
#include <vector>

namespace {

const std::string kPath = (std::filesystem::temp_directory_path() / "ilgm_bench_h5_objects.h5").string();

void string_attr(hid_t loc, const char* name, const std::string& value) {
  const hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, H5T_VARIABLE);
  const hid_t space = H5Screate(H5S_SCALAR);
  const hid_t attr = H5Acreate2(loc, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
  const char* text = value.c_str();
  H5Awrite(attr, type, &text);
  H5Aclose(attr);
  H5Sclose(space);
  H5Tclose(type);
}

hid_t new_file() {
  const hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
  H5Pset_libver_bounds(fapl, H5F_LIBVER_V18, H5F_LIBVER_LATEST);
  const hid_t fcpl = H5Pcreate(H5P_FILE_CREATE);
  H5Pset_obj_track_times(fcpl, false);
  H5Pset_istore_k(fcpl, 4);
  const hid_t file = H5Fcreate(kPath.c_str(), H5F_ACC_TRUNC, fcpl, fapl);
  H5Pclose(fcpl);
  H5Pclose(fapl);
  return file;
}

/// `datasets` float64 columns of `rows` rows, each with a description and a units attribute, in
/// one group. Argument 0: chunked (64 rows) and extendible, extended and written at the end, as
/// ilgm writes its small tables; 1: contiguous of the final size; 2: compact of the final size.
/// Argument 1 of the benchmark: the number of columns (38 is a run file's curve, test, posture
/// and weight-attempt columns; 4 is the same tables as one dataset each).
void BM_ColumnDatasets(benchmark::State& state) {
  const auto layout = state.range(0);
  const auto datasets = static_cast<int>(state.range(1));
  const hsize_t rows = 20;
  const std::vector<double> data(rows, 1.5);
  for (auto _ : state) {
    const hid_t file = new_file();
    const hid_t group = H5Gcreate2(file, "table", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    for (int d = 0; d < datasets; ++d) {
      const std::string name = "column" + std::to_string(d);
      const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
      H5Pset_obj_track_times(dcpl, false);
      hid_t dset = -1;
      if (layout == 0) {
        const hsize_t zero = 0, unlimited = H5S_UNLIMITED, chunk = 64;
        const hid_t space = H5Screate_simple(1, &zero, &unlimited);
        H5Pset_chunk(dcpl, 1, &chunk);
        dset = H5Dcreate2(group, name.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
        H5Sclose(space);
        string_attr(dset, "description", "a description of this column, one sentence long");
        string_attr(dset, "units", "count");
        H5Dset_extent(dset, &rows);
        const hid_t file_space = H5Dget_space(dset);
        const hid_t mem_space = H5Screate_simple(1, &rows, nullptr);
        H5Dwrite(dset, H5T_NATIVE_DOUBLE, mem_space, file_space, H5P_DEFAULT, data.data());
        H5Sclose(mem_space);
        H5Sclose(file_space);
      } else {
        const hid_t space = H5Screate_simple(1, &rows, nullptr);
        H5Pset_layout(dcpl, layout == 1 ? H5D_CONTIGUOUS : H5D_COMPACT);
        dset = H5Dcreate2(group, name.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
        H5Sclose(space);
        string_attr(dset, "description", "a description of this column, one sentence long");
        string_attr(dset, "units", "count");
        H5Dwrite(dset, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data());
      }
      H5Dclose(dset);
      H5Pclose(dcpl);
    }
    H5Gclose(group);
    H5Fclose(file);
  }
  std::filesystem::remove(kPath);
}
BENCHMARK(BM_ColumnDatasets)
    ->ArgsProduct({{0, 1, 2}, {38}})
    ->Args({0, 4})
    ->Args({0, 0})
    ->Unit(benchmark::kMicrosecond);

/// 110 scalar float64 attributes on one group: the resolved configuration of a run file.
void BM_ConfigAttributes(benchmark::State& state) {
  for (auto _ : state) {
    const hid_t file = new_file();
    const hid_t group = H5Gcreate2(file, "config", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    const hid_t space = H5Screate(H5S_SCALAR);
    for (int i = 0; i < 110; ++i) {
      const std::string name = "config_key_" + std::to_string(i);
      const double value = 0.5 * i;
      const hid_t attr = H5Acreate2(group, name.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT);
      H5Awrite(attr, H5T_NATIVE_DOUBLE, &value);
      H5Aclose(attr);
    }
    H5Sclose(space);
    H5Gclose(group);
    H5Fclose(file);
  }
  std::filesystem::remove(kPath);
}
BENCHMARK(BM_ConfigAttributes)->Unit(benchmark::kMicrosecond);

}  // namespace
