// The Student-t quantile and the sample summary of summary.csv.
#include "ilgm/store/statistics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "ilgm/core/units.hpp"

namespace ilgm::engine {
namespace {

// The t factor of a 10-seed confidence interval, t(0.975, 9), checked against the closed form
// of the cdf for odd degrees of freedom: F(t) = 1/2 + (θ + sin θ cos θ (1 + 2/3 cos²θ +
// 8/15 cos⁴θ + 16/35 cos⁶θ)) / π, θ = atan(t / 3). It is 2.26215716279820; the value
// 2.2621571627409915 sometimes quoted has F = 0.9749999999977.
TEST(Statistics, TQuantileOfTenSeeds) {
  const auto cdf9 = [](double t) {
    const double th = std::atan(t / 3.0), c = std::cos(th);
    return 0.5 + (th + std::sin(th) * c *
                           (1 + 2.0 / 3 * c * c + 8.0 / 15 * std::pow(c, 4) +
                            16.0 / 35 * std::pow(c, 6))) /
                     kPi;
  };
  const double t = student_t_quantile(0.975, 9);
  EXPECT_NEAR(t, 2.26215716279820, 1e-13);
  EXPECT_NEAR(cdf9(t), 0.975, 1e-15);
  EXPECT_NEAR(student_t_cdf(t, 9), 0.975, 1e-15);
  EXPECT_NEAR(student_t_quantile(0.025, 9), -t, 1e-15);
  EXPECT_NEAR(student_t_quantile(0.975, 2), 0.95 / std::sqrt(2 * 0.975 * 0.025), 4e-15);
  EXPECT_EQ(student_t_quantile(0.5, 7), 0.0);
}

TEST(Statistics, TQuantileMatchesClosedForms) {
  for (double p : {0.001, 0.025, 0.2, 0.5, 0.8, 0.975, 0.999}) {
    // one degree of freedom is the Cauchy distribution
    EXPECT_NEAR(student_t_quantile(p, 1), std::tan(kPi * (p - 0.5)),
                1e-10 * std::max(1.0, std::fabs(std::tan(kPi * (p - 0.5)))));
    // two: t = (2p - 1) / sqrt(2 p (1 - p))
    EXPECT_NEAR(student_t_quantile(p, 2), (2 * p - 1) / std::sqrt(2 * p * (1 - p)), 1e-10);
  }
}

TEST(Statistics, TQuantileMatchesTableValues) {
  // two-sided 95% critical values t(0.975, df) as printed in statistical tables (6 decimals)
  const std::vector<std::pair<double, double>> table{
      {1, 12.706205}, {2, 4.302653},  {3, 3.182446},  {4, 2.776445},  {5, 2.570582},
      {10, 2.228139}, {20, 2.085963}, {30, 2.042272}, {100, 1.983972}};
  for (const auto& [df, t] : table) {
    EXPECT_NEAR(student_t_quantile(0.975, df), t, 5e-7) << "df = " << df;
    EXPECT_NEAR(student_t_quantile(0.025, df), -t, 5e-7) << "df = " << df;
  }
  // one-sided 90%, df = 7: 1.415 (tables to 3 decimals)
  EXPECT_NEAR(student_t_quantile(0.9, 7), 1.415, 5e-4);
  // large df tends to the normal quantile 1.959964
  EXPECT_NEAR(student_t_quantile(0.975, 1e7), 1.959964, 1e-6);
}

TEST(Statistics, CdfInvertsQuantile) {
  for (double df : {0.5, 1.0, 2.5, 9.0, 60.0}) {
    for (double p : {1e-6, 0.01, 0.3, 0.5, 0.7, 0.99}) {
      EXPECT_NEAR(student_t_cdf(student_t_quantile(p, df), df), p, 1e-12 * std::max(p, 1e-3))
          << "df " << df << " p " << p;
    }
    EXPECT_EQ(student_t_cdf(0.0, df), 0.5);
  }
  EXPECT_THROW(student_t_quantile(1.0, 3), std::logic_error);
  EXPECT_THROW(student_t_quantile(0.5, 0), std::logic_error);
}

TEST(Statistics, SummaryOfASample) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  // 2, 4, 4, 4, 5, 5, 7, 9: mean 5, sample variance 32 / 7
  const SampleSummary s = summarize({2, 4, nan, 4, 4, 5, 5, 7, 9});
  EXPECT_EQ(s.n, 8u);
  EXPECT_DOUBLE_EQ(s.mean, 5.0);
  EXPECT_NEAR(s.sd, std::sqrt(32.0 / 7.0), 1e-14);
  const double half = 2.364624 * std::sqrt(32.0 / 7.0) / std::sqrt(8.0);  // t(0.975, 7)
  EXPECT_NEAR(s.ci95_low, 5.0 - half, 1e-6);
  EXPECT_NEAR(s.ci95_high, 5.0 + half, 1e-6);

  const SampleSummary one = summarize({3.5, nan});
  EXPECT_EQ(one.n, 1u);
  EXPECT_EQ(one.mean, 3.5);
  EXPECT_TRUE(std::isnan(one.sd) && std::isnan(one.ci95_low) && std::isnan(one.ci95_high));

  const SampleSummary none = summarize({nan});
  EXPECT_EQ(none.n, 0u);
  EXPECT_TRUE(std::isnan(none.mean));

  const SampleSummary constant = summarize({0.25, 0.25, 0.25});
  EXPECT_EQ(constant.sd, 0.0);
  EXPECT_EQ(constant.ci95_low, 0.25);
  EXPECT_EQ(constant.ci95_high, 0.25);
}

TEST(Statistics, OnePassAgreesWithTwoPass) {
  // A sample far from zero relative to its spread (mean / sd about 1400), where a naive
  // one-pass sum of squares would lose most digits. Welford's update keeps the mean to about
  // n * 2^-52 relative, and the sd to about n * 2^-52 * mean / sd, of the two-pass values
  // (computed here in long double): the bounds below.
  std::vector<double> values;
  for (int i = 0; i < 1000; ++i) values.push_back(1000.0 + std::sin(i));
  long double sum = 0, squares = 0;
  for (const double v : values) sum += v;
  const long double mean = sum / values.size();
  for (const double v : values) squares += (v - mean) * (v - mean);
  const double sd = static_cast<double>(std::sqrt(squares / (values.size() - 1)));
  const SampleSummary s = summarize(values);
  EXPECT_EQ(s.n, 1000u);
  const double n_eps = 1000 * 0x1p-52;
  EXPECT_NEAR(s.mean, static_cast<double>(mean), n_eps * 1000.0);
  EXPECT_NEAR(s.sd, sd, n_eps * 1000.0);  // n eps (mean / sd) relative to sd
}

}  // namespace
}  // namespace ilgm::engine
