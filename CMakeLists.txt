cmake_minimum_required(VERSION 3.20)
project(ilgm VERSION 0.1.0 LANGUAGES C CXX)

# ---- options -----------------------------------------------------------------------------
option(ILGM_BUILD_TESTS "Build the GoogleTest suite" ON)
option(ILGM_BUILD_BENCH "Build the google/benchmark benchmarks" ON)
# Test-only hooks compiled into the program: ILGM_INJECT_FAULT (`ilgm run` fails chosen runs on
# purpose). Off in a plain build, which then ignores the variable; scripts/test.sh turns it on.
option(ILGM_TEST_HOOKS "Compile in test-only hooks (ILGM_INJECT_FAULT fault injection)" OFF)
set(ILGM_SANITIZE "" CACHE STRING "Sanitizer build: '', 'address' (address+undefined) or 'thread'")
# libFuzzer targets (tests/fuzz, run by tests/fuzz/run_fuzz.sh): clang only. The libraries they
# link are instrumented there; nothing else in the build changes.
option(ILGM_FUZZ "Build the libFuzzer targets of tests/fuzz (clang)" OFF)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# ---- dependencies (imported targets only) ------------------------------------------------
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(fcl REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(HDF5 REQUIRED COMPONENTS C HL)
find_package(PkgConfig REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
find_package(CLI11 CONFIG REQUIRED)                      # command lines (Debian libcli11-dev)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)         # SHA-256 (libssl-dev's libcrypto)
find_package(Boost 1.74 REQUIRED CONFIG)                 # Boost.Math's Student t (header-only)

# Warnings and sanitizers, applied through one interface target every ilgm target links.
add_library(ilgm_build_flags INTERFACE)
target_compile_options(ilgm_build_flags INTERFACE -Wall -Wextra -Werror=return-type -Wno-unknown-pragmas)
# Eigen stays single-threaded: learners run one per OpenMP thread.
target_compile_definitions(ilgm_build_flags INTERFACE EIGEN_DONT_PARALLELIZE)
if(ILGM_SANITIZE STREQUAL "address")
  target_compile_options(ilgm_build_flags INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  target_link_options(ilgm_build_flags INTERFACE -fsanitize=address,undefined)
elseif(ILGM_SANITIZE STREQUAL "thread")
  target_compile_options(ilgm_build_flags INTERFACE -fsanitize=thread -fno-omit-frame-pointer)
  target_link_options(ilgm_build_flags INTERFACE -fsanitize=thread)
elseif(NOT ILGM_SANITIZE STREQUAL "")
  message(FATAL_ERROR "ILGM_SANITIZE must be '', 'address' or 'thread' (got '${ILGM_SANITIZE}')")
endif()

# Provenance recorded in every result file.
execute_process(COMMAND git rev-parse HEAD WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                OUTPUT_VARIABLE ILGM_GIT_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT ILGM_GIT_COMMIT)
  set(ILGM_GIT_COMMIT "unknown")
endif()
# Dirty flag: 1 if tracked files differ from the commit, 0 if not, -1 if unknown (no git).
# Both are taken when CMake configures; a change of the git index (commit, add) re-configures.
set(ILGM_GIT_DIRTY -1)
if(NOT ILGM_GIT_COMMIT STREQUAL "unknown")
  execute_process(COMMAND git --no-optional-locks status --porcelain --untracked-files=no
                  WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} RESULT_VARIABLE ILGM_GIT_STATUS_RC
                  OUTPUT_VARIABLE ILGM_GIT_STATUS ERROR_QUIET)
  if(ILGM_GIT_STATUS_RC EQUAL 0)
    if(ILGM_GIT_STATUS STREQUAL "")
      set(ILGM_GIT_DIRTY 0)
    else()
      set(ILGM_GIT_DIRTY 1)
    endif()
  endif()
  execute_process(COMMAND git rev-parse --path-format=absolute --git-path index
                  WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} OUTPUT_VARIABLE ILGM_GIT_INDEX
                  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  if(ILGM_GIT_INDEX AND EXISTS ${ILGM_GIT_INDEX})
    set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${ILGM_GIT_INDEX})
  endif()
endif()
configure_file(cmake/build_info.hpp.in ${CMAKE_BINARY_DIR}/generated/ilgm/build_info.hpp @ONLY)

# ---- the parts of the system: include/ilgm/<part>, src/<part>, tests/<part> --------------
# core (configuration, random numbers, errors) <- sim (arm, hand, objects, contacts, stability)
# <- learn (the ILGM circuit and sessions) <- sweep (sweep files, run identity, the manifest)
# <- store (the RunStore interface and its HDF5 results) <- exec (the concurrent runner)
# <- app (the CLI). The three engine parts share the namespace ilgm::engine. Each part is one
# library, ilgm::<part>, linking only the parts below it; tests/layering checks every include.
set(ILGM_PARTS core sim learn sweep store exec)
foreach(part IN LISTS ILGM_PARTS)
  if(EXISTS ${CMAKE_SOURCE_DIR}/src/${part}/CMakeLists.txt)
    add_subdirectory(src/${part})
  endif()
endforeach()
add_subdirectory(src/app)

if(ILGM_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  # ilgm_add_test(NAME part SOURCES... LIBS...): one GoogleTest executable registered with CTest.
  function(ilgm_add_test name)
    cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
    add_executable(${name} ${T_SOURCES})
    target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest_main ilgm_build_flags)
    target_compile_definitions(${name} PRIVATE ILGM_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                                                ILGM_BINARY_DIR="${CMAKE_BINARY_DIR}")
    # The part (tests/<part>) becomes the CTest label: `ctest -L engine`.
    get_filename_component(part ${CMAKE_CURRENT_SOURCE_DIR} NAME)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
                         PROPERTIES LABELS ${part} ENVIRONMENT "OMP_NUM_THREADS=2")
  endfunction()
  foreach(part IN LISTS ILGM_PARTS ITEMS app)
    if(EXISTS ${CMAKE_SOURCE_DIR}/tests/${part}/CMakeLists.txt)
      add_subdirectory(tests/${part})
    endif()
  endforeach()
  # The layering above, include by include: a header of a higher part included from a lower one
  # (or a part that is not listed) fails this test.
  add_test(NAME layering COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/layering/check_layering.py
                                 ${CMAKE_SOURCE_DIR} ${ILGM_PARTS} app)
  set_tests_properties(layering PROPERTIES LABELS layering)
  # The results folder under concurrent runs, kills, planted links, damaged bytes, a full disk
  # and a read-only folder (tests/faults): the Release build's binary only, as sanitizers would
  # make its hundreds of processes slow without checking anything the unit tests do not.
  if(NOT ILGM_SANITIZE)
    add_test(NAME faults COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider
                                 ${CMAKE_SOURCE_DIR}/tests/faults)
    set_tests_properties(faults PROPERTIES LABELS faults TIMEOUT 1500
                         ENVIRONMENT "ILGM=$<TARGET_FILE:ilgm>;OMP_NUM_THREADS=2")
  endif()
endif()

if(ILGM_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

if(ILGM_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
