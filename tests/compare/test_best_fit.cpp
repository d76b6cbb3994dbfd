// BestFit (gx/cmp/best_fit.hpp): weighted_w1 equals wasserstein1 on the expanded samples (oracle);
// the best frame is the one drawn from the experiment's population; a frame from the same
// population is indistinguishable from it, one shifted well beyond the noise is not (p < 0.01).
#include <gtest/gtest.h>

#include <random>

#include "gx/cmp/best_fit.hpp"
#include "gx/cmp/distances.hpp"

using namespace gx::cmp;

TEST(BestFit, WeightedW1EqualsTheExpandedOracle) {
  std::mt19937_64 g(3);
  std::uniform_int_distribution<int> v(0, 12), c(0, 3);
  for (int rep = 0; rep < 20; ++rep) {
    std::vector<double> a(40), b(25);
    for (auto& x : a) x = v(g);
    for (auto& x : b) x = v(g) + 0.5 * (rep % 2);
    std::sort(a.begin(), a.end());
    std::sort(b.begin(), b.end());
    std::vector<uint32_t> ca(a.size()), cb(b.size());
    std::vector<double> ea, eb;
    for (std::size_t i = 0; i < a.size(); ++i) {
      ca[i] = c(g);
      ea.insert(ea.end(), ca[i], a[i]);
    }
    for (std::size_t i = 0; i < b.size(); ++i) {
      cb[i] = c(g) + 1;
      eb.insert(eb.end(), cb[i], b[i]);
    }
    if (ea.empty()) continue;
    EXPECT_NEAR(weighted_w1(a, ca, b, cb), wasserstein1(ea, eb), 1e-12);
  }
}

TEST(BestFit, SetOfIndistinguishableFrames) {
  std::mt19937_64 g(8);
  auto sample = [&](double mean, std::size_t n) {
    std::normal_distribution<double> d(mean, 2.0);
    std::vector<double> s(n);
    for (auto& x : s) x = d(g);
    return s;
  };
  const std::vector<double> exp = sample(6.0, 1000);
  // Frames: means 4, 5, 6, 6, 7.5; the two at 6 come from the experiment's population.
  const std::vector<std::vector<double>> frames = {sample(4.0, 1000), sample(5.0, 1000), sample(6.0, 1000),
                                                   sample(6.0, 1000), sample(7.5, 1000)};
  BestFit fit({200, 0.05, 1});
  fit.compute(exp, frames);
  const BestFitResult& r = fit.result();
  EXPECT_TRUE(r.best == 2 || r.best == 3) << r.best;
  const std::size_t other = r.best == 2 ? 3 : 2;
  auto in = [&](std::size_t k) { return std::find(r.indistinguishable.begin(), r.indistinguishable.end(), k) != r.indistinguishable.end(); };
  EXPECT_TRUE(in(r.best));
  EXPECT_TRUE(in(other)) << "p = " << r.p_value[other];
  for (std::size_t k : {0u, 1u, 4u}) {
    EXPECT_FALSE(in(k)) << k;
    EXPECT_LT(r.p_value[k], 0.01) << k;
  }
}
