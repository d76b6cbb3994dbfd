#include "gx/cmp/best_fit.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>

#include "gx/cmp/distances.hpp"
#include "gx/errors.hpp"

namespace gx::cmp {
namespace {

std::vector<uint32_t> resample_counts(std::size_t n, std::mt19937_64& rng) {
  std::vector<uint32_t> c(n, 0);
  std::uniform_int_distribution<std::size_t> pick(0, n - 1);
  for (std::size_t i = 0; i < n; ++i) ++c[pick(rng)];
  return c;
}

}  // namespace

double weighted_w1(const std::vector<double>& a, const std::vector<uint32_t>& ca, const std::vector<double>& b,
                   const std::vector<uint32_t>& cb) {
  uint64_t na = 0, nb = 0;
  for (auto c : ca) na += c;
  for (auto c : cb) nb += c;
  if (na == 0 || nb == 0) throw Error("W1: empty sample");
  // Merge the two step CDFs: integrate |F_a - F_b| between consecutive support points. The CDFs are
  // kept as integer counts scaled once (F_a = ka / na), so the sweep has no division.
  const double ia = 1.0 / static_cast<double>(na), ib = 1.0 / static_cast<double>(nb);
  uint64_t ka = 0, kb = 0;
  double w1 = 0, x_prev = 0;
  std::size_t i = 0, j = 0;
  bool started = false;
  while (i < a.size() || j < b.size()) {
    const bool take_a = j >= b.size() || (i < a.size() && a[i] <= b[j]);
    const double x = take_a ? a[i] : b[j];
    if (started) w1 += std::fabs(static_cast<double>(ka) * ia - static_cast<double>(kb) * ib) * (x - x_prev);
    if (take_a) ka += ca[i++];
    else kb += cb[j++];
    x_prev = x;
    started = true;
  }
  return w1;
}

void BestFit::compute(const std::vector<double>& exp, const std::vector<std::vector<double>>& frames) {
  if (exp.empty()) throw Error("best fit: empty experiment");
  if (frames.empty()) throw Error("best fit: no frames");
  const std::size_t T = frames.size();
  std::vector<double> e(exp);
  std::sort(e.begin(), e.end());
  std::vector<std::vector<double>> s(frames);
  for (auto& f : s) {
    if (f.empty()) throw Error("best fit: empty frame");
    std::sort(f.begin(), f.end());
  }
  BestFitResult r;
  r.replicates = std::max(0, options_.replicates);
  r.w1.resize(T);
  for (std::size_t k = 0; k < T; ++k) r.w1[k] = wasserstein1(e, s[k]);
  r.best = static_cast<std::size_t>(std::min_element(r.w1.begin(), r.w1.end()) - r.w1.begin());
  const int B = r.replicates;
  r.p_value.assign(T, std::numeric_limits<double>::quiet_NaN());
  r.p_value[r.best] = 1.0;
  if (B == 0) {
    r.indistinguishable = {r.best};
    result_ = std::move(r);
    return;
  }
  // Replicate b draws its resampling counts from its own generator (seed + b): reproducible
  // whatever the thread count, and no B x T x n table of counts in memory.
  std::vector<std::vector<double>> w(B, std::vector<double>(T));
#pragma omp parallel for schedule(dynamic)
  for (int b = 0; b < B; ++b) {
    std::mt19937_64 rng(options_.seed + static_cast<uint64_t>(b));
    const std::vector<uint32_t> ce = resample_counts(e.size(), rng);
    for (std::size_t k = 0; k < T; ++k) w[b][k] = weighted_w1(e, ce, s[k], resample_counts(s[k].size(), rng));
  }
  for (std::size_t k = 0; k < T; ++k) {
    if (k == r.best) continue;
    const double delta = r.w1[k] - r.w1[r.best];
    long count = 0;
    for (int b = 0; b < B; ++b) count += (w[b][k] - w[b][r.best]) - delta >= delta;
    r.p_value[k] = (1.0 + static_cast<double>(count)) / (1.0 + B);
  }
  for (std::size_t k = 0; k < T; ++k)
    if (r.p_value[k] >= options_.alpha) r.indistinguishable.push_back(k);
  result_ = std::move(r);
}

}  // namespace gx::cmp
