ilgm_add_test(engine_runner_tests SOURCES runner_test.cpp LIBS ilgm_engine)
