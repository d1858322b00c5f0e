# google/benchmark benchmarks, one executable per part: bench_<part>.
# ilgm_add_bench(NAME SOURCES... LIBS...)
function(ilgm_add_bench name)
  cmake_parse_arguments(B "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${B_SOURCES})
  target_link_libraries(${name} PRIVATE ${B_LIBS} benchmark::benchmark_main ilgm_build_flags)
endfunction()
# engine/: the sweep engine as a whole (store, runner), which spans several parts.
foreach(part IN LISTS ILGM_PARTS ITEMS engine)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
