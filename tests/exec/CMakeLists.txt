# The concurrent runner: scheduling, the writer thread, failures, stops, CPU accounting.
# (It links libhdf5 to make run files stale by rewriting their attributes.)
ilgm_add_test(exec_tests SOURCES runner_test.cpp LIBS ilgm_exec ilgm_store HDF5::HDF5)
target_include_directories(exec_tests PRIVATE ${CMAKE_SOURCE_DIR}/tests/support)
