# Storage of results: writing, checking, hashing and indexing run files.
ilgm_add_bench(bench_engine_store SOURCES bench_store.cpp LIBS ilgm_engine)
