# The `ilgm` command-line program. Each subcommand lives in its own cmd_<name>.cpp.
add_executable(ilgm main.cpp cli.cpp cmd_presets.cpp cmd_plan.cpp cmd_hash.cpp cmd_status.cpp
  cmd_run.cpp learner.cpp config_args.cpp cmd_attempt.cpp cmd_learn.cpp
  cmd_babble.cpp cmd_report.cpp)
# `ilgm report` finds the analysis package here when python3 does not import it already.
target_compile_definitions(ilgm PRIVATE ILGM_ANALYSIS_DIR="${CMAKE_SOURCE_DIR}/analysis")
target_link_libraries(ilgm PRIVATE ilgm_core ilgm_sim ilgm_learn ilgm_sweep ilgm_store ilgm_exec CLI11::CLI11 ilgm_build_flags)
if(ILGM_TEST_HOOKS)
  target_compile_definitions(ilgm PRIVATE ILGM_TEST_HOOKS)
endif()
