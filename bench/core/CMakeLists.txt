ilgm_add_bench(bench_core SOURCES bench_rng.cpp LIBS ilgm_core)
