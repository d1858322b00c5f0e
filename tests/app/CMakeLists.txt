# The command lines of the `ilgm` commands (src/app, the program, not a library).

# The shared flags of the sweep commands, compiled into their test.
ilgm_add_test(app_cli_tests SOURCES cli_test.cpp ${CMAKE_SOURCE_DIR}/src/app/cli.cpp
              LIBS ilgm_core CLI11::CLI11)
target_include_directories(app_cli_tests PRIVATE ${CMAKE_SOURCE_DIR}/src/app)

# Every command's bad arguments, through the built program: exit 2 and the message.
ilgm_add_test(app_cli_args_tests SOURCES cli_args_test.cpp LIBS ilgm_core)
add_dependencies(app_cli_args_tests ilgm)

# `ilgm plan` end to end: the quick-start sweep and a shard of it, and an error that names the key.
add_test(NAME app_plan_default COMMAND ilgm plan ${CMAKE_SOURCE_DIR}/sweeps/default.toml)
set_tests_properties(app_plan_default PROPERTIES LABELS app
                     PASS_REGULAR_EXPRESSION "8 runs \\(2 configurations x 4 replicates\\)")
add_test(NAME app_plan_shard COMMAND ilgm plan ${CMAKE_SOURCE_DIR}/sweeps/default.toml --shard 2 --of 3)
set_tests_properties(app_plan_shard PROPERTIES LABELS app PASS_REGULAR_EXPRESSION "shard 2 of 3: 3 of 8 runs")
add_test(NAME app_plan_bad_set COMMAND ilgm plan ${CMAKE_SOURCE_DIR}/sweeps/default.toml --set Randomnes=1)
set_tests_properties(app_plan_bad_set PROPERTIES LABELS app WILL_FAIL TRUE)
add_test(NAME app_plan_bad_set_message COMMAND ilgm plan ${CMAKE_SOURCE_DIR}/sweeps/default.toml --set Randomnes=1)
set_tests_properties(app_plan_bad_set_message PROPERTIES LABELS app
                     PASS_REGULAR_EXPRESSION "--set: key 'Randomnes': unknown key \\(did you mean 'Randomness'\\?\\)")

# `ilgm run` end to end with real learners (runs the built program). With ILGM_TEST_HOOKS it
# also checks the fault injection; without, that the program ignores ILGM_INJECT_FAULT.
ilgm_add_test(app_cli_run_tests SOURCES cli_run_test.cpp LIBS ilgm_engine)
target_include_directories(app_cli_run_tests PRIVATE ${CMAKE_SOURCE_DIR}/tests/engine)  # temp_dir.hpp
add_dependencies(app_cli_run_tests ilgm)
if(ILGM_TEST_HOOKS)
  target_compile_definitions(app_cli_run_tests PRIVATE ILGM_TEST_HOOKS)
endif()
