# exec: runs many learners concurrently — OpenMP workers, one bounded queue, one writer thread
# that owns every RunStore call, progress lines, signals and the writer's CPU priority.
add_library(ilgm_exec runner.cpp progress.cpp signals.cpp)
add_library(ilgm::exec ALIAS ilgm_exec)
target_link_libraries(ilgm_exec PUBLIC ilgm_core ilgm_learn ilgm_sweep ilgm_store
                      OpenMP::OpenMP_CXX Threads::Threads PRIVATE ilgm_build_flags)
