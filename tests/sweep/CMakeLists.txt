# Sweep files, run identity, shards and the manifest.
ilgm_add_test(sweep_tests SOURCES sweep_test.cpp command_line_sweep_test.cpp manifest_test.cpp
              LIBS ilgm_sweep)
target_include_directories(sweep_tests PRIVATE ${CMAKE_SOURCE_DIR}/tests/support)
