ilgm_add_test(core_tests SOURCES rng_test.cpp config_test.cpp hash_test.cpp suggest_test.cpp
              units_test.cpp private_dir_test.cpp LIBS ilgm_core)
