#include "gx/cmp/bootstrap.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>

#include <boost/math/distributions/normal.hpp>

#include "gx/errors.hpp"

namespace gx::cmp {

double quantile(std::vector<double> values, double q) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(values.begin(), values.end());
  const double h = (static_cast<double>(values.size()) - 1.0) * std::clamp(q, 0.0, 1.0);
  const auto lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, values.size() - 1);
  return values[lo] + (h - static_cast<double>(lo)) * (values[hi] - values[lo]);
}

Interval bootstrap_interval(std::size_t na, std::size_t nb, const Statistic& f, const BootstrapOptions& options,
                            const Statistic* plug_in) {
  if (na == 0 || nb == 0) throw Error("bootstrap: empty sample");
  if (options.replicates < 0) throw UsageError("bootstrap: negative number of replicates");
  if (!(options.level > 0.0 && options.level < 1.0)) throw UsageError("bootstrap: level must be in (0, 1)");
  IndexList all_a(na), all_b(nb);
  std::iota(all_a.begin(), all_a.end(), std::size_t{0});
  std::iota(all_b.begin(), all_b.end(), std::size_t{0});
  Interval out;
  out.value = plug_in ? (*plug_in)(all_a, all_b) : f(all_a, all_b);
  out.replicates = options.replicates;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  out.estimate = out.value;
  if (options.replicates == 0) {
    out.lo = out.hi = out.basic_lo = out.basic_hi = out.pct_lo = out.pct_hi = out.se = nan;
    return out;
  }
  // Draw every index set first (sequentially, one generator) so that the result is independent of
  // the scheduling of the parallel evaluations.
  const int B = options.replicates;
  std::mt19937_64 rng(options.seed);
  std::vector<IndexList> ra(B, IndexList(na)), rb(B, IndexList(nb));
  std::uniform_int_distribution<std::size_t> pa(0, na - 1), pb(0, nb - 1);
  for (int r = 0; r < B; ++r) {
    for (auto& v : ra[r]) v = pa(rng);
    for (auto& v : rb[r]) v = pb(rng);
  }
  std::vector<double> reps(B);
#pragma omp parallel for schedule(dynamic)
  for (int r = 0; r < B; ++r) reps[r] = f(ra[r], rb[r]);
  const double alpha = (1.0 - options.level) / 2.0;
  out.pct_lo = quantile(reps, alpha);
  out.pct_hi = quantile(reps, 1.0 - alpha);
  const double mean = std::accumulate(reps.begin(), reps.end(), 0.0) / B;
  const double floor = options.nonnegative ? 0.0 : -std::numeric_limits<double>::infinity();
  const double r = std::clamp(options.subsample_ratio, 1e-9, 1.0);
  // Replicate deviations scaled from the subsample size to the full size (r = 1: unscaled).
  out.estimate = std::max(floor, out.value - r * (mean - out.value));
  out.basic_lo = std::max(floor, out.estimate - std::sqrt(r) * (out.pct_hi - mean));
  out.basic_hi = std::max(floor, out.estimate + std::sqrt(r) * (mean - out.pct_lo));
  if (r < 1.0) out.pct_lo = out.pct_hi = nan;  // replicates at another size: no percentile interval
  out.se = nan;
  out.lo = out.hi = nan;
  if (B >= 2) {
    double ss = 0.0;
    for (double v : reps) ss += (v - mean) * (v - mean);
    out.se = std::sqrt(r) * std::sqrt(ss / (B - 1));
    const double z = boost::math::quantile(boost::math::normal(), 0.5 + 0.5 * options.level);
    out.lo = std::max(floor, out.estimate - z * out.se);
    out.hi = std::max(floor, out.estimate + z * out.se);
  }
  return out;
}

PermutationTest permutation_test(std::size_t na, std::size_t nb, const Statistic& f, const PermutationOptions& options) {
  if (na == 0 || nb == 0) throw Error("permutation test: empty sample");
  if (options.permutations < 0) throw UsageError("permutation test: negative number of permutations");
  const std::size_t n = na + nb;
  IndexList a(na), b(nb);
  std::iota(a.begin(), a.end(), std::size_t{0});
  std::iota(b.begin(), b.end(), na);
  PermutationTest out;
  out.statistic = f(a, b);
  out.permutations = options.permutations;
  const int P = options.permutations;
  if (P == 0) {
    out.p_value = out.null_q95 = out.null_mean = std::numeric_limits<double>::quiet_NaN();
    return out;
  }
  std::mt19937_64 rng(options.seed);
  std::vector<IndexList> pa(P), pb(P);
  IndexList idx(n);
  for (int r = 0; r < P; ++r) {
    std::iota(idx.begin(), idx.end(), std::size_t{0});
    for (std::size_t i = 0; i + 1 < n; ++i) {  // Fisher-Yates with an explicit draw (portable)
      std::uniform_int_distribution<std::size_t> pick(i, n - 1);
      std::swap(idx[i], idx[pick(rng)]);
    }
    pa[r].assign(idx.begin(), idx.begin() + static_cast<long>(na));
    pb[r].assign(idx.begin() + static_cast<long>(na), idx.end());
  }
  std::vector<double> null(P);
#pragma omp parallel for schedule(dynamic)
  for (int r = 0; r < P; ++r) null[r] = f(pa[r], pb[r]);
  // Ties count as "at least as large" (a conservative p-value for discrete statistics like KS).
  const long above = std::count_if(null.begin(), null.end(), [&](double v) { return v >= out.statistic; });
  out.p_value = (1.0 + static_cast<double>(above)) / (1.0 + P);
  out.null_q95 = quantile(null, 0.95);
  out.null_mean = std::accumulate(null.begin(), null.end(), 0.0) / P;
  return out;
}

NoiseFloor split_half_noise_floor(std::size_t n, const Statistic& f, int splits, uint64_t seed) {
  if (n < 2) throw Error("noise floor: need at least two particles");
  if (splits < 1) throw UsageError("noise floor: need at least one split");
  std::mt19937_64 rng(seed);
  const std::size_t h = n / 2;
  std::vector<IndexList> h1(splits), h2(splits);
  for (int s = 0; s < splits; ++s) {
    IndexList idx(n);
    std::iota(idx.begin(), idx.end(), std::size_t{0});
    for (std::size_t i = 0; i + 1 < n; ++i) {
      std::uniform_int_distribution<std::size_t> pick(i, n - 1);
      std::swap(idx[i], idx[pick(rng)]);
    }
    h1[s].assign(idx.begin(), idx.begin() + h);
    h2[s].assign(idx.begin() + h, idx.begin() + 2 * h);
  }
  std::vector<double> vals(splits);
#pragma omp parallel for schedule(dynamic)
  for (int s = 0; s < splits; ++s) vals[s] = f(h1[s], h2[s]);
  NoiseFloor nf;
  nf.splits = splits;
  nf.half_size = h;
  nf.mean = std::accumulate(vals.begin(), vals.end(), 0.0) / splits;
  double ss = 0.0;
  for (double v : vals) ss += (v - nf.mean) * (v - nf.mean);
  nf.sd = splits > 1 ? std::sqrt(ss / (splits - 1)) : 0.0;
  return nf;
}

}  // namespace gx::cmp
