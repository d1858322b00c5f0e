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
# Bad input exits with code 2, with a message (WILL_FAIL would pass on any non-zero exit, a
# crash or an internal error included). cmake/expect_exit.cmake checks both:
# ilgm_expect_exit(NAME n REGEX output-regex [TIMEOUT s] [WORKING_DIRECTORY d] COMMAND cmd...)
function(ilgm_expect_exit)
  cmake_parse_arguments(E "" "NAME;REGEX;TIMEOUT;WORKING_DIRECTORY" "COMMAND" ${ARGN})
  if(NOT E_TIMEOUT)
    set(E_TIMEOUT 60)
  endif()
  add_test(NAME ${E_NAME}
           COMMAND ${CMAKE_COMMAND} -DEXIT_CODE=2 "-DOUTPUT_REGEX=${E_REGEX}" -DTIMEOUT=${E_TIMEOUT}
                   -P ${CMAKE_SOURCE_DIR}/cmake/expect_exit.cmake -- ${E_COMMAND})
  set_tests_properties(${E_NAME} PROPERTIES LABELS app)
  if(E_WORKING_DIRECTORY)
    set_tests_properties(${E_NAME} PROPERTIES WORKING_DIRECTORY ${E_WORKING_DIRECTORY})
  endif()
endfunction()
ilgm_expect_exit(NAME app_plan_bad_set
  REGEX "--set: key 'Randomnes': unknown key \\(did you mean 'Randomness'\\?\\)"
  COMMAND $<TARGET_FILE:ilgm> plan ${CMAKE_SOURCE_DIR}/sweeps/default.toml --set Randomnes=1)

# Limits at the door (docs/SWEEPS.md, "Limits"): each refused at once, naming what is wrong.
# A sweep named ".." by its file name would write next to results/.
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/stem/...toml "base = \"SE1a\"\n")
ilgm_expect_exit(NAME app_plan_dotdot_stem
  REGEX "stem/\\.\\.\\.toml: the file name gives the sweep name '\\.\\.'"
  COMMAND $<TARGET_FILE:ilgm> plan ${CMAKE_CURRENT_BINARY_DIR}/stem/...toml)
# A device or a FIFO was read forever (/dev/zero) or blocked (a FIFO without a writer). /dev/null
# stands for the devices (before the fix it read as an empty file; /dev/zero would fill the
# memory until the timeout).
ilgm_expect_exit(NAME app_plan_dev_null TIMEOUT 20
  REGEX "cannot read sweep file '/dev/null': it is not a regular file"
  COMMAND $<TARGET_FILE:ilgm> plan /dev/null)
ilgm_expect_exit(NAME app_plan_fifo TIMEOUT 20 WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
  REGEX "cannot read sweep file 'fifo.toml': it is not a regular file"
  COMMAND sh -c "rm -f fifo.toml && mkfifo fifo.toml && exec \"$1\" plan fifo.toml" sh
          $<TARGET_FILE:ilgm>)
# 10^9 H units passed plan and failed every run with an internal error.
ilgm_expect_exit(NAME app_plan_learner_memory
  REGEX "--set: key 'hand_locMER_code_len': a learner would need about [0-9.]+ GiB, more than the limit of 2\\.0 GiB per learner"
  COMMAND $<TARGET_FILE:ilgm> plan ${CMAKE_SOURCE_DIR}/sweeps/default.toml
          --set hand_locMER_code_len=1000 --set hand_locPAR_code_len=1000
          --set hand_locRAD_code_len=1000)
# ... and the single-learner commands, which ended in an internal error.
foreach(command learn babble)
  ilgm_expect_exit(NAME app_${command}_learner_memory
    REGEX "key 'hand_locMER_code_len': a learner would need about [0-9.]+ GiB, more than the limit of 2\\.0 GiB per learner"
    COMMAND $<TARGET_FILE:ilgm> ${command} --preset SE1a
            --set hand_locMER_code_len=1000 --set hand_locPAR_code_len=1000
            --set hand_locRAD_code_len=1000)
endforeach()

# `ilgm run` end to end with real learners (runs the built program). With ILGM_TEST_HOOKS it
# also checks the fault injection; without, that the program ignores ILGM_INJECT_FAULT.
# cli_resume_test.cpp: resume after SIGKILL and SIGTERM and over damaged or older final files
# (it rewrites a file's attribute with libhdf5), and the run identity across replicates and
# sweeps; pinned_hashes_test.cpp: small runs against the hashes pinned in tests/app/pinned/.
ilgm_add_test(app_cli_run_tests SOURCES cli_run_test.cpp cli_resume_test.cpp pinned_hashes_test.cpp
              cli_sweep_args_test.cpp
              LIBS ilgm_exec ilgm_store HDF5::HDF5)
target_include_directories(app_cli_run_tests PRIVATE ${CMAKE_SOURCE_DIR}/tests/support)
add_dependencies(app_cli_run_tests ilgm)
if(ILGM_TEST_HOOKS)
  target_compile_definitions(app_cli_run_tests PRIVATE ILGM_TEST_HOOKS)
endif()

# Makefile.jobs: the output folder comes from the sweep (its name and [output] dir) unless OUT is
# given, and a local run of two shards writes there; submit (with a fake sbatch) splits the
# shards into arrays below MAX_ARRAY_SIZE with their offsets and ARRAY_LIMIT, and refuses bad values.
add_test(NAME app_makefile_jobs
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/makefile_jobs_test.sh $<TARGET_FILE:ilgm> ${CMAKE_SOURCE_DIR})
set_tests_properties(app_makefile_jobs PROPERTIES LABELS app TIMEOUT 300)
