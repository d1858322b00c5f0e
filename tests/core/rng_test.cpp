#include "ilgm/core/rng.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace ilgm {
namespace {

TEST(Rng, SameSeedSameSequenceDifferentSeedDifferent) {
  Rng a(42), b(42), c(43);
  int differ = 0;
  for (int i = 0; i < 1000; ++i) {
    const auto x = a.next_u32();
    EXPECT_EQ(x, b.next_u32());
    differ += (x != c.next_u32());
  }
  EXPECT_GT(differ, 990);
}

TEST(Rng, Pcg32MatchesReferenceSequence) {
  // pcg32 reference output for seed 42, stream 54 (pcg32-global-demo of the PCG C library).
  Rng rng(42, 54);
  const std::vector<std::uint32_t> expected{0xa15c02b7, 0x7b47f409, 0xba1d3330, 0x83d2f293,
                                            0xbfa4784b, 0xcbed606e};
  for (auto e : expected) EXPECT_EQ(rng.next_u32(), e);
}

TEST(Rng, Uniform01MomentsAndRange) {
  Rng rng(7);
  const int n = 200000;
  double sum = 0, sum2 = 0;
  for (int i = 0; i < n; ++i) {
    const double u = rng.uniform01();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    sum += u;
    sum2 += u * u;
  }
  const double mean = sum / n, var = sum2 / n - mean * mean;
  EXPECT_NEAR(mean, 0.5, 0.005);
  EXPECT_NEAR(var, 1.0 / 12.0, 0.002);
}

TEST(Rng, UniformIntIsUnbiasedChiSquare) {
  Rng rng(11);
  const std::uint32_t k = 7;
  const int n = 70000;
  std::vector<int> counts(k, 0);
  for (int i = 0; i < n; ++i) {
    const auto x = rng.uniform_int(k);
    ASSERT_LT(x, k);
    ++counts[x];
  }
  double chi2 = 0;
  for (int c : counts) chi2 += (c - n / double(k)) * (c - n / double(k)) / (n / double(k));
  EXPECT_LT(chi2, 22.46);  // chi-square 6 dof, p = 0.001
  EXPECT_EQ(rng.uniform_int(1), 0u);
}

TEST(Rng, NormalMoments) {
  Rng rng(3);
  const int n = 200000;
  double sum = 0, sum2 = 0;
  for (int i = 0; i < n; ++i) {
    const double z = rng.normal();
    sum += z;
    sum2 += z * z;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.01);
  EXPECT_NEAR(sum2 / n, 1.0, 0.01);
}

TEST(DeriveSeed, DependsOnEveryWordAndItsPosition) {
  const auto base = derive_seed({1, 2, 3});
  EXPECT_EQ(base, derive_seed({1, 2, 3}));
  EXPECT_NE(base, derive_seed({1, 2, 4}));
  EXPECT_NE(base, derive_seed({0, 2, 3}));
  EXPECT_NE(base, derive_seed({2, 1, 3}));
  EXPECT_NE(base, derive_seed({1, 2, 3, 0}));
}

}  // namespace
}  // namespace ilgm
