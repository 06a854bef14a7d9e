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

// The variance components of a complete seeds x episodes matrix (values[s][e],
// as ClusteredBootstrapMean takes it) under d[s][e] = mu + a_s + b_h(e) + w_e + r_se:
// seeds (a), clusters of episodes (b: houses), episodes within a cluster (w) and
// what is left (r: the seed x episode interaction and the per-run noise),
// estimated by the method of moments on the two-way layout (seeds x episodes,
// then the episodes' means one-way by cluster); an estimate below 0 is 0.
// NaN when there are fewer than 2 seeds, 2 clusters or a cluster of 2 episodes.
struct VarianceComponents {
  double mean = 0;
  double seed = 0, cluster = 0, episode = 0, residual = 0;
  int seeds = 0, clusters = 0, episodes = 0;  // of the matrix they were estimated from
  // The variance of the grand mean of such a matrix of `seeds` seeds and
  // `clusters` clusters of `per_cluster` episodes each.
  double MeanVariance(int seeds, int clusters, double per_cluster) const;
};
VarianceComponents EstimateVarianceComponents(const std::vector<std::vector<double>>& values,
                                              const std::vector<int>& cluster);

// The standard error ClusteredBootstrapMean reports (its 95% interval's width / 3.92)
// for a seeds x (clusters x per_cluster) matrix drawn from the components with
// Gaussian effects, averaged over `draws` such matrices: the analysis's own
// spread at a planned design. (Resampling seeds, then clusters, then episodes
// within them counts the episodes' variance at two stages, so it is wider than
// the components' MeanVariance says: conservative, and what a test on it sees.)
double SimulatedClusteredBootstrapSe(const VarianceComponents& v, int seeds, int clusters, int per_cluster,
                                     int resamples, int draws, uint64_t seed);

// The standard normal quantile: z with P(Z <= z) = p, p in (0, 1) (NaN otherwise).
double NormalQuantile(double p);
// The smallest true difference a two-sided test at level `alpha` detects with
// probability `power`, for an estimate with standard error `se`:
// (z_{1 - alpha/2} + z_{power}) se.
double MinimumDetectableDifference(double se, double alpha, double power);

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
