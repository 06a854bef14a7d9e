// Statistics for comparing agents: a mean over seeds with its Student t
// interval, a percentile bootstrap of a mean (over episodes; on per-episode
// differences it is the paired bootstrap), and the exact sign test.
//
// Every function is deterministic: the bootstrap draws from core::Rng with the
// seed it is given, so a report computed twice prints the same intervals.
#pragma once

#include <cstdint>
#include <vector>

namespace law::eval {

// Student's t distribution with `dof` >= 1 degrees of freedom: P(T <= t), and
// the t with P(T <= t) = p for p in (0, 1). NaN for arguments out of range.
double StudentTCdf(double t, int dof);
double StudentTQuantile(double p, int dof);

struct MeanInterval {
  int n = 0;
  double mean = 0;  // NaN when n == 0
  double sd = 0;    // sample standard deviation (n - 1); NaN when n < 2
  // t_{(1 + level) / 2, n - 1} * sd / sqrt(n): the interval is mean ± half_width.
  // NaN when n < 2 (one seed has no interval).
  double half_width = 0;
};
MeanInterval MeanWithInterval(const std::vector<double>& values, double level = 0.95);

struct BootstrapInterval {
  int n = 0;          // values
  int resamples = 0;  // B
  double mean = 0;    // of the values (NaN when n == 0)
  double lo = 0;      // percentile interval of the resampled means at `level`
  double hi = 0;
  // Two-sided p-value of "the mean is 0": 2 * (min(#{m* < 0}, #{m* > 0}) + #{m* = 0} / 2 + 1) / (B + 1),
  // capped at 1. Resampled means of exactly 0 (common when most paired episodes
  // tie, e.g. both agents succeed) count half to each side; the +1 keeps p above
  // 0 (the smallest is 2 / (B + 1)).
  double p = 1;
};
// `resamples` means of n values drawn with replacement from `values`; the
// interval's ends are the (1 - level) / 2 and (1 + level) / 2 quantiles of those
// means (linear interpolation between order statistics). Two calls with the same
// n and seed draw the same indices, so intervals of several metrics of the same
// episodes come from the same resamples.
BootstrapInterval BootstrapMean(const std::vector<double>& values, int resamples, uint64_t seed, double level = 0.95);

// The same for a mean over seeds and episodes grouped in clusters (houses),
// resampling every source of noise: each resample draws S seeds with
// replacement, the clusters with replacement, and within each drawn cluster its
// episodes with replacement (the same episode draws for every drawn seed: seeds
// and episodes are crossed), and takes the mean of values[seed][episode] over
// the drawn pairs. values[s] holds the same episodes for every s (a complete
// matrix); cluster[e] names episode e's cluster (any integers). The interval and
// p are as BootstrapMean's; n is the number of episodes.
BootstrapInterval ClusteredBootstrapMean(const std::vector<std::vector<double>>& values,
                                         const std::vector<int>& cluster, int resamples, uint64_t seed,
                                         double level = 0.95);

// Holm's step-down adjustment of p-values for a family of tests (the adjusted
// p of the i-th smallest is max over j <= i of min(1, (m - j + 1) p_(j))), in
// the order given.
std::vector<double> HolmAdjust(const std::vector<double>& p);

// Exact two-sided binomial test of k of n with p = 1/2:
// min(1, 2 * P(X <= min(k, n - k))). 1 when n == 0.
double SignTestPValue(int k, int n);

struct SignTest {
  int positive = 0;  // differences > 0
  int negative = 0;  // differences < 0
  int ties = 0;      // differences == 0 (or NaN), left out of the test
  double p = 1;      // SignTestPValue(positive, positive + negative)
};
SignTest SignTestOf(const std::vector<double>& differences);

}  // namespace law::eval
