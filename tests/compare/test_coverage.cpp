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
// GX_COVERAGE_REPEATS overrides R (default 400). Below 400 the table is printed but not checked
// (too few repeats to tell 0.90 from 0.95): tools/sanitize.sh runs it that way, for memory errors.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include <map>
#include <memory>
#include <utility>

#include "gx/ana/histogram.hpp"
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
  // Statistics that subsample (compare's energy distance, 500 points a side): the full-size
  // plug-in, and the subsample size m; the replicates are scaled as compare scales them.
  std::function<Statistic(const std::vector<T>&, const std::vector<T>&)> full = nullptr;
  std::size_t subsample = 0;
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
Tally run_case(const Case<T>& c, std::size_t n, int R, uint64_t seed, int permutations) {
  Tally t;
  t.truth = c.distance(c.support_a, c.support_b);
  std::mt19937_64 g(seed);
  BootstrapOptions bo;  // compare's defaults: B = 200, level 0.95
  PermutationOptions po;
  po.permutations = permutations;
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
    BootstrapOptions bopt = bo;
    Statistic plug;
    if (c.full && c.subsample && n > c.subsample) {
      bopt.subsample_ratio = static_cast<double>(c.subsample) / static_cast<double>(n);  // equal sides
      plug = c.full(a, b);
    }
    const Interval iv = bootstrap_interval(n, n, two, bopt, plug ? &plug : nullptr);
    PermutationTest pt = permutation_test(n, n, pool, po);
    pt.null_q95 *= bopt.subsample_ratio;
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
double uniformity_p(std::vector<double> p, double step) {
  std::sort(p.begin(), p.end());
  const double n = static_cast<double>(p.size());
  double d = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    d = std::max(d, std::fabs((i + 1) / n - p[i]));
    d = std::max(d, std::fabs(p[i] - i / n));
  }
  // p-values live on a grid of 1/(P+1): allow half a step of discreteness.
  d = std::max(0.0, d - 0.5 * step);
  return kolmogorov_q((std::sqrt(n) + 0.12 + 0.11 / std::sqrt(n)) * d);
}

template <class T>
void study(const std::vector<Case<T>>& cases, const std::vector<std::size_t>& sizes, int permutations) {
  const int R = repeats();
  std::printf("| distance | n | repeats | population | mean plug-in | mean estimate | noise floor (null 95 %%) | "
              "coverage normal-bc | basic | percentile | p-uniformity (KS p) |\n|---|---|---|---|---|---|---|---|---|---|---|\n");
  uint64_t seed = 1;
  for (const auto& c : cases) {
    for (std::size_t n : sizes) {
      const Tally t = run_case(c, n, R, seed++, permutations);
      std::printf("| %s | %zu | %d | %.5f | %.5f | %.5f | %.5f | %.3f | %.3f | %.3f | %.3f |\n", c.name.c_str(), n, R, t.truth,
                  t.mean_plugin, t.mean_est, t.floor, t.covered, t.covered_basic, t.covered_pct,
                  t.truth == 0 ? uniformity_p(t.p_values, 1.0 / (permutations + 1)) : std::nan(""));
      if (R < 400) continue;  // too few repeats to check (see the header)
      if (t.truth == 0) {
        EXPECT_GT(uniformity_p(t.p_values, 1.0 / (permutations + 1)), 0.01) << c.name << " n=" << n << ": p-values not uniform under the null";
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
  study(cases, {300, 1000, 5000}, 100);
}

// The exact energy V-statistic of resamples from multiplicities over the pooled supports: the
// sample's points are support points, so E = 2 sum wa_i wb_j D_ij - sum wa wa D - sum wb wb D with
// D the support distance matrix (O(M^2) per resample whatever n; checked equal to energy_distance).
struct SupportEnergy {
  std::vector<Point2> pts;
  std::map<std::pair<double, double>, std::size_t> index;
  std::vector<double> dist;  // M x M
  SupportEnergy(const std::vector<Point2>& a, const std::vector<Point2>& b) {
    for (const auto* s : {&a, &b})
      for (const Point2& p : *s)
        if (index.emplace(std::make_pair(p[0], p[1]), pts.size()).second) pts.push_back(p);
    const std::size_t m = pts.size();
    dist.resize(m * m);
    for (std::size_t i = 0; i < m; ++i)
      for (std::size_t j = 0; j < m; ++j) dist[i * m + j] = std::hypot(pts[i][0] - pts[j][0], pts[i][1] - pts[j][1]);
  }
  // Support index of every element of a sample (looked up once per sample, not per resample).
  std::vector<std::size_t> support_of(const std::vector<Point2>& sample) const {
    std::vector<std::size_t> k(sample.size());
    for (std::size_t i = 0; i < sample.size(); ++i) k[i] = index.at({sample[i][0], sample[i][1]});
    return k;
  }
  std::vector<double> weights(const std::vector<std::size_t>& support, const IndexList& idx) const {
    std::vector<double> w(pts.size(), 0.0);
    for (auto i : idx) w[support[i]] += 1.0 / static_cast<double>(idx.size());
    return w;
  }
  double energy(const std::vector<double>& wa, const std::vector<double>& wb) const {
    const std::size_t m = pts.size();
    std::vector<std::size_t> na, nb;  // support points present in each resample
    for (std::size_t i = 0; i < m; ++i) {
      if (wa[i] > 0) na.push_back(i);
      if (wb[i] > 0) nb.push_back(i);
    }
    auto sum = [&](const std::vector<std::size_t>& u, const std::vector<double>& wu, const std::vector<std::size_t>& v,
                   const std::vector<double>& wv) {
      double t = 0;
      for (auto i : u) {
        const double* d = &dist[i * m];
        double r = 0;
        for (auto j : v) r += wv[j] * d[j];
        t += wu[i] * r;
      }
      return t;
    };
    return 2 * sum(na, wa, nb, wb) - sum(na, wa, na, wa) - sum(nb, wb, nb, wb);
  }
  // Each support point's kernel deposit on compare's (W-hat4, Q6) grid (Density2D of one point),
  // sparse; a resample's density is the weighted sum (js_divergence normalises it).
  std::vector<std::vector<std::pair<std::size_t, double>>> kernels;
  void make_kernels() {
    const DensityGrid g;
    for (const Point2& p : pts) {
      gx::ana::Density2D d(g.w4_lo, g.w4_hi, g.nx, g.q6_lo, g.q6_hi, g.ny, g.h_w4, g.h_q6);
      d.add(p[0], p[1]);
      const std::vector<double> v = d.probability();
      const double mass = d.mass_in_window();  // the raw deposit, as a sample's density sums it
      kernels.emplace_back();
      for (std::size_t c = 0; c < v.size(); ++c)
        if (v[c] > 0) kernels.back().push_back({c, v[c] * mass});
    }
  }
  std::vector<double> density(const std::vector<double>& w) const {
    const DensityGrid g;
    std::vector<double> out(static_cast<std::size_t>(g.nx) * g.ny, 0.0);
    for (std::size_t k = 0; k < w.size(); ++k)
      if (w[k] > 0)
        for (const auto& [c, v] : kernels[k]) out[c] += w[k] * v;
    return out;
  }
};

TEST(Coverage, Q6W4LikeJsAndEnergy) {
  const auto a = gauss_support(0.00, 0.40, 0.03, 0.05, 11);
  const auto same = a;
  const auto near = gauss_support(0.01, 0.42, 0.03, 0.05, 12);
  const auto far = gauss_support(-0.03, 0.48, 0.03, 0.05, 13);
  auto js = [](const std::vector<Point2>& x, const std::vector<Point2>& y) { return js_divergence(dens(x), dens(y)); };
  EnergyOptions eo;
  eo.max_pairs = 2.5e5;  // compare's bootstrap setting (exact up to 500 x 500 points)
  auto energy = [eo](const std::vector<Point2>& x, const std::vector<Point2>& y) { return energy_distance(x, y, eo); };
  auto energy_on = [](bool subsampled) {
  return [subsampled](const std::vector<Point2>& s1, const std::vector<Point2>& s2) {
    std::vector<Point2> all = s1;
    all.insert(all.end(), s2.begin(), s2.end());
    auto se = std::make_shared<SupportEnergy>(all, std::vector<Point2>{});
    // As compare's EnergyOptions (energy_bootstrap, 2.5e5 pairs): a side of more than 500 points is
    // a random 500-point subsample (without replacement) of it, drawn per evaluation from a seed
    // that depends on the index list (deterministic whatever the thread count).
    auto sub = [](const IndexList& idx) {
      if (idx.size() <= 500) return idx;
      uint64_t h = idx.size();
      for (std::size_t i = 0; i < 16 && i < idx.size(); ++i) h = h * 1000003u + idx[i * idx.size() / 16];
      std::mt19937_64 g(h);
      IndexList v(idx);
      for (std::size_t i = 0; i < 500; ++i) std::swap(v[i], v[std::uniform_int_distribution<std::size_t>(i, v.size() - 1)(g)]);
      v.resize(500);
      return v;
    };
    return Statistic([se, sub, subsampled, k1 = se->support_of(s1), k2 = se->support_of(s2)](const IndexList& ia,
                                                                                              const IndexList& ib) {
      return subsampled ? se->energy(se->weights(k1, sub(ia)), se->weights(k2, sub(ib)))
                        : se->energy(se->weights(k1, ia), se->weights(k2, ib));
    });
  };
  };
  auto fast_energy = energy_on(true), exact_energy = energy_on(false);
  // JS of resamples: compare's Density2D with each distinct support point added once, weighted by
  // its multiplicity (O(M) kernels per resample instead of O(n)).
  auto fast_js = [](const std::vector<Point2>& s1, const std::vector<Point2>& s2) {
    std::vector<Point2> all = s1;
    all.insert(all.end(), s2.begin(), s2.end());
    auto se = std::make_shared<SupportEnergy>(all, std::vector<Point2>{});
    se->make_kernels();
    return Statistic([se, k1 = se->support_of(s1), k2 = se->support_of(s2)](const IndexList& ia, const IndexList& ib) {
      return js_divergence(se->density(se->weights(k1, ia)), se->density(se->weights(k2, ib)));
    });
  };
  {  // the fast statistics equal the production ones
    std::mt19937_64 g(6);
    const auto x = draw(a, 200, g), y = draw(near, 150, g);
    IndexList ix(200), iy(150);
    for (std::size_t i = 0; i < 200; ++i) ix[i] = (i * 7) % 200;
    for (std::size_t i = 0; i < 150; ++i) iy[i] = (i * 11) % 150;
    ASSERT_NEAR(fast_energy(x, y)(ix, iy), energy_distance_exact(pick(x, ix), pick(y, iy)), 1e-12);  // sizes <= 500: exact
    ASSERT_NEAR(fast_js(x, y)(ix, iy), js(pick(x, ix), pick(y, iy)), 1e-9);
  }
  std::vector<Case<Point2>> cases = {
      {"JS(W4,Q6) same", js, a, same, fast_js},
      {"JS(W4,Q6) near", js, a, near, fast_js},
      {"JS(W4,Q6) far", js, a, far, fast_js},
      {"energy(W4,Q6) same", energy, a, same, fast_energy, exact_energy, 500},
      {"energy(W4,Q6) near", energy, a, near, fast_energy, exact_energy, 500},
      {"energy(W4,Q6) far", energy, a, far, fast_energy, exact_energy, 500},
  };
  study(cases, {300, 1000, 5000}, 50);  // P = 50: enough for uniformity, half the cost of the 2D statistics
}
