ilgm_add_test(sim_kinematics_tests
  SOURCES arm_hand_model_test.cpp kinematics_test.cpp reach_test.cpp
  LIBS ilgm_sim)
ilgm_add_test(sim_contact_tests SOURCES object_test.cpp contact_test.cpp stability_test.cpp LIBS ilgm_sim)
ilgm_add_test(sim_world_tests SOURCES world_test.cpp LIBS ilgm_sim)
