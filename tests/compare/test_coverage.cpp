// Coverage study of compare's uncertainty (gx/cmp/bootstrap.hpp), by simulation from populations
// whose distances are known exactly (docs/compare.md, "Uncertainty"):
//   - S6-like: integer scores 0..12, binomial(12, p) rounded to a 1000-entry support (W1, KS);
//   - (W-hat4, Q6)-like: 2D Gaussian clouds, 300 support points each (JS on the fixed grid:
//     the population value is the JS of the supports' smoothed densities, which is the
//     expectation of the sample's smoothed density; energy distance over the supports).
// A sample of n is n uniform draws from a support. For each population pair and n, R repeats:
// bias-corrected estimate, basic bootstrap interval (B replicates), permutation p-value (P).
// Checks: where the population distance exceeds the permutation noise floor, the 95 % interval
// covers it in 90-99 % of repeats; under "same distribution" the p-values are uniform (one-sample
// KS test, p > 0.01). The measured table is printed (docs/compare.md quotes it).
// GX_COVERAGE_REPEATS overrides R (default 400, the minimum).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include <memory>

#include "gx/cmp/ana_bridge.hpp"
#include "gx/cmp/best_fit.hpp"
#include "gx/cmp/bootstrap.hpp"
#include "gx/cmp/distances.hpp"

using namespace gx::cmp;

namespace {

int repeats() {
  const char* e = std::getenv("GX_COVERAGE_REPEATS");
  return e ? std::max(20, std::atoi(e)) : 400;
}

// 1000-entry support of binomial(12, p): value k repeated round(1000 P(k)) times (sum fixed to 1000).
std::vector<double> binomial_support(double p) {
  std::vector<double> pk(13);
  for (int k = 0; k <= 12; ++k) pk[k] = std::exp(std::lgamma(13.0) - std::lgamma(k + 1.0) - std::lgamma(13.0 - k)) *
                                       std::pow(p, k) * std::pow(1 - p, 12 - k);
  std::vector<double> s;
  double cum = 0;
  for (int k = 0; k <= 12; ++k) {
    const auto before = static_cast<long>(std::lround(cum * 1000));
    cum += pk[k];
    const auto after = k == 12 ? 1000L : static_cast<long>(std::lround(cum * 1000));
    for (long i = before; i < after; ++i) s.push_back(k);
  }
  return s;
}

std::vector<Point2> gauss_support(double mx, double my, double sx, double sy, uint64_t seed) {
  std::mt19937_64 g(seed);
  std::normal_distribution<double> nx(mx, sx), ny(my, sy);
  std::vector<Point2> s(300);
  for (auto& p : s) p = {nx(g), ny(g)};
  return s;
}

template <class T>
std::vector<T> draw(const std::vector<T>& support, std::size_t n, std::mt19937_64& g) {
  std::uniform_int_distribution<std::size_t> u(0, support.size() - 1);
  std::vector<T> out(n);
  for (auto& v : out) v = support[u(g)];
  return out;
}

template <class T>
std::vector<T> pick(const std::vector<T>& v, const IndexList& idx) {
  std::vector<T> out(idx.size());
  for (std::size_t k = 0; k < idx.size(); ++k) out[k] = v[idx[k]];
  return out;
}

std::vector<double> dens(const std::vector<Point2>& p) {
  std::vector<double> w(p.size()), q(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) w[i] = p[i][0], q[i] = p[i][1];
  return q6w4_density(w, q, {}).v;
}

// One distance: the statistic on two samples of type T.
template <class T>
struct Case {
  std::string name;
  std::function<double(const std::vector<T>&, const std::vector<T>&)> distance;
  std::vector<T> support_a, support_b;
  // Optional: the same statistic as a callback on index lists into two given samples, computed
  // without copying and sorting every resample (the 1D cases; checked equal to `distance` below).
  std::function<Statistic(const std::vector<T>&, const std::vector<T>&)> fast = nullptr;
};

// W1 and KS of resamples from counts on the presorted samples (O(n) per resample).
struct SortedCounts {
  std::vector<double> x;            // sorted values
  std::vector<std::size_t> rank;    // rank[i]: position of sample element i in x
  explicit SortedCounts(const std::vector<double>& v) : rank(v.size()) {
    std::vector<std::size_t> order(v.size());
    for (std::size_t i = 0; i < v.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](std::size_t p, std::size_t q) { return v[p] < v[q]; });
    for (std::size_t k = 0; k < v.size(); ++k) x.push_back(v[order[k]]), rank[order[k]] = k;
  }
  std::vector<uint32_t> counts(const IndexList& idx) const {
    std::vector<uint32_t> c(x.size(), 0);
    for (auto i : idx) ++c[rank[i]];
    return c;
  }
};

double weighted_ks(const std::vector<double>& a, const std::vector<uint32_t>& ca, const std::vector<double>& b,
                   const std::vector<uint32_t>& cb) {
  double na = 0, nb = 0;
  for (auto v : ca) na += v;
  for (auto v : cb) nb += v;
  double fa = 0, fb = 0, d = 0;
  std::size_t i = 0, j = 0;
  while (i < a.size() || j < b.size()) {
    const double x = j >= b.size() || (i < a.size() && a[i] <= b[j]) ? a[i] : b[j];
    while (i < a.size() && a[i] == x) fa += ca[i++] / na;  // every element at x, then compare
    while (j < b.size() && b[j] == x) fb += cb[j++] / nb;
    d = std::max(d, std::fabs(fa - fb));
  }
  return d;
}

template <class F>
std::function<Statistic(const std::vector<double>&, const std::vector<double>&)> by_counts(F weighted) {
  return [weighted](const std::vector<double>& a, const std::vector<double>& b) {
    auto sa = std::make_shared<SortedCounts>(a), sb = std::make_shared<SortedCounts>(b);
    return Statistic([sa, sb, weighted](const IndexList& ia, const IndexList& ib) {
      return weighted(sa->x, sa->counts(ia), sb->x, sb->counts(ib));
    });
  };
}

struct Tally {
  double truth = 0, covered = 0, covered_basic = 0, covered_pct = 0, mean_est = 0, mean_plugin = 0, floor = 0;
  std::vector<double> p_values;
};

template <class T>
Tally run_case(const Case<T>& c, std::size_t n, int R, uint64_t seed) {
  Tally t;
  t.truth = c.distance(c.support_a, c.support_b);
  std::mt19937_64 g(seed);
  BootstrapOptions bo;  // compare's defaults: B = 200, level 0.95
  PermutationOptions po;
  po.permutations = 100;
  for (int r = 0; r < R; ++r) {
    std::vector<T> a = draw(c.support_a, n, g), b = draw(c.support_b, n, g);
    std::vector<T> pooled = a;
    pooled.insert(pooled.end(), b.begin(), b.end());
    bo.seed = g();
    po.seed = g();
    const Statistic two = c.fast ? c.fast(a, b) : Statistic([&](const IndexList& ia, const IndexList& ib) {
      return c.distance(pick(a, ia), pick(b, ib));
    });
    const Statistic pool = c.fast ? c.fast(pooled, pooled) : Statistic([&](const IndexList& ia, const IndexList& ib) {
      return c.distance(pick(pooled, ia), pick(pooled, ib));
    });
    const Interval iv = bootstrap_interval(n, n, two, bo);
    const PermutationTest pt = permutation_test(n, n, pool, po);
    t.covered += iv.lo <= t.truth && t.truth <= iv.hi;
    t.covered_basic += iv.basic_lo <= t.truth && t.truth <= iv.basic_hi;
    t.covered_pct += iv.pct_lo <= t.truth && t.truth <= iv.pct_hi;
    t.mean_est += iv.estimate;
    t.mean_plugin += iv.value;
    t.floor += pt.null_q95;
    t.p_values.push_back(pt.p_value);
  }
  t.covered /= R;
  t.covered_basic /= R;
  t.covered_pct /= R;
  t.mean_est /= R;
  t.mean_plugin /= R;
  t.floor /= R;
  return t;
}

// One-sample KS test of uniformity of p-values (permutation p-values are discrete, multiples of
// 1/(P+1): compared with the uniform law on those values, mid-step).
double uniformity_p(std::vector<double> p) {
  std::sort(p.begin(), p.end());
  const double n = static_cast<double>(p.size());
  double d = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    d = std::max(d, std::fabs((i + 1) / n - p[i]));
    d = std::max(d, std::fabs(p[i] - i / n));
  }
  // p-values live on a grid of 1/101: allow half a step of discreteness.
  d = std::max(0.0, d - 0.5 / 101.0);
  return kolmogorov_q((std::sqrt(n) + 0.12 + 0.11 / std::sqrt(n)) * d);
}

template <class T>
void study(const std::vector<Case<T>>& cases, const std::vector<std::size_t>& sizes) {
  const int R = repeats();
  std::printf("| distance | n | repeats | population | mean plug-in | mean estimate | noise floor (null 95 %%) | "
              "coverage normal-bc | basic | percentile | p-uniformity (KS p) |\n|---|---|---|---|---|---|---|---|---|---|---|\n");
  uint64_t seed = 1;
  for (const auto& c : cases) {
    for (std::size_t n : sizes) {
      const Tally t = run_case(c, n, R, seed++);
      std::printf("| %s | %zu | %d | %.5f | %.5f | %.5f | %.5f | %.3f | %.3f | %.3f | %.3f |\n", c.name.c_str(), n, R, t.truth,
                  t.mean_plugin, t.mean_est, t.floor, t.covered, t.covered_basic, t.covered_pct,
                  t.truth == 0 ? uniformity_p(t.p_values) : std::nan(""));
      if (t.truth == 0) {
        EXPECT_GT(uniformity_p(t.p_values), 0.01) << c.name << " n=" << n << ": p-values not uniform under the null";
      } else if (t.truth > t.floor) {
        EXPECT_GE(t.covered, 0.90) << c.name << " n=" << n;
        EXPECT_LE(t.covered, 0.99) << c.name << " n=" << n;
      }
    }
  }
}

double w1(const std::vector<double>& a, const std::vector<double>& b) { return wasserstein1(a, b); }
double ks(const std::vector<double>& a, const std::vector<double>& b) { return ks_test(a, b).statistic; }

}  // namespace

TEST(Coverage, S6LikeW1AndKs) {
  const auto a = binomial_support(0.55);
  const auto fw = by_counts(weighted_w1), fk = by_counts(weighted_ks);
  // The fast statistics equal the production ones (here on one pair of samples with ties).
  {
    std::mt19937_64 g(4);
    const auto x = draw(a, 300, g), y = draw(binomial_support(0.6), 200, g);
    IndexList ix(300), iy(200);
    for (std::size_t i = 0; i < 300; ++i) ix[i] = (i * 7) % 300;
    for (std::size_t i = 0; i < 200; ++i) iy[i] = (i * 3) % 200;
    ASSERT_NEAR(fw(x, y)(ix, iy), wasserstein1(pick(x, ix), pick(y, iy)), 1e-12);
    ASSERT_NEAR(fk(x, y)(ix, iy), ks_test(pick(x, ix), pick(y, iy)).statistic, 1e-12);
  }
  std::vector<Case<double>> cases = {
      {"W1(S6) same", w1, a, a, fw},
      {"W1(S6) p .55/.60", w1, a, binomial_support(0.60), fw},
      {"W1(S6) p .55/.70", w1, a, binomial_support(0.70), fw},
      {"KS(S6) same", ks, a, a, fk},
      {"KS(S6) p .55/.60", ks, a, binomial_support(0.60), fk},
      {"KS(S6) p .55/.70", ks, a, binomial_support(0.70), fk},
  };
  study(cases, {300, 1000, 5000});
}

TEST(Coverage, Q6W4LikeJsAndEnergy) {
  const auto a = gauss_support(0.00, 0.40, 0.03, 0.05, 11);
  const auto same = a;
  const auto near = gauss_support(0.01, 0.42, 0.03, 0.05, 12);
  const auto far = gauss_support(-0.03, 0.48, 0.03, 0.05, 13);
  auto js = [](const std::vector<Point2>& x, const std::vector<Point2>& y) { return js_divergence(dens(x), dens(y)); };
  EnergyOptions eo;
  eo.max_pairs = 1.0e6;  // compare's bootstrap setting (1000-point subsamples)
  auto energy = [eo](const std::vector<Point2>& x, const std::vector<Point2>& y) { return energy_distance(x, y, eo); };
  std::vector<Case<Point2>> cases = {
      {"JS(W4,Q6) same", js, a, same},
      {"JS(W4,Q6) near", js, a, near},
      {"JS(W4,Q6) far", js, a, far},
      {"energy(W4,Q6) same", energy, a, same},
      {"energy(W4,Q6) near", energy, a, near},
      {"energy(W4,Q6) far", energy, a, far},
  };
  study(cases, {300, 1000});
}
