ilgm_add_test(sim_contact_tests SOURCES object_test.cpp contact_test.cpp stability_test.cpp LIBS ilgm_sim)
