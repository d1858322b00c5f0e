ilgm_add_test(learn_tests SOURCES circuit_test.cpp LIBS ilgm_learn)
