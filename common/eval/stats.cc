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

double VarianceComponents::MeanVariance(int s, int h, double e) const {
  return seed / s + cluster / h + episode / (h * e) + residual / (s * h * e);
}

VarianceComponents EstimateVarianceComponents(const std::vector<std::vector<double>>& values,
                                              const std::vector<int>& cluster) {
  VarianceComponents v;
  v.mean = v.seed = v.cluster = v.episode = v.residual = kNan;
  const size_t S = values.size(), N = cluster.size();
  v.seeds = static_cast<int>(S);
  v.episodes = static_cast<int>(N);
  for (const auto& row : values)
    if (row.size() != N) return v;
  std::map<int, std::vector<size_t>> by_cluster;
  for (size_t e = 0; e < N; ++e) by_cluster[cluster[e]].push_back(e);
  v.clusters = static_cast<int>(by_cluster.size());
  bool pair = false;
  for (const auto& [_, m] : by_cluster) pair |= m.size() >= 2;
  if (S < 2 || by_cluster.size() < 2 || !pair) return v;
  // Two-way layout: seed means, episode means, the grand mean.
  std::vector<double> seed_mean(S, 0.0), episode_mean(N, 0.0);
  double grand = 0;
  for (size_t s = 0; s < S; ++s)
    for (size_t e = 0; e < N; ++e) {
      seed_mean[s] += values[s][e] / static_cast<double>(N);
      episode_mean[e] += values[s][e] / static_cast<double>(S);
      grand += values[s][e];
    }
  grand /= static_cast<double>(S * N);
  double ss_resid = 0, ss_seed = 0;
  for (size_t s = 0; s < S; ++s) {
    ss_seed += (seed_mean[s] - grand) * (seed_mean[s] - grand);
    for (size_t e = 0; e < N; ++e) {
      const double r = values[s][e] - seed_mean[s] - episode_mean[e] + grand;
      ss_resid += r * r;
    }
  }
  const double ms_resid = ss_resid / static_cast<double>((S - 1) * (N - 1));
  const double ms_seed = static_cast<double>(N) * ss_seed / static_cast<double>(S - 1);
  // The episode means one-way by cluster: within (episodes) and between (clusters).
  double ss_within = 0, ss_between = 0, sum_n2 = 0;
  for (const auto& [_, members] : by_cluster) {
    double m = 0;
    for (size_t e : members) m += episode_mean[e];
    m /= static_cast<double>(members.size());
    for (size_t e : members) ss_within += (episode_mean[e] - m) * (episode_mean[e] - m);
    ss_between += static_cast<double>(members.size()) * (m - grand) * (m - grand);
    sum_n2 += static_cast<double>(members.size() * members.size());
  }
  const double H = static_cast<double>(by_cluster.size()), n = static_cast<double>(N);
  const double ms_within = ss_within / (n - H), ms_between = ss_between / (H - 1);
  const double n0 = (n - sum_n2 / n) / (H - 1);  // the effective cluster size of an unbalanced layout
  v.mean = grand;
  v.residual = ms_resid;
  v.seed = std::max(0.0, (ms_seed - ms_resid) / n);
  v.episode = std::max(0.0, ms_within - ms_resid / static_cast<double>(S));
  v.cluster = std::max(0.0, (ms_between - ms_within) / n0);
  return v;
}

double SimulatedClusteredBootstrapSe(const VarianceComponents& v, int seeds, int clusters, int per_cluster,
                                     int resamples, int draws, uint64_t seed) {
  if (seeds < 1 || clusters < 1 || per_cluster < 1 || draws < 1) return kNan;
  core::Rng rng(seed);
  auto normal = [&rng](double var) {  // Box-Muller
    const double u = std::max(rng.Uniform(), 1e-300), w = rng.Uniform();
    return std::sqrt(std::max(0.0, var)) * std::sqrt(-2 * std::log(u)) * std::cos(2 * M_PI * w);
  };
  const size_t n = static_cast<size_t>(clusters) * static_cast<size_t>(per_cluster);
  std::vector<int> cluster(n);
  for (size_t e = 0; e < n; ++e) cluster[e] = static_cast<int>(e / static_cast<size_t>(per_cluster));
  double total = 0;
  for (int d = 0; d < draws; ++d) {
    std::vector<double> a(static_cast<size_t>(seeds)), b(static_cast<size_t>(clusters)), w(n);
    for (double& x : a) x = normal(v.seed);
    for (double& x : b) x = normal(v.cluster);
    for (double& x : w) x = normal(v.episode);
    std::vector<std::vector<double>> values(static_cast<size_t>(seeds), std::vector<double>(n));
    for (size_t s = 0; s < values.size(); ++s)
      for (size_t e = 0; e < n; ++e)
        values[s][e] = a[s] + b[static_cast<size_t>(cluster[e])] + w[e] + normal(v.residual);
    const BootstrapInterval bi = ClusteredBootstrapMean(values, cluster, resamples, rng.NextU64());
    total += (bi.hi - bi.lo) / (2 * NormalQuantile(0.975));
  }
  return total / draws;
}

double NormalQuantile(double p) {
  if (!(p > 0 && p < 1)) return kNan;
  // Acklam's rational approximation, then one Newton step on erfc (|error| < 1e-12).
  static const double a[] = {-3.969683028665376e+01, 2.209460984245205e+02,  -2.759285104469687e+02,
                             1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
  static const double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                             6.680131188771972e+01, -1.328068155288572e+01};
  static const double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                             -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
  static const double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                             3.754408661907416e+00};
  double x;
  if (p < 0.02425) {
    const double q = std::sqrt(-2 * std::log(p));
    x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  } else if (p > 1 - 0.02425) {
    const double q = std::sqrt(-2 * std::log(1 - p));
    x = -(((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
  } else {
    const double q = p - 0.5, r = q * q;
    x = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
        (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1);
  }
  const double e = 0.5 * std::erfc(-x / std::sqrt(2.0)) - p;
  const double u = e * std::sqrt(2 * M_PI) * std::exp(x * x / 2);
  return x - u / (1 + x * u / 2);
}

double MinimumDetectableDifference(double se, double alpha, double power) {
  return (NormalQuantile(1 - alpha / 2) + NormalQuantile(power)) * se;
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
