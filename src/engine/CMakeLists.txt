# The batch engine: sweeps, runs, and their HDF5 results.
# Storage of results (run files, index.h5, summary.csv, content hashes; docs/HDF5.md).
add_library(ilgm_engine
  h5.cpp
  run_file.cpp
  run_file_layout.cpp
  run_file_read.cpp
  index.cpp
  statistics.cpp)
target_link_libraries(ilgm_engine PUBLIC ilgm_core ilgm_sim PRIVATE HDF5::HDF5 ilgm_build_flags)
