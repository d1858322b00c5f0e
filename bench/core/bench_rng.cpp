#include <benchmark/benchmark.h>

#include "ilgm/core/rng.hpp"

static void BM_RngUniform01(benchmark::State& state) {
  ilgm::Rng rng(1);
  for (auto _ : state) benchmark::DoNotOptimize(rng.uniform01());
}
BENCHMARK(BM_RngUniform01);
