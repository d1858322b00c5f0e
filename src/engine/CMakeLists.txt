# The batch engine: sweeps, run identity, the runner, HDF5 results.
add_library(ilgm_engine progress.cpp signals.cpp runner.cpp)
target_link_libraries(ilgm_engine PUBLIC ilgm_core ilgm_sim OpenMP::OpenMP_CXX Threads::Threads
                      PRIVATE ilgm_build_flags)
