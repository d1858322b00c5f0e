#include "ilgm/engine/statistics.hpp"

#include <cmath>
#include <limits>

#include "ilgm/core/error.hpp"

namespace ilgm::engine {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Continued fraction of I_x(a, b) (modified Lentz), valid for x < (a + 1) / (a + b + 2).
double beta_continued_fraction(double x, double a, double b) {
  constexpr double kTiny = 1e-300;
  constexpr double kEps = 1e-16;
  double c = 1.0;
  double d = 1.0 - (a + b) * x / (a + 1.0);
  if (std::fabs(d) < kTiny) d = kTiny;
  d = 1.0 / d;
  double f = d;
  for (int m = 1; m <= 10000; ++m) {
    const double m2 = 2.0 * m;
    // even step: d_{2m} = m (b - m) x / ((a + 2m - 1)(a + 2m))
    double numerator = m * (b - m) * x / ((a + m2 - 1.0) * (a + m2));
    d = 1.0 + numerator * d;
    if (std::fabs(d) < kTiny) d = kTiny;
    c = 1.0 + numerator / c;
    if (std::fabs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    f *= d * c;
    // odd step: d_{2m+1} = -(a + m)(a + b + m) x / ((a + 2m)(a + 2m + 1))
    numerator = -(a + m) * (a + b + m) * x / ((a + m2) * (a + m2 + 1.0));
    d = 1.0 + numerator * d;
    if (std::fabs(d) < kTiny) d = kTiny;
    c = 1.0 + numerator / c;
    if (std::fabs(c) < kTiny) c = kTiny;
    d = 1.0 / d;
    const double delta = d * c;
    f *= delta;
    if (std::fabs(delta - 1.0) < kEps) break;
  }
  return f;
}

}  // namespace

double regularized_incomplete_beta(double x, double a, double b) {
  ILGM_DEMAND(a > 0.0 && b > 0.0 && x >= 0.0 && x <= 1.0,
              "regularized_incomplete_beta: needs a, b > 0 and x in [0, 1]");
  if (x == 0.0 || x == 1.0) return x;
  // x^a (1-x)^b / (a B(a, b)), through logarithms.
  const double log_front =
      std::lgamma(a + b) - std::lgamma(a) - std::lgamma(b) + a * std::log(x) + b * std::log1p(-x);
  if (x < (a + 1.0) / (a + b + 2.0)) {
    return std::exp(log_front) * beta_continued_fraction(x, a, b) / a;
  }
  // Symmetry I_x(a, b) = 1 - I_{1-x}(b, a), where the continued fraction converges fast.
  return 1.0 - std::exp(log_front) * beta_continued_fraction(1.0 - x, b, a) / b;
}

double student_t_cdf(double t, double df) {
  ILGM_DEMAND(df > 0.0, "student_t_cdf: needs df > 0");
  if (std::isnan(t)) return kNaN;
  if (std::isinf(t)) return t > 0 ? 1.0 : 0.0;
  // P(|T| > |t|) = I_{df / (df + t^2)}(df / 2, 1 / 2).
  const double x = df / (df + t * t);
  const double tail = 0.5 * regularized_incomplete_beta(x, 0.5 * df, 0.5);
  return t > 0.0 ? 1.0 - tail : tail;
}

double student_t_quantile(double p, double df) {
  ILGM_DEMAND(df > 0.0 && p > 0.0 && p < 1.0, "student_t_quantile: needs df > 0, 0 < p < 1");
  if (p == 0.5) return 0.0;
  // Solve for the upper tail q = min(p, 1 - p) on t >= 0, using the symmetry of T. Bracket,
  // then Newton steps on the cdf (density below), falling back to bisection.
  const double q = p < 0.5 ? p : 1.0 - p;  // target upper-tail probability P(T > t) = q
  auto upper_tail = [df](double t) {
    return 0.5 * regularized_incomplete_beta(df / (df + t * t), 0.5 * df, 0.5);
  };
  const double log_norm = std::lgamma(0.5 * (df + 1.0)) - std::lgamma(0.5 * df) -
                          0.5 * std::log(df * 3.14159265358979323846);
  auto density = [&](double t) {
    return std::exp(log_norm - 0.5 * (df + 1.0) * std::log1p(t * t / df));
  };
  double lo = 0.0, hi = 1.0;
  while (upper_tail(hi) > q) {
    lo = hi;
    hi *= 2.0;
    ILGM_DEMAND(hi < 1e300, "student_t_quantile: no bracket");
  }
  double t = 0.5 * (lo + hi);
  for (int i = 0; i < 200; ++i) {
    const double f = upper_tail(t) - q;  // decreasing in t
    if (f > 0)
      lo = t;
    else
      hi = t;
    double next = t + f / density(t);  // Newton on -upper_tail
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    if (std::fabs(next - t) <= 1e-14 * std::fabs(next) || hi - lo <= 1e-15 * hi) {
      t = next;
      break;
    }
    t = next;
  }
  return p < 0.5 ? -t : t;
}

SampleSummary summarize(const std::vector<double>& values) {
  SampleSummary s;
  double sum = 0.0;
  for (double v : values) {
    if (std::isnan(v)) continue;
    sum += v;
    ++s.n;
  }
  if (s.n == 0) {
    s.mean = s.sd = s.ci95_low = s.ci95_high = kNaN;
    return s;
  }
  s.mean = sum / static_cast<double>(s.n);
  if (s.n < 2) {
    s.sd = s.ci95_low = s.ci95_high = kNaN;
    return s;
  }
  double squares = 0.0;
  for (double v : values) {
    if (!std::isnan(v)) squares += (v - s.mean) * (v - s.mean);
  }
  s.sd = std::sqrt(squares / static_cast<double>(s.n - 1));
  const double half = student_t_quantile(0.975, static_cast<double>(s.n - 1)) * s.sd /
                      std::sqrt(static_cast<double>(s.n));
  s.ci95_low = s.mean - half;
  s.ci95_high = s.mean + half;
  return s;
}

}  // namespace ilgm::engine
