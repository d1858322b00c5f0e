# engine: sweep files -> run lists, shards, the manifest; the runner (threads, writer thread,
# progress, signals); the storage of results (run files, index.h5, summary.csv, content hashes;
# docs/HDF5.md).
add_library(ilgm_engine
  sweep.cpp
  manifest.cpp
  progress.cpp
  signals.cpp
  runner.cpp
  thread_priority.cpp
  hdf5_store.cpp
  publisher.cpp
  h5.cpp
  chunk_filter.cpp
  attempt_chunks.cpp
  run_file.cpp
  run_file_layout.cpp
  run_file_read.cpp
  index.cpp
  statistics.cpp
)
target_link_libraries(ilgm_engine PUBLIC ilgm_core ilgm_sim ilgm_learn OpenMP::OpenMP_CXX Threads::Threads
                      PRIVATE tomlplusplus::tomlplusplus HDF5::HDF5 PkgConfig::LIBDEFLATE Boost::headers
                              ilgm_build_flags)
