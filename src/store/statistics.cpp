#include "ilgm/store/statistics.hpp"

#include <boost/math/distributions/students_t.hpp>
#include <cmath>
#include <limits>

#include "ilgm/core/error.hpp"

namespace ilgm::engine {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

double student_t_cdf(double t, double df) {
  ILGM_DEMAND(df > 0.0, "student_t_cdf: needs df > 0");
  if (std::isnan(t)) return kNaN;
  if (std::isinf(t)) return t > 0 ? 1.0 : 0.0;
  return boost::math::cdf(boost::math::students_t_distribution<double>(df), t);
}

double student_t_quantile(double p, double df) {
  ILGM_DEMAND(df > 0.0 && p > 0.0 && p < 1.0, "student_t_quantile: needs df > 0, 0 < p < 1");
  return boost::math::quantile(boost::math::students_t_distribution<double>(df), p);
}

void SampleAccumulator::add(double value) {
  if (std::isnan(value)) return;
  ++n_;
  const double delta = value - mean_;
  mean_ += delta / static_cast<double>(n_);
  squares_ += delta * (value - mean_);
}

SampleSummary SampleAccumulator::summary() const {
  SampleSummary s;
  s.n = n_;
  s.mean = n_ == 0 ? kNaN : mean_;
  if (n_ < 2) {
    s.sd = s.ci95_low = s.ci95_high = kNaN;
    return s;
  }
  s.sd = std::sqrt(squares_ / static_cast<double>(n_ - 1));
  const double half = student_t_quantile(0.975, static_cast<double>(n_ - 1)) * s.sd /
                      std::sqrt(static_cast<double>(n_));
  s.ci95_low = s.mean - half;
  s.ci95_high = s.mean + half;
  return s;
}

SampleSummary summarize(const std::vector<double>& values) {
  SampleAccumulator accumulator;
  for (const double v : values) accumulator.add(v);
  return accumulator.summary();
}

}  // namespace ilgm::engine
