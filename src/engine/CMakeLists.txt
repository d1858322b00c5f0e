# engine: sweep files -> run lists, shards, the manifest; the runner (threads, writer thread,
# progress, signals); the HDF5 storage.
add_library(ilgm_engine
  sweep.cpp
  manifest.cpp
  progress.cpp
  signals.cpp
  runner.cpp
)
target_link_libraries(ilgm_engine PUBLIC ilgm_core ilgm_sim OpenMP::OpenMP_CXX Threads::Threads
                      PRIVATE tomlplusplus::tomlplusplus ilgm_build_flags)
