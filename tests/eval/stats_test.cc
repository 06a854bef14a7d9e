// Expected values: closed forms of the t quantile for 1, 2 and 4 degrees of
// freedom (tan(pi (p - 1/2)); (2p - 1) / sqrt(2p(1 - p)); the trigonometric
// form of the quartic), the printed t table for the others, binomial tails
// summed by hand, and bootstrap cases whose answer does not depend on the draws.
#include "common/eval/stats.h"

#include <gtest/gtest.h>

#include <cmath>

namespace law::eval {
namespace {

TEST(StudentT, QuantilesMatchClosedFormsAndTables) {
  EXPECT_NEAR(StudentTQuantile(0.975, 1), 12.706204736174696, 1e-9);  // tan(0.475 pi)
  EXPECT_NEAR(StudentTQuantile(0.975, 2), 4.302652729749464, 1e-10);  // 0.95 / sqrt(2 * 0.975 * 0.025)
  EXPECT_NEAR(StudentTQuantile(0.975, 4), 2.7764451051977943, 1e-10);
  EXPECT_NEAR(StudentTQuantile(0.95, 1), 6.313751514675043, 1e-9);  // tan(0.45 pi)
  // Table values (9 significant digits).
  EXPECT_NEAR(StudentTQuantile(0.975, 3), 3.182446305, 1e-8);
  EXPECT_NEAR(StudentTQuantile(0.975, 9), 2.262157163, 1e-8);
  EXPECT_NEAR(StudentTQuantile(0.975, 30), 2.042272456, 1e-8);
  EXPECT_NEAR(StudentTQuantile(0.995, 5), 4.032142984, 1e-8);
  EXPECT_NEAR(StudentTQuantile(0.975, 1000000), 1.959963985, 1e-5);  // the normal's 1.96
  EXPECT_DOUBLE_EQ(StudentTQuantile(0.5, 7), 0.0);
  EXPECT_NEAR(StudentTQuantile(0.025, 2), -4.302652729749464, 1e-10);
}

TEST(StudentT, CdfAndOutOfRange) {
  EXPECT_DOUBLE_EQ(StudentTCdf(0, 3), 0.5);
  EXPECT_NEAR(StudentTCdf(1, 1), 0.75, 1e-14);  // Cauchy: 1/2 + atan(1) / pi
  EXPECT_NEAR(StudentTCdf(-1, 1), 0.25, 1e-14);
  EXPECT_NEAR(StudentTCdf(StudentTQuantile(0.9, 6), 6), 0.9, 1e-12);
  EXPECT_TRUE(std::isnan(StudentTQuantile(0.975, 0)));
  EXPECT_TRUE(std::isnan(StudentTQuantile(1.0, 3)));
  EXPECT_TRUE(std::isnan(StudentTQuantile(0.0, 3)));
}

TEST(MeanWithInterval, StudentIntervalOverSeeds) {
  auto r = MeanWithInterval({1, 2, 3});
  EXPECT_EQ(r.n, 3);
  EXPECT_DOUBLE_EQ(r.mean, 2);
  EXPECT_DOUBLE_EQ(r.sd, 1);
  EXPECT_NEAR(r.half_width, 4.302652729749464 / std::sqrt(3.0), 1e-10);  // t_{0.975, 2} sd / sqrt(3)
  auto two = MeanWithInterval({0.2, 0.4});
  EXPECT_NEAR(two.half_width, 12.706204736174696 * 0.1, 1e-9);  // sd = 0.1 * sqrt(2), / sqrt(2)
  auto one = MeanWithInterval({0.5});
  EXPECT_DOUBLE_EQ(one.mean, 0.5);
  EXPECT_TRUE(std::isnan(one.half_width));
  auto none = MeanWithInterval({});
  EXPECT_EQ(none.n, 0);
  EXPECT_TRUE(std::isnan(none.mean));
}

TEST(BootstrapMean, AllDifferencesEqualGiveAPointInterval) {
  const int b = 999;
  auto r = BootstrapMean(std::vector<double>(20, 0.25), b, 7);
  EXPECT_DOUBLE_EQ(r.mean, 0.25);
  EXPECT_DOUBLE_EQ(r.lo, 0.25);
  EXPECT_DOUBLE_EQ(r.hi, 0.25);
  EXPECT_DOUBLE_EQ(r.p, 2.0 / (b + 1));  // no resampled mean is <= 0: the smallest p
  auto neg = BootstrapMean(std::vector<double>(5, -1.0), b, 7);
  EXPECT_DOUBLE_EQ(neg.p, 2.0 / (b + 1));
  auto zero = BootstrapMean(std::vector<double>(9, 0.0), b, 7);
  EXPECT_DOUBLE_EQ(zero.lo, 0);
  EXPECT_DOUBLE_EQ(zero.hi, 0);
  EXPECT_DOUBLE_EQ(zero.p, 1);
}

TEST(BootstrapMean, TwoValuesSpanTheirRange) {
  // Means of two draws from {0, 1}: 0 (1/4), 0.5 (1/2), 1 (1/4): the 2.5% and
  // 97.5% quantiles are 0 and 1. For {-1, 1}, m* < 0 and m* > 0 each a quarter of
  // the time and m* = 0 half: p = 2 * (1/4 + 1/2 / 2) = 1, up to the draws.
  auto r = BootstrapMean({0, 1}, 10000, 3);
  EXPECT_DOUBLE_EQ(r.mean, 0.5);
  EXPECT_DOUBLE_EQ(r.lo, 0);
  EXPECT_DOUBLE_EQ(r.hi, 1);
  auto s = BootstrapMean({-1, 1}, 10000, 3);
  EXPECT_NEAR(s.p, 1, 0.03);
}

TEST(BootstrapMean, ResampledMeansOfZeroCountHalfToEachSide) {
  // {0, 0, 0, 1}: m* > 0 unless all four draws are 0 ((3/4)^4 = 0.316 of the
  // time, m* = 0), never m* < 0: p = 2 * (0 + 0.316 / 2) = 0.316, not
  // 2 * 0.316 (ties on both sides) nor 2 / (B + 1) (ties on neither).
  auto r = BootstrapMean({0, 0, 0, 1}, 20000, 5);
  EXPECT_NEAR(r.p, 0.316, 0.02);
  EXPECT_DOUBLE_EQ(r.lo, 0);
}

TEST(BootstrapMean, IntervalOfManyValuesIsTheNormalOne) {
  // 0..99: mean 49.5, standard error sqrt((100^2 - 1) / 12) / 10 = 2.8866.
  std::vector<double> v;
  for (int i = 0; i < 100; ++i) v.push_back(i);
  auto r = BootstrapMean(v, 10000, 11);
  EXPECT_NEAR(r.lo, 49.5 - 1.96 * 2.8866, 0.3);
  EXPECT_NEAR(r.hi, 49.5 + 1.96 * 2.8866, 0.3);
  EXPECT_LT(r.p, 0.001);
}

TEST(BootstrapMean, SameSeedSameInterval) {
  std::vector<double> v = {0.1, -0.3, 0.7, 0.2, 0.0, 0.4};
  auto a = BootstrapMean(v, 500, 42), b = BootstrapMean(v, 500, 42), c = BootstrapMean(v, 500, 43);
  EXPECT_EQ(a.lo, b.lo);
  EXPECT_EQ(a.hi, b.hi);
  EXPECT_EQ(a.p, b.p);
  EXPECT_TRUE(a.lo != c.lo || a.hi != c.hi || a.p != c.p);
  auto empty = BootstrapMean({}, 500, 42);
  EXPECT_EQ(empty.n, 0);
  EXPECT_TRUE(std::isnan(empty.lo));
}

TEST(ClusteredBootstrap, EqualValuesGiveAPointAndTheGrandMean) {
  // 2 seeds x 4 episodes in 2 houses, every difference 0.25: every resample's mean is 0.25.
  std::vector<std::vector<double>> v = {{0.25, 0.25, 0.25, 0.25}, {0.25, 0.25, 0.25, 0.25}};
  auto r = ClusteredBootstrapMean(v, {0, 0, 1, 1}, 1000, 3);
  EXPECT_EQ(r.n, 4);
  EXPECT_DOUBLE_EQ(r.mean, 0.25);
  EXPECT_DOUBLE_EQ(r.lo, 0.25);
  EXPECT_DOUBLE_EQ(r.hi, 0.25);
  EXPECT_NEAR(r.p, 2.0 / 1001, 1e-12);  // no resampled mean at or below 0
  // The grand mean over seeds and episodes, not the mean of house means.
  auto g = ClusteredBootstrapMean({{1, 0, 0}, {1, 0, 0}}, {0, 1, 1}, 100, 1);
  EXPECT_DOUBLE_EQ(g.mean, 1.0 / 3);
}

TEST(ClusteredBootstrap, SeedsAreResampled) {
  // One episode, two seeds reading 0 and 1: each resample is the mean of two
  // seed draws, 0 with probability 1/4, 1/2 with 1/2, 1 with 1/4. So the 95%
  // interval is [0, 1], and with 1/4 of the means exactly 0 (half to each side)
  // and none below, p = 2 (B/8 + 1) / (B + 1) ~ 1/4.
  auto r = ClusteredBootstrapMean({{0.0}, {1.0}}, {7}, 20000, 5);
  EXPECT_DOUBLE_EQ(r.mean, 0.5);
  EXPECT_DOUBLE_EQ(r.lo, 0.0);
  EXPECT_DOUBLE_EQ(r.hi, 1.0);
  EXPECT_NEAR(r.p, 0.25, 0.02);
}

TEST(ClusteredBootstrap, HousesWidenTheIntervalAnEpisodeBootstrapUnderstates) {
  // 10 houses of 20 episodes; inside a house every episode has the same value,
  // houses differ (+1 or -1, mean 0.2). Resampling episodes alone treats 200
  // values as independent; resampling houses sees 10.
  std::vector<double> flat;
  std::vector<int> house;
  for (int h = 0; h < 10; ++h)
    for (int e = 0; e < 20; ++e) {
      flat.push_back(h < 6 ? 1.0 : -1.0);
      house.push_back(h);
    }
  auto naive = BootstrapMean(flat, 4000, 2);
  auto clustered = ClusteredBootstrapMean({flat}, house, 4000, 2);
  EXPECT_DOUBLE_EQ(clustered.mean, 0.2);
  // House means +-1 with p = 0.6: sd of the mean of 10 = 2 sqrt(0.24 / 10) = 0.31,
  // against 2 sqrt(0.24 / 200) = 0.069 for 200 independent values.
  EXPECT_NEAR(clustered.hi - clustered.lo, 2 * 1.96 * 0.31, 0.15);
  EXPECT_NEAR(naive.hi - naive.lo, 2 * 1.96 * 0.069, 0.04);
  EXPECT_LT(naive.p, 0.01);
  EXPECT_GT(clustered.p, 0.3);
  // Not a complete matrix: no interval.
  EXPECT_TRUE(std::isnan(ClusteredBootstrapMean({{1, 2}, {1}}, {0, 0}, 10, 1).mean));
}

// Each component alone, in a matrix of 2 seeds x 4 episodes in 2 houses of 2,
// with the answer worked out by hand (the sample variance of the effects).
TEST(VarianceComponents, EachComponentAloneIsFoundAndTheOthersAreZero) {
  const std::vector<int> houses = {0, 0, 1, 1};
  // Seeds only: 0 and 1 (sample variance 0.5).
  auto v = EstimateVarianceComponents({{0, 0, 0, 0}, {1, 1, 1, 1}}, houses);
  EXPECT_DOUBLE_EQ(v.mean, 0.5);
  EXPECT_DOUBLE_EQ(v.seed, 0.5);
  EXPECT_DOUBLE_EQ(v.cluster, 0);
  EXPECT_DOUBLE_EQ(v.episode, 0);
  EXPECT_DOUBLE_EQ(v.residual, 0);
  // Houses only: 0 and 2 (sample variance 2).
  v = EstimateVarianceComponents({{0, 0, 2, 2}, {0, 0, 2, 2}}, houses);
  EXPECT_DOUBLE_EQ(v.seed, 0);
  EXPECT_DOUBLE_EQ(v.cluster, 2);
  EXPECT_DOUBLE_EQ(v.episode, 0);
  EXPECT_DOUBLE_EQ(v.residual, 0);
  // Episodes within a house only: 0 and 2 in each (within-house variance 2).
  v = EstimateVarianceComponents({{0, 2, 0, 2}, {0, 2, 0, 2}}, houses);
  EXPECT_DOUBLE_EQ(v.cluster, 0);
  EXPECT_DOUBLE_EQ(v.episode, 2);
  EXPECT_DOUBLE_EQ(v.residual, 0);
  // Interaction only: +1/-1 flipping with the seed; the mean square 8 / (1 x 3), and
  // the other estimates, negative by it, are 0.
  v = EstimateVarianceComponents({{1, -1, 1, -1}, {-1, 1, -1, 1}}, houses);
  EXPECT_DOUBLE_EQ(v.residual, 8.0 / 3.0);
  EXPECT_DOUBLE_EQ(v.seed, 0);
  EXPECT_DOUBLE_EQ(v.episode, 0);
  EXPECT_DOUBLE_EQ(v.cluster, 0);
  // The grand mean's variance of another design: seed/S + house/H + episode/(H E) + residual/(S H E).
  VarianceComponents c;
  c.seed = 0.08, c.cluster = 0.02, c.episode = 0.2, c.residual = 0.4;
  EXPECT_DOUBLE_EQ(c.MeanVariance(8, 100, 20), 0.08 / 8 + 0.02 / 100 + 0.2 / 2000 + 0.4 / 16000);
  // Too little to estimate from: one seed, one house.
  EXPECT_TRUE(std::isnan(EstimateVarianceComponents({{0, 1, 0, 1}}, houses).seed));
  EXPECT_TRUE(std::isnan(EstimateVarianceComponents({{0, 1}, {1, 0}}, {0, 0}).cluster));
}

TEST(Power, NormalQuantilesAndTheMinimumDetectableDifference) {
  EXPECT_NEAR(NormalQuantile(0.975), 1.959963984540054, 1e-12);
  EXPECT_NEAR(NormalQuantile(0.8), 0.8416212335729143, 1e-12);
  EXPECT_NEAR(NormalQuantile(0.001), -3.090232306167813, 1e-11);
  EXPECT_EQ(NormalQuantile(0.5), 0);
  EXPECT_TRUE(std::isnan(NormalQuantile(1.0)));
  EXPECT_NEAR(MinimumDetectableDifference(0.01, 0.05, 0.8), 0.028015852, 1e-9);
  // Holm's first step over three tests is a test at alpha / 3.
  EXPECT_NEAR(MinimumDetectableDifference(0.01, 0.05 / 3, 0.8), (2.393979 + 0.841621) * 0.01, 1e-6);
}

TEST(Holm, StepDownAdjustment) {
  // Sorted 0.01, 0.02, 0.04, 0.30: x4, x3, x2, x1 = 0.04, 0.06, 0.08, 0.30 (monotone).
  auto a = HolmAdjust({0.04, 0.30, 0.01, 0.02});
  ASSERT_EQ(a.size(), 4u);
  EXPECT_DOUBLE_EQ(a[2], 0.04);
  EXPECT_DOUBLE_EQ(a[3], 0.06);
  EXPECT_DOUBLE_EQ(a[0], 0.08);
  EXPECT_DOUBLE_EQ(a[1], 0.30);
  // Monotonicity: 0.04 x 2 = 0.08 is raised to the first step's 0.03 x 3 = 0.09.
  auto b = HolmAdjust({0.04, 0.03, 0.9});
  EXPECT_DOUBLE_EQ(b[1], 0.09);
  EXPECT_DOUBLE_EQ(b[0], 0.09);
  EXPECT_DOUBLE_EQ(b[2], 0.9);
  EXPECT_TRUE(HolmAdjust({}).empty());
}

TEST(SignTest, ExactBinomialTails) {
  EXPECT_DOUBLE_EQ(SignTestPValue(0, 10), 2.0 / 1024);
  EXPECT_DOUBLE_EQ(SignTestPValue(2, 10), 2.0 * (1 + 10 + 45) / 1024);
  EXPECT_DOUBLE_EQ(SignTestPValue(8, 10), 2.0 * (1 + 10 + 45) / 1024);
  EXPECT_DOUBLE_EQ(SignTestPValue(0, 5), 2.0 / 32);
  EXPECT_NEAR(SignTestPValue(1, 20), 2.0 * (1 + 20) / 1048576, 1e-18);
  EXPECT_DOUBLE_EQ(SignTestPValue(5, 10), 1);  // 2 * P(X <= 5) > 1: capped
  EXPECT_DOUBLE_EQ(SignTestPValue(0, 1), 1);
  EXPECT_DOUBLE_EQ(SignTestPValue(0, 0), 1);
  // Past 1000 trials the tail is summed in log space (values from exact rational sums).
  EXPECT_NEAR(SignTestPValue(480, 1001), 0.20610731083295322, 1e-10);
  EXPECT_NEAR(SignTestPValue(1900, 4000), 0.0016492663751356998, 1e-12);
  EXPECT_DOUBLE_EQ(SignTestPValue(2000, 4000), 1);
}

TEST(SignTest, CountsSignsAndDropsTies) {
  auto s = SignTestOf({1, -2, 0, 3, 0.5, 0});
  EXPECT_EQ(s.positive, 3);
  EXPECT_EQ(s.negative, 1);
  EXPECT_EQ(s.ties, 2);
  EXPECT_DOUBLE_EQ(s.p, 2.0 * (1 + 4) / 16);
}

}  // namespace
}  // namespace law::eval
