# store: where results go. The RunStore interface the runner writes through, its HDF5
# implementation (run files, their atomic publication, index.h5, summary.csv, content hashes;
# docs/HDF5.md) and the statistics of the summary.
add_library(ilgm_store
  run_store.cpp
  hdf5_store.cpp
  h5.cpp
  run_file.cpp
  run_file_layout.cpp
  run_file_read.cpp
  claims.cpp
  index.cpp
  statistics.cpp
)
add_library(ilgm::store ALIAS ilgm_store)
target_link_libraries(ilgm_store PUBLIC ilgm_core ilgm_sim ilgm_learn ilgm_sweep Threads::Threads
                      PRIVATE HDF5::HDF5 ${HDF5_HL_LIBRARIES} Boost::headers ilgm_build_flags)
