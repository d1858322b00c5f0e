// ilgm/core/rng.hpp — the project's random numbers.
//
// Every stochastic function in ilgm takes a learner's Rng by reference; there is no global
// generator, no rand(), no Eigen::Random and no std::*_distribution (their algorithms differ
// between standard libraries, which would break bit-identical results across machines).
//
// Rng is PCG32 (O'Neill 2014, XSH-RR output on a 64-bit LCG state with a selectable stream);
// the distributions below are written here so their results are the same everywhere.
// Seeds of runs come from derive_seed(), a SeedSequence-style mixer of
// (master seed, configuration hash, replicate): see docs/SWEEPS.md "Run identity".
#pragma once

#include <cstdint>
#include <initializer_list>

namespace ilgm {

class Rng {
 public:
  /// A generator for `seed` on stream `stream` (streams give independent sequences).
  explicit Rng(std::uint64_t seed = 0x853c49e6748fea9bULL, std::uint64_t stream = 0xda3e39cb94b95bdbULL);

  /// Next raw 32-bit output.
  std::uint32_t next_u32() {
    const std::uint64_t old = state_;
    state_ = old * 6364136223846793005ULL + increment_;
    const auto xorshifted = static_cast<std::uint32_t>(((old >> 18u) ^ old) >> 27u);
    const auto rot = static_cast<std::uint32_t>(old >> 59u);
    return (xorshifted >> rot) | (xorshifted << ((32u - rot) & 31u));
  }
  /// Next raw 64-bit output (two 32-bit draws, high word first).
  std::uint64_t next_u64() {
    const std::uint64_t hi = next_u32();
    return (hi << 32) | next_u32();
  }
  /// Uniform double in [0, 1) with 53 random bits.
  double uniform01() { return static_cast<double>(next_u64() >> 11) * 0x1.0p-53; }
  /// Uniform double in [lo, hi).
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform01(); }
  /// Uniform integer in [0, n), n >= 1, without modulo bias (Lemire's method).
  std::uint32_t uniform_int(std::uint32_t n);
  /// True with probability p.
  bool bernoulli(double p) { return uniform01() < p; }
  /// Standard normal deviate (Box–Muller; the second deviate of each pair is kept).
  double normal();

 private:
  std::uint64_t state_ = 0;
  std::uint64_t increment_ = 0;
  double spare_normal_ = 0.0;
  bool has_spare_ = false;
};

/// SplitMix64 finalizer: a bijective 64-bit mixer.
std::uint64_t mix64(std::uint64_t x);

/// SeedSequence-style derivation: mixes the words in order, so changing any word (or its
/// position) changes the result. Used as derive_seed({master, config_hash, replicate}).
std::uint64_t derive_seed(std::initializer_list<std::uint64_t> words);

}  // namespace ilgm
