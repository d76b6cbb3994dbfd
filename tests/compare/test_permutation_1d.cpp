// Permutation1D (gx/cmp/permutation_1d.hpp): its statistics equal wasserstein1 and ks_test
// (brute-force oracles), with ties; p-values are uniform under the null and small for a shift;
// results do not depend on the thread count.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "gx/cmp/distances.hpp"
#include "gx/cmp/permutation_1d.hpp"
#include "gx/errors.hpp"

using namespace gx::cmp;

namespace {
std::vector<double> sample(std::size_t n, double shift, bool integer, std::mt19937_64& g) {
  std::normal_distribution<double> d(shift, 2.0);
  std::vector<double> v(n);
  for (auto& x : v) x = integer ? std::round(d(g)) : d(g);
  return v;
}
}  // namespace

TEST(Permutation1D, StatisticsEqualTheOracles) {
  std::mt19937_64 g(5);
  for (bool integer : {false, true})
    for (auto [na, nb] : {std::pair<std::size_t, std::size_t>{50, 80}, {300, 300}, {1000, 37}}) {
      const auto a = sample(na, 0.0, integer, g), b = sample(nb, 0.4, integer, g);
      Permutation1D p({50, 1});
      p.compute(a, b);
      EXPECT_NEAR(p.result().w1.statistic, wasserstein1(a, b), 1e-12) << na << " " << nb << " ties " << integer;
      EXPECT_NEAR(p.result().ks.statistic, ks_test(a, b).statistic, 1e-12) << na << " " << nb << " ties " << integer;
    }
  EXPECT_THROW(Permutation1D().compute({}, {1.0}), gx::Error);
  EXPECT_THROW(Permutation1D().compute({std::nan("")}, {1.0}), gx::Error);
}

TEST(Permutation1D, PValuesUnderTheNullAndAShift) {
  std::mt19937_64 g(9);
  std::vector<double> p;
  for (int r = 0; r < 300; ++r) {
    Permutation1D perm({99, static_cast<uint64_t>(r)});
    perm.compute(sample(120, 0.0, true, g), sample(150, 0.0, true, g));
    p.push_back(perm.result().w1.p_value);
  }
  // Uniform on {1/100, ..., 1}: the fraction below 0.05 and the mean.
  const double below = std::count_if(p.begin(), p.end(), [](double v) { return v <= 0.05; }) / 300.0;
  double mean = 0;
  for (double v : p) mean += v / 300.0;
  EXPECT_NEAR(below, 0.05, 0.035);
  EXPECT_NEAR(mean, 0.505, 0.05);
  Permutation1D shifted({199, 3});
  shifted.compute(sample(500, 0.0, false, g), sample(500, 1.0, false, g));
  EXPECT_LE(shifted.result().w1.p_value, 0.01);
  EXPECT_LE(shifted.result().ks.p_value, 0.01);
  EXPECT_GT(shifted.result().w1.statistic, shifted.result().w1.null_q95);
}

TEST(Permutation1D, IndependentOfThreads) {
  std::mt19937_64 g(2);
  const auto a = sample(400, 0.0, false, g), b = sample(300, 0.2, false, g);
  Permutation1D one({200, 4}), two({200, 4});
  omp_set_num_threads(1);
  one.compute(a, b);
  omp_set_num_threads(2);
  two.compute(a, b);
  EXPECT_EQ(one.result().w1.p_value, two.result().w1.p_value);
  EXPECT_EQ(one.result().ks.null_q95, two.result().ks.null_q95);
}
