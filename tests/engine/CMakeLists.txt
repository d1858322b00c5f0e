# Storage of results: run files, index.h5, summary.csv, content hashes, statistics.
ilgm_add_test(engine_store_tests
  SOURCES run_file_test.cpp index_test.cpp statistics_test.cpp
  LIBS ilgm_engine HDF5::HDF5)
