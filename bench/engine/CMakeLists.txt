# Storage of results: writing, checking, hashing and indexing run files.
ilgm_add_bench(bench_engine_store SOURCES bench_store.cpp LIBS ilgm_exec ilgm_store)
# The floor under a run file's cost: libhdf5's own cost per dataset and per attribute.
ilgm_add_bench(bench_engine_h5_objects SOURCES bench_h5_objects.cpp LIBS HDF5::HDF5)
# build_index() alone on a results directory: its time and its own peak memory.
add_executable(bench_engine_index_scale index_scale.cpp)
target_link_libraries(bench_engine_index_scale PRIVATE ilgm_sweep ilgm_store ilgm_build_flags)
