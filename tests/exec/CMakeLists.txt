# The concurrent runner: scheduling, the writer thread, failures, stops, CPU accounting.
ilgm_add_test(exec_tests SOURCES runner_test.cpp LIBS ilgm_exec ilgm_store)
target_include_directories(exec_tests PRIVATE ${CMAKE_SOURCE_DIR}/tests/support)
