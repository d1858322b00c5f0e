# engine: sweep files -> run lists, shards, the manifest (and the HDF5 storage, the runner).
add_library(ilgm_engine
  sweep.cpp
  manifest.cpp
)
target_link_libraries(ilgm_engine PUBLIC ilgm_core PRIVATE tomlplusplus::tomlplusplus ilgm_build_flags)
