# libFuzzer targets (-DILGM_FUZZ=ON with clang; tests/fuzz/run_fuzz.sh builds and runs them):
#   fuzz_sweep_file  arbitrary bytes as a sweep file (and a base file, --set flags) for
#                    load_sweep(): bad input is an InputError, never a crash, a hang, a leak,
#                    an InternalError or an expansion past the documented limits.
#   fuzz_run_status  a run file's bytes and its completion record for run_status(): complete
#                    exactly when the record is well formed and matches the bytes; and the
#                    record text for parse_completion_record(): RunError only.
# Not fuzzed: HDF5 parsing of arbitrary bytes. libhdf5 crashes on damaged metadata; ilgm's
# answer is that no file reaches it unverified, which is what fuzz_run_status checks.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "ILGM_FUZZ needs clang (-DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++)")
endif()
if(NOT ILGM_SANITIZE STREQUAL "")
  message(FATAL_ERROR "ILGM_FUZZ brings its own sanitizers (address, undefined); leave ILGM_SANITIZE empty")
endif()

# Coverage feedback and the sanitizers in the code under test: only the libraries the targets
# link (an uninstrumented library would hide its branches and its memory errors from the
# fuzzer). UBSan aborts on the first report, so libFuzzer records it as a crash.
set(ILGM_FUZZ_SANITIZE -fsanitize=address,undefined -fno-sanitize-recover=undefined
                       -fno-omit-frame-pointer)
foreach(lib ilgm_core ilgm_sim ilgm_learn ilgm_sweep ilgm_store)
  target_compile_options(${lib} PRIVATE -fsanitize=fuzzer-no-link ${ILGM_FUZZ_SANITIZE})
endforeach()

# ilgm_add_fuzzer(NAME SOURCE LIBS...): one libFuzzer executable (libFuzzer's main).
function(ilgm_add_fuzzer name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${ARGN} ilgm_build_flags)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer ${ILGM_FUZZ_SANITIZE})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer ${ILGM_FUZZ_SANITIZE})
endfunction()

# The sweep loader is pure logic over the configuration (sweep <- learn <- sim <- core).
ilgm_add_fuzzer(fuzz_sweep_file fuzz_sweep_file.cpp ilgm_sweep ilgm_core)
# run_status() reads bytes and JSON only; HDF5 is linked (ilgm_store) but never called.
ilgm_add_fuzzer(fuzz_run_status fuzz_run_status.cpp ilgm_store ilgm_core)
