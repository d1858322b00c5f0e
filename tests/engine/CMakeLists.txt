ilgm_add_test(engine_sweep_tests SOURCES sweep_test.cpp manifest_test.cpp LIBS ilgm_engine)

ilgm_add_test(engine_runner_tests SOURCES runner_test.cpp LIBS ilgm_engine)

# Storage of results: run files, index.h5, summary.csv, content hashes, statistics.
ilgm_add_test(engine_store_tests
  SOURCES run_file_test.cpp publish_test.cpp index_test.cpp statistics_test.cpp h5_attr_test.cpp
          chunk_filter_test.cpp
  LIBS ilgm_engine HDF5::HDF5 ZLIB::ZLIB)
# h5_attr_test.cpp tests the engine's private HDF5 helpers (src/engine/h5.hpp).
target_include_directories(engine_store_tests PRIVATE ${CMAKE_SOURCE_DIR}/src/engine)
# run_file_test.cpp runs `ilgm hash`: building the tests builds the program.
add_dependencies(engine_store_tests ilgm)
