# The simulated world: arm/hand kinematics, reach, objects, contacts, stability, one attempt.
# Add new sources of this part here.
add_library(ilgm_sim types.cpp world.cpp
  arm_hand_model.cpp kinematics.cpp reach.cpp
  object.cpp contact.cpp stability.cpp)
add_library(ilgm::sim ALIAS ilgm_sim)
target_link_libraries(ilgm_sim PUBLIC ilgm_core Eigen3::Eigen fcl PRIVATE ilgm_build_flags)
