ilgm_add_test(learn_tests SOURCES circuit_test.cpp session_test.cpp reward_map_test.cpp babble_test.cpp
  test_conditions_test.cpp
  LIBS ilgm_learn)
ilgm_add_test(learn_presets_tests SOURCES presets_learn_test.cpp run_options_test.cpp
  LIBS ilgm_learn ilgm_sim)
