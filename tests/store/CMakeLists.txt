# Storage of results: run files, index.h5, summary.csv, content hashes, statistics.
ilgm_add_test(store_tests
  SOURCES run_file_test.cpp publish_test.cpp index_test.cpp statistics_test.cpp h5_attr_test.cpp
  LIBS ilgm_store ilgm_exec HDF5::HDF5)
# h5_attr_test.cpp tests the store's private HDF5 helpers (src/store/h5.hpp).
target_include_directories(store_tests PRIVATE ${CMAKE_SOURCE_DIR}/src/store
                                               ${CMAKE_SOURCE_DIR}/tests/support)
# run_file_test.cpp runs `ilgm hash`: building the tests builds the program.
add_dependencies(store_tests ilgm)

