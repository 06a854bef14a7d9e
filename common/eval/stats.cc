#include "common/eval/stats.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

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

namespace {

// The percentile interval and p of resampled means (sorted in place).
void Summarise(std::vector<double>& means, double level, BootstrapInterval* r) {
  int below = 0, above = 0, zero = 0;
  for (double m : means) {
    below += m < 0;
    above += m > 0;
    zero += m == 0;
  }
  std::sort(means.begin(), means.end());
  auto quantile = [&](double q) {
    const double h = q * (static_cast<double>(means.size()) - 1);
    const size_t i = static_cast<size_t>(std::floor(h));
    if (i + 1 >= means.size()) return means.back();
    return means[i] + (h - static_cast<double>(i)) * (means[i + 1] - means[i]);
  };
  r->lo = quantile((1 - level) / 2);
  r->hi = quantile((1 + level) / 2);
  r->p = std::min(1.0, 2.0 * (std::min(below, above) + 0.5 * zero + 1) / (r->resamples + 1));
}

}  // namespace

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
  for (double& m : means) {
    double s = 0;
    for (int i = 0; i < r.n; ++i) s += values[static_cast<size_t>(rng.UniformInt(0, r.n - 1))];
    m = s / r.n;
  }
  Summarise(means, level, &r);
  return r;
}

BootstrapInterval ClusteredBootstrapMean(const std::vector<std::vector<double>>& values,
                                         const std::vector<int>& cluster, int resamples, uint64_t seed, double level) {
  BootstrapInterval r;
  r.resamples = std::max(1, resamples);
  r.mean = r.lo = r.hi = kNan;
  const size_t seeds = values.size(), n = cluster.size();
  r.n = static_cast<int>(n);
  if (seeds == 0 || n == 0) return r;
  for (const auto& v : values)
    if (v.size() != n) return r;  // not a complete matrix: no interval
  std::map<int, std::vector<size_t>> by_cluster;
  for (size_t e = 0; e < n; ++e) by_cluster[cluster[e]].push_back(e);
  std::vector<const std::vector<size_t>*> clusters;
  for (const auto& [_, members] : by_cluster) clusters.push_back(&members);
  double sum = 0;
  for (const auto& v : values)
    for (double x : v) sum += x;
  r.mean = sum / static_cast<double>(seeds * n);
  core::Rng rng(seed);
  std::vector<double> means(r.resamples), weight(seeds);
  const int64_t last_seed = static_cast<int64_t>(seeds) - 1, last_cluster = static_cast<int64_t>(clusters.size()) - 1;
  for (double& m : means) {
    std::fill(weight.begin(), weight.end(), 0.0);
    for (size_t s = 0; s < seeds; ++s) weight[static_cast<size_t>(rng.UniformInt(0, last_seed))] += 1;
    double total = 0;
    size_t count = 0;
    for (size_t c = 0; c < clusters.size(); ++c) {
      const auto& members = *clusters[static_cast<size_t>(rng.UniformInt(0, last_cluster))];
      const int64_t last = static_cast<int64_t>(members.size()) - 1;
      for (size_t k = 0; k < members.size(); ++k) {
        const size_t e = members[static_cast<size_t>(rng.UniformInt(0, last))];
        for (size_t s = 0; s < seeds; ++s)
          if (weight[s] > 0) total += weight[s] * values[s][e];
      }
      count += members.size();
    }
    m = total / (static_cast<double>(seeds) * static_cast<double>(count));
  }
  Summarise(means, level, &r);
  return r;
}

std::vector<double> HolmAdjust(const std::vector<double>& p) {
  const size_t m = p.size();
  std::vector<size_t> order(m);
  for (size_t i = 0; i < m; ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return p[a] < p[b]; });
  std::vector<double> out(m);
  double running = 0;
  for (size_t j = 0; j < m; ++j) {
    running = std::max(running, std::min(1.0, static_cast<double>(m - j) * p[order[j]]));
    out[order[j]] = running;
  }
  return out;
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
