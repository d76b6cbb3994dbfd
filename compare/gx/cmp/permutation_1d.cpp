#include "gx/cmp/permutation_1d.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>

#include "gx/errors.hpp"

namespace gx::cmp {
namespace {

struct Sweep {
  double w1 = 0, ks = 0;
};

// x sorted ascending; label[i] = 1 for sample b. One pass over the merged step CDFs.
Sweep sweep(const std::vector<double>& x, const std::vector<uint8_t>& label, std::size_t na, std::size_t nb) {
  Sweep s;
  const double ia = 1.0 / static_cast<double>(na), ib = 1.0 / static_cast<double>(nb);
  double fa = 0, fb = 0;
  const std::size_t n = x.size();
  for (std::size_t i = 0; i < n; ++i) {
    if (label[i]) fb += ib;
    else fa += ia;
    if (i + 1 < n && x[i + 1] == x[i]) continue;  // CDFs are compared after each distinct value
    const double d = std::fabs(fa - fb);
    s.ks = std::max(s.ks, d);
    if (i + 1 < n) s.w1 += d * (x[i + 1] - x[i]);
  }
  return s;
}

PermutationTest finish(double observed, std::vector<double> null, int P) {
  PermutationTest t;
  t.statistic = observed;
  t.permutations = P;
  if (P == 0) {
    t.p_value = t.null_q95 = t.null_mean = std::numeric_limits<double>::quiet_NaN();
    return t;
  }
  // A tolerance for "equal": the sweep's sums are exact only up to rounding, and a permutation
  // that reproduces the observed split must count as at least as large.
  const double tol = 1e-12 * std::max(1.0, std::fabs(observed));
  const long above = std::count_if(null.begin(), null.end(), [&](double v) { return v >= observed - tol; });
  t.p_value = (1.0 + static_cast<double>(above)) / (1.0 + P);
  t.null_mean = std::accumulate(null.begin(), null.end(), 0.0) / P;
  t.null_q95 = quantile(std::move(null), 0.95);
  return t;
}

}  // namespace

void Permutation1D::compute(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.empty() || b.empty()) throw Error("permutation test: empty sample");
  const std::size_t na = a.size(), nb = b.size(), n = na + nb;
  std::vector<std::pair<double, uint8_t>> pooled;
  pooled.reserve(n);
  for (double v : a) pooled.push_back({v, 0});
  for (double v : b) pooled.push_back({v, 1});
  for (const auto& p : pooled)
    if (!std::isfinite(p.first)) throw Error("permutation test: non-finite value");
  std::sort(pooled.begin(), pooled.end());
  std::vector<double> x(n);
  std::vector<uint8_t> label(n);
  for (std::size_t i = 0; i < n; ++i) x[i] = pooled[i].first, label[i] = pooled[i].second;
  const Sweep obs = sweep(x, label, na, nb);
  const int P = std::max(0, options_.permutations);
  // Labels drawn in order from one generator (reproducible whatever the thread count).
  std::mt19937_64 rng(options_.seed);
  std::vector<std::vector<uint8_t>> labels(P, label);
  for (int r = 0; r < P; ++r)
    for (std::size_t i = 0; i + 1 < n; ++i) {
      std::uniform_int_distribution<std::size_t> pick(i, n - 1);
      std::swap(labels[r][i], labels[r][pick(rng)]);
    }
  std::vector<double> null_w1(P), null_ks(P);
#pragma omp parallel for schedule(static)
  for (int r = 0; r < P; ++r) {
    const Sweep s = sweep(x, labels[r], na, nb);
    null_w1[r] = s.w1;
    null_ks[r] = s.ks;
  }
  result_.w1 = finish(obs.w1, std::move(null_w1), P);
  result_.ks = finish(obs.ks, std::move(null_ks), P);
}

}  // namespace gx::cmp
