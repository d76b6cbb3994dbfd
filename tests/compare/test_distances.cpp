// Distances against analytic values and brute-force oracles.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "gx/cmp/distances.hpp"
#include "gx/errors.hpp"

using namespace gx::cmp;

namespace {

std::vector<double> normal_sample(std::size_t n, double mu, double sigma, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> d(mu, sigma);
  std::vector<double> v(n);
  for (auto& x : v) x = d(rng);
  return v;
}

// Oracle: integral of |F_a - F_b| by the midpoint rule on a fine grid (independent of the merge).
double w1_grid(const std::vector<double>& a, const std::vector<double>& b, int steps) {
  const double lo = std::min(*std::min_element(a.begin(), a.end()), *std::min_element(b.begin(), b.end()));
  const double hi = std::max(*std::max_element(a.begin(), a.end()), *std::max_element(b.begin(), b.end()));
  const double h = (hi - lo) / steps;
  double s = 0.0;
  for (int k = 0; k < steps; ++k) {
    const double x = lo + (k + 0.5) * h;
    const double fa = std::count_if(a.begin(), a.end(), [&](double v) { return v <= x; }) / double(a.size());
    const double fb = std::count_if(b.begin(), b.end(), [&](double v) { return v <= x; }) / double(b.size());
    s += std::fabs(fa - fb) * h;
  }
  return s;
}

double entropy2(const std::vector<double>& p) {
  double h = 0.0;
  for (double v : p)
    if (v > 0) h -= v * std::log2(v);
  return h;
}

}  // namespace

TEST(Wasserstein1, ShiftedSampleGivesTheShift) {
  auto a = normal_sample(1000, 0.0, 1.0, 1);
  std::vector<double> b = a;
  for (auto& x : b) x += 0.37;
  EXPECT_NEAR(wasserstein1(a, b), 0.37, 1e-12);  // exact: the optimal plan moves every point by 0.37
  EXPECT_NEAR(wasserstein1(b, a), 0.37, 1e-12);
  EXPECT_EQ(wasserstein1(a, a), 0.0);
}

TEST(Wasserstein1, EqualSizesMatchSortedPairing) {
  // For equal n, W1 = mean |a_(i) - b_(i)| (quantile coupling).
  auto a = normal_sample(500, 0.0, 1.0, 2), b = normal_sample(500, 0.3, 1.7, 3);
  auto sa = a, sb = b;
  std::sort(sa.begin(), sa.end());
  std::sort(sb.begin(), sb.end());
  double m = 0.0;
  for (std::size_t i = 0; i < sa.size(); ++i) m += std::fabs(sa[i] - sb[i]);
  EXPECT_NEAR(wasserstein1(a, b), m / sa.size(), 1e-12);
}

TEST(Wasserstein1, UnequalSizesMatchGridIntegral) {
  EXPECT_NEAR(wasserstein1({0.0}, {0.0, 1.0}), 0.5, 1e-15);
  auto a = normal_sample(37, 0.0, 1.0, 4), b = normal_sample(53, 0.5, 2.0, 5);
  // Midpoint rule error ~ (number of jumps) * h: 90 jumps * 1e-5 range-relative.
  EXPECT_NEAR(wasserstein1(a, b), w1_grid(a, b, 400000), 1e-3);
  // Ties across samples.
  EXPECT_NEAR(wasserstein1({1, 1, 2, 3}, {1, 2, 2}), w1_grid({1, 1, 2, 3}, {1, 2, 2}, 200000), 1e-4);
}

TEST(Wasserstein1, EmptyThrows) { EXPECT_THROW(wasserstein1({}, {1.0}), gx::Error); }

TEST(KolmogorovQ, TableValues) {
  // Asymptotic critical values of the Kolmogorov distribution (e.g. Smirnov 1948 table):
  // P(K > 1.2238) = 0.10, P(K > 1.3581) = 0.05, P(K > 1.6276) = 0.01, P(K > 1.9495) = 0.001.
  EXPECT_NEAR(kolmogorov_q(1.2238), 0.10, 2e-4);
  EXPECT_NEAR(kolmogorov_q(1.3581), 0.05, 1e-4);
  EXPECT_NEAR(kolmogorov_q(1.6276), 0.01, 2e-5);
  EXPECT_NEAR(kolmogorov_q(1.9495), 0.001, 2e-6);
  // Small-lambda branch: K(1) = 0.7300003283 (Marsaglia, Tsang & Wang 2003), K(0.5) = 0.0360547563.
  EXPECT_NEAR(kolmogorov_q(1.0), 1.0 - 0.7300003283, 1e-8);
  EXPECT_NEAR(kolmogorov_q(0.5), 1.0 - 0.0360547563, 1e-8);
  EXPECT_EQ(kolmogorov_q(0.0), 1.0);
  // Both series agree at the branch point.
  EXPECT_NEAR(kolmogorov_q(1.18 - 1e-12), kolmogorov_q(1.18), 1e-9);
}

TEST(KsTest, StatisticAndPValue) {
  auto r = ks_test({1, 2, 3}, {4, 5, 6});
  EXPECT_DOUBLE_EQ(r.statistic, 1.0);
  EXPECT_NEAR(r.n_effective, 1.5, 1e-15);
  // Hand value: a = {1,3,5}, b = {2,4}: CDF differences after 1: 1/3, 2: 1/3-1/2, 3: 2/3-1/2,
  // 4: 2/3-1, 5: 0 -> D = 1/3.
  EXPECT_NEAR(ks_test({1, 3, 5}, {2, 4}).statistic, 1.0 / 3.0, 1e-15);
  // Identical samples with ties: D = 0, p = 1.
  auto same = ks_test({1, 1, 2, 2, 3}, {1, 1, 2, 2, 3});
  EXPECT_EQ(same.statistic, 0.0);
  EXPECT_EQ(same.p_value, 1.0);
  // p-value formula: lambda = (sqrt(ne) + 0.12 + 0.11/sqrt(ne)) D.
  auto a = normal_sample(400, 0.0, 1.0, 6), b = normal_sample(300, 0.5, 1.0, 7);
  auto k = ks_test(a, b);
  const double ne = 400.0 * 300.0 / 700.0, sq = std::sqrt(ne);
  EXPECT_NEAR(k.p_value, kolmogorov_q((sq + 0.12 + 0.11 / sq) * k.statistic), 1e-15);
  EXPECT_LT(k.p_value, 0.05);  // a 0.5 sigma shift with these n is detected (power > 0.999)
}

TEST(KsTest, NullDistributionIsCalibrated) {
  // Under H0 about 5 % of p-values fall below 0.05 (binomial sd for 400 trials: 1.1 %).
  int below = 0;
  for (int t = 0; t < 400; ++t)
    below += ks_test(normal_sample(200, 0, 1, 100 + 2 * t), normal_sample(150, 0, 1, 101 + 2 * t)).p_value < 0.05;
  EXPECT_GT(below, 8);
  EXPECT_LT(below, 36);
}

TEST(JsDivergence, AnalyticCases) {
  EXPECT_NEAR(js_divergence({1, 2, 3, 0}, {1, 2, 3, 0}), 0.0, 1e-15);
  EXPECT_NEAR(js_divergence({2, 4, 6}, {1, 2, 3}), 0.0, 1e-15);  // normalised first
  EXPECT_NEAR(js_divergence({1, 0}, {0, 1}), 1.0, 1e-15);        // disjoint supports
  // JS = H(m) - (H(p) + H(q)) / 2 (entropy identity): p = (1, 0), q = (1/2, 1/2).
  EXPECT_NEAR(js_divergence({1, 0}, {0.5, 0.5}), entropy2({0.75, 0.25}) - 0.5 * (0.0 + 1.0), 1e-14);
  const std::vector<double> p{0.1, 0.2, 0.3, 0.4}, q{0.4, 0.3, 0.2, 0.1};
  std::vector<double> m(4);
  for (int i = 0; i < 4; ++i) m[i] = 0.5 * (p[i] + q[i]);
  EXPECT_NEAR(js_divergence(p, q), entropy2(m) - 0.5 * (entropy2(p) + entropy2(q)), 1e-14);
  EXPECT_THROW(js_divergence({1, 2}, {1, 2, 3}), gx::Error);
  EXPECT_THROW(js_divergence({0, 0}, {1, 2}), gx::Error);
  EXPECT_THROW(js_divergence({-1, 2}, {1, 2}), gx::Error);
}

TEST(EnergyDistance, AnalyticCases) {
  std::vector<Point2> a{{0, 0}, {1, 2}, {3, -1}};
  EXPECT_NEAR(energy_distance(a, a), 0.0, 1e-15);
  EXPECT_NEAR(energy_distance({{0, 0}}, {{1, 0}}), 2.0, 1e-15);  // 2|x-y|
  // a = {(0,0),(2,0)}, b = {(1,0)}: 2*1 - (0+2+2+0)/4 - 0 = 1.
  EXPECT_NEAR(energy_distance({{0, 0}, {2, 0}}, {{1, 0}}), 1.0, 1e-15);
  // 3-4-5 triangle: a = {(0,0)}, b = {(3,4)} -> 10.
  EXPECT_NEAR(energy_distance({{0, 0}}, {{3, 4}}), 10.0, 1e-14);
}

TEST(EnergyDistance, SubsampledEstimatorIsCloseAndReproducible) {
  std::mt19937_64 rng(9);
  std::normal_distribution<double> n01(0, 1);
  std::vector<Point2> a(3000), b(3000);
  for (auto& p : a) p = {n01(rng), n01(rng)};
  for (auto& p : b) p = {n01(rng) + 0.5, n01(rng)};
  const double exact = energy_distance_exact(a, b);
  EnergyOptions o;
  o.max_pairs = 1e6;  // 1000 per side
  const double est = energy_distance(a, b, o);
  EXPECT_EQ(est, energy_distance(a, b, o));  // fixed seed
  // Sampling sd of the V-statistic at m = 1000 is ~0.01 here; the exact value is ~0.12.
  EXPECT_NEAR(est, exact, 0.04);
  EXPECT_GT(exact, 0.08);
}
