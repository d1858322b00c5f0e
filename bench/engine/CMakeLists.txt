# Storage of results: writing, checking, hashing and indexing run files.
ilgm_add_bench(bench_engine_store SOURCES bench_store.cpp LIBS ilgm_exec ilgm_store)
# The floor under a run file's cost: libhdf5's own cost per dataset and per attribute.
ilgm_add_bench(bench_engine_h5_objects SOURCES bench_h5_objects.cpp LIBS HDF5::HDF5)
