#include "common/eval/stats.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/core/rng.h"

namespace law::eval {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

// Continued fraction of the regularized incomplete beta function (modified
// Lentz; Numerical Recipes 6.4), converging for x < (a + 1) / (a + b + 2).
double BetaContinuedFraction(double a, double b, double x) {
  constexpr double kTiny = 1e-300, kEps = 1e-16;
  double c = 1, d = 1 - (a + b) * x / (a + 1);
  if (std::fabs(d) < kTiny) d = kTiny;
  d = 1 / d;
  double h = d;
  for (int m = 1; m <= 10000; ++m) {
    const double m2 = 2.0 * m;
    double aa = m * (b - m) * x / ((a + m2 - 1) * (a + m2));
    d = 1 + aa * d;
    if (std::fabs(d) < kTiny) d = kTiny;
    c = 1 + aa / c;
    if (std::fabs(c) < kTiny) c = kTiny;
    d = 1 / d;
    h *= d * c;
    aa = -(a + m) * (a + b + m) * x / ((a + m2) * (a + m2 + 1));
    d = 1 + aa * d;
    if (std::fabs(d) < kTiny) d = kTiny;
    c = 1 + aa / c;
    if (std::fabs(c) < kTiny) c = kTiny;
    d = 1 / d;
    const double del = d * c;
    h *= del;
    if (std::fabs(del - 1) < kEps) break;
  }
  return h;
}

// I_x(a, b).
double RegularizedBeta(double a, double b, double x) {
  if (x <= 0) return 0;
  if (x >= 1) return 1;
  const double front =
      std::exp(std::lgamma(a + b) - std::lgamma(a) - std::lgamma(b) + a * std::log(x) + b * std::log1p(-x));
  if (x < (a + 1) / (a + b + 2)) return front * BetaContinuedFraction(a, b, x) / a;
  return 1 - front * BetaContinuedFraction(b, a, 1 - x) / b;
}

}  // namespace

double StudentTCdf(double t, int dof) {
  if (dof < 1 || std::isnan(t)) return kNan;
  if (std::isinf(t)) return t > 0 ? 1 : 0;
  const double nu = dof;
  const double tail = 0.5 * RegularizedBeta(nu / 2, 0.5, nu / (nu + t * t));  // P(T > |t|)
  return t >= 0 ? 1 - tail : tail;
}

double StudentTQuantile(double p, int dof) {
  if (dof < 1 || !(p > 0 && p < 1)) return kNan;
  if (p < 0.5) return -StudentTQuantile(1 - p, dof);
  if (p == 0.5) return 0;
  double lo = 0, hi = 1;
  while (StudentTCdf(hi, dof) < p && hi < 1e300) hi *= 2;
  for (int i = 0; i < 400 && hi - lo > 1e-14 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (StudentTCdf(mid, dof) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

MeanInterval MeanWithInterval(const std::vector<double>& values, double level) {
  MeanInterval r;
  r.n = static_cast<int>(values.size());
  r.mean = r.sd = r.half_width = kNan;
  if (r.n == 0) return r;
  double sum = 0;
  for (double v : values) sum += v;
  r.mean = sum / r.n;
  if (r.n < 2) return r;
  double ss = 0;
  for (double v : values) ss += (v - r.mean) * (v - r.mean);
  r.sd = std::sqrt(ss / (r.n - 1));
  r.half_width = StudentTQuantile((1 + level) / 2, r.n - 1) * r.sd / std::sqrt(static_cast<double>(r.n));
  return r;
}

BootstrapInterval BootstrapMean(const std::vector<double>& values, int resamples, uint64_t seed, double level) {
  BootstrapInterval r;
  r.n = static_cast<int>(values.size());
  r.resamples = std::max(1, resamples);
  r.mean = r.lo = r.hi = kNan;
  if (r.n == 0) return r;
  double sum = 0;
  for (double v : values) sum += v;
  r.mean = sum / r.n;
  core::Rng rng(seed);
  std::vector<double> means(r.resamples);
  int below = 0, above = 0, zero = 0;
  for (double& m : means) {
    double s = 0;
    for (int i = 0; i < r.n; ++i) s += values[static_cast<size_t>(rng.UniformInt(0, r.n - 1))];
    m = s / r.n;
    below += m < 0;
    above += m > 0;
    zero += m == 0;
  }
  std::sort(means.begin(), means.end());
  auto quantile = [&](double q) {
    const double h = q * (r.resamples - 1);
    const size_t i = static_cast<size_t>(std::floor(h));
    if (i + 1 >= means.size()) return means.back();
    return means[i] + (h - static_cast<double>(i)) * (means[i + 1] - means[i]);
  };
  r.lo = quantile((1 - level) / 2);
  r.hi = quantile((1 + level) / 2);
  r.p = std::min(1.0, 2.0 * (std::min(below, above) + 0.5 * zero + 1) / (r.resamples + 1));
  return r;
}

double SignTestPValue(int k, int n) {
  if (n <= 0) return 1;
  const int m = std::min(k, n - k);
  if (m < 0) return 1;
  if (n <= 1000) {  // sum of C(n, i) (exact while below 2^53), then * 2 / 2^n, exact in binary
    double sum = 0, c = 1;
    for (int i = 0; i <= m; ++i) {
      sum += c;
      c = c * (n - i) / (i + 1);
    }
    return std::min(1.0, std::ldexp(sum, 1 - n));
  }
  double tail = 0;  // 2^n overflows a double: terms in log space
  const double log_norm = std::lgamma(n + 1.0) - n * std::log(2.0);
  for (int i = 0; i <= m; ++i) tail += std::exp(log_norm - std::lgamma(i + 1.0) - std::lgamma(n - i + 1.0));
  return std::min(1.0, 2 * tail);
}

SignTest SignTestOf(const std::vector<double>& differences) {
  SignTest s;
  for (double d : differences) {
    if (d > 0)
      ++s.positive;
    else if (d < 0)
      ++s.negative;
    else
      ++s.ties;
  }
  s.p = SignTestPValue(s.positive, s.positive + s.negative);
  return s;
}

}  // namespace law::eval
