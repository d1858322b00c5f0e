ilgm_add_bench(bench_sim_kinematics SOURCES bench_kinematics.cpp LIBS ilgm_sim)
ilgm_add_bench(bench_sim_contact SOURCES bench_contact.cpp LIBS ilgm_sim)
ilgm_add_bench(bench_sim_attempt SOURCES bench_attempt.cpp LIBS ilgm_sim ilgm_learn)
