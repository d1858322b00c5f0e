ilgm_add_bench(bench_sim_contact SOURCES bench_contact.cpp LIBS ilgm_sim)
