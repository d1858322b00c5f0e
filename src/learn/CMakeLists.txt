# The ILGM learning circuit (layers, activations, picking, Hebbian rule) and the learning session
# with test mode. Works against the abstract sim::Environment; no file I/O.
add_library(ilgm_learn layers.cpp circuit.cpp session.cpp memory_sink.cpp babble.cpp)
add_library(ilgm::learn ALIAS ilgm_learn)
target_link_libraries(ilgm_learn PUBLIC ilgm_sim ilgm_core Eigen3::Eigen PRIVATE ilgm_build_flags)
