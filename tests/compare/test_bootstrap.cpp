#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <omp.h>
#include <random>
#include <set>

#include "gx/cmp/bootstrap.hpp"
#include "gx/cmp/distances.hpp"

using namespace gx::cmp;

TEST(Quantile, Type7) {
  EXPECT_DOUBLE_EQ(quantile({4, 1, 3, 2}, 0.5), 2.5);
  EXPECT_DOUBLE_EQ(quantile({4, 1, 3, 2}, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(quantile({4, 1, 3, 2}, 1.0), 4.0);
  EXPECT_DOUBLE_EQ(quantile({1, 2, 3, 4, 5}, 0.25), 2.0);
}

TEST(Bootstrap, MeanDifferenceMatchesAnalyticStandardError) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> da(0.0, 1.0), db(1.0, 2.0);
  std::vector<double> a(800), b(600);
  for (auto& x : a) x = da(rng);
  for (auto& x : b) x = db(rng);
  Statistic f = [&](const IndexList& ia, const IndexList& ib) {
    double sa = 0, sb = 0;
    for (auto i : ia) sa += a[i];
    for (auto i : ib) sb += b[i];
    return sb / ib.size() - sa / ia.size();
  };
  BootstrapOptions o;
  o.replicates = 1000;
  const Interval iv = bootstrap_interval(a.size(), b.size(), f, o);
  const double se = std::sqrt(1.0 / 800 + 4.0 / 600);  // sqrt(var_a/na + var_b/nb)
  EXPECT_NEAR(iv.se, se, 0.1 * se);  // bootstrap SE error at B = 1000: ~2-3 %, plus sample-variance error
  EXPECT_LT(iv.lo, iv.value);
  EXPECT_GT(iv.hi, iv.value);
  EXPECT_NEAR(iv.hi - iv.lo, 2 * 1.96 * se, 0.15 * 2 * 1.96 * se);
  // Reproducible and independent of the thread count.
  omp_set_num_threads(1);
  const Interval one = bootstrap_interval(a.size(), b.size(), f, o);
  omp_set_num_threads(2);
  const Interval two = bootstrap_interval(a.size(), b.size(), f, o);
  EXPECT_EQ(one.lo, two.lo);
  EXPECT_EQ(one.hi, two.hi);
  EXPECT_EQ(one.lo, iv.lo);
}

TEST(Bootstrap, ZeroReplicatesGiveNaNInterval) {
  Statistic f = [](const IndexList&, const IndexList&) { return 1.0; };
  BootstrapOptions o;
  o.replicates = 0;
  const Interval iv = bootstrap_interval(3, 3, f, o);
  EXPECT_EQ(iv.value, 1.0);
  EXPECT_TRUE(std::isnan(iv.lo));
}

TEST(NoiseFloor, HalvesAreDisjointAndSized) {
  const std::size_t n = 101;
  Statistic check = [&](const IndexList& h1, const IndexList& h2) {
    std::set<std::size_t> s(h1.begin(), h1.end());
    for (auto i : h2) s.insert(i);
    EXPECT_EQ(h1.size(), 50u);
    EXPECT_EQ(h2.size(), 50u);
    EXPECT_EQ(s.size(), 100u);  // disjoint
    return 0.0;
  };
  const NoiseFloor nf = split_half_noise_floor(n, check, 5, 1);
  EXPECT_EQ(nf.splits, 5);
  EXPECT_EQ(nf.half_size, 50u);
}

TEST(NoiseFloor, W1BetweenHalvesOfOneSampleIsSmall) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> d(0.0, 1.0);
  std::vector<double> x(4000);
  for (auto& v : x) v = d(rng);
  Statistic w = [&](const IndexList& h1, const IndexList& h2) {
    std::vector<double> a, b;
    for (auto i : h1) a.push_back(x[i]);
    for (auto i : h2) b.push_back(x[i]);
    return wasserstein1(a, b);
  };
  const NoiseFloor nf = split_half_noise_floor(x.size(), w, 10, 2);
  // E W1 between two N(0,1) samples of 2000 ~ 0.9 * sqrt(2/2000) ~ 0.03 (order of magnitude).
  EXPECT_GT(nf.mean, 0.005);
  EXPECT_LT(nf.mean, 0.08);
  EXPECT_GT(nf.sd, 0.0);
}
