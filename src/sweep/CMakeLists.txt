# sweep: sweep files expanded into runs, run identity (keys, seeds), shards, the manifest of a
# results directory. Pure logic over the configuration; no threads, no HDF5.
add_library(ilgm_sweep sweep.cpp manifest.cpp)
add_library(ilgm::sweep ALIAS ilgm_sweep)
# learn: the per-learner memory bound checked at expansion (learner_memory_bytes).
target_link_libraries(ilgm_sweep PUBLIC ilgm_core ilgm_learn
                      PRIVATE tomlplusplus::tomlplusplus ilgm_build_flags)
