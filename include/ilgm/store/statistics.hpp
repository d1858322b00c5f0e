// ilgm/store/statistics.hpp — the across-seed statistics of summary.csv: sample mean,
// standard deviation and the Student-t 95% confidence interval of the mean.
//
// The t distribution is Boost.Math's (boost/math/distributions/students_t.hpp); the tests check
// it against the identities of the t distribution (ν = 1 is Cauchy, ν = 2 has a closed form)
// and published table values.
#pragma once

#include <cstddef>
#include <vector>

namespace ilgm::engine {

/// P(T <= t) for Student's t distribution with `df` > 0 degrees of freedom.
double student_t_cdf(double t, double df);

/// The p-quantile of Student's t with `df` > 0 degrees of freedom, p in (0, 1): the t with
/// student_t_cdf(t, df) = p (Boost.Math: to about 1e-15 relative). Throws InternalError
/// outside the domain.
double student_t_quantile(double p, double df);

/// Summary of one sample (NaN values are left out and not counted).
struct SampleSummary {
  std::size_t n = 0;       ///< values that are not NaN
  double mean = 0.0;       ///< NaN when n = 0
  double sd = 0.0;         ///< sample standard deviation (n - 1 in the denominator); NaN when n < 2
  double ci95_low = 0.0;   ///< mean - t(0.975, n-1) sd / sqrt(n); NaN when n < 2
  double ci95_high = 0.0;  ///< mean + t(0.975, n-1) sd / sqrt(n); NaN when n < 2
};

/// A sample summarised as it arrives, in one pass (Welford's update of the mean and of the sum
/// of squared deviations), so that a summary needs no copy of its sample: the index summarises
/// every (configuration, step, metric) while it reads the runs one at a time. NaN values are
/// left out. Against the two-pass formulas the results differ only in the last bits.
class SampleAccumulator {
 public:
  void add(double value);
  SampleSummary summary() const;

 private:
  std::size_t n_ = 0;
  double mean_ = 0.0;
  double squares_ = 0.0;  ///< sum of squared deviations from the running mean
};

/// Mean, standard deviation and 95% confidence interval of the mean of `values`
/// (SampleAccumulator over them).
SampleSummary summarize(const std::vector<double>& values);

}  // namespace ilgm::engine
