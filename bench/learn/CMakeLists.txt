ilgm_add_bench(bench_learn SOURCES bench_learn.cpp LIBS ilgm_learn)
