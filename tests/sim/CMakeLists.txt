ilgm_add_test(sim_kinematics_tests
  SOURCES arm_hand_model_test.cpp kinematics_test.cpp reach_test.cpp
  LIBS ilgm_sim)
