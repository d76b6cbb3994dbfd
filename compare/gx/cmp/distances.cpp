#include "gx/cmp/distances.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include "gx/errors.hpp"

namespace gx::cmp {
namespace {

void require_nonempty(const std::vector<double>& a, const std::vector<double>& b, const char* what) {
  if (a.empty() || b.empty()) throw Error(std::string(what) + ": empty sample");
}

// Fixed-seed subsample without replacement (partial Fisher-Yates on indices).
std::vector<Point2> subsample(const std::vector<Point2>& x, std::size_t m, std::mt19937_64& rng) {
  if (x.size() <= m) return x;
  std::vector<std::size_t> idx(x.size());
  std::iota(idx.begin(), idx.end(), std::size_t{0});
  for (std::size_t i = 0; i < m; ++i) {
    std::uniform_int_distribution<std::size_t> pick(i, idx.size() - 1);
    std::swap(idx[i], idx[pick(rng)]);
  }
  std::vector<Point2> out(m);
  for (std::size_t i = 0; i < m; ++i) out[i] = x[idx[i]];
  return out;
}

// Sum over all pairs (i in a, j in b) of |a_i - b_j|.
double pair_sum(const std::vector<Point2>& a, const std::vector<Point2>& b) {
  double total = 0.0;
  const long na = static_cast<long>(a.size());
#pragma omp parallel for reduction(+ : total) schedule(static) if (a.size() * b.size() > 200000)
  for (long i = 0; i < na; ++i) {
    const double ax = a[i][0], ay = a[i][1];
    double s = 0.0;
    for (const Point2& q : b) {
      const double dx = ax - q[0], dy = ay - q[1];
      s += std::sqrt(dx * dx + dy * dy);
    }
    total += s;
  }
  return total;
}

}  // namespace

double wasserstein1(std::vector<double> a, std::vector<double> b) {
  require_nonempty(a, b, "wasserstein1");
  std::sort(a.begin(), a.end());
  std::sort(b.begin(), b.end());
  // Walk the merged support; between consecutive support points both CDFs are constant.
  const double na = static_cast<double>(a.size()), nb = static_cast<double>(b.size());
  std::size_t i = 0, j = 0;
  double x_prev = std::min(a[0], b[0]);
  double w = 0.0;
  while (i < a.size() || j < b.size()) {
    double x;
    if (j >= b.size() || (i < a.size() && a[i] <= b[j]))
      x = a[i];
    else
      x = b[j];
    w += std::fabs(static_cast<double>(i) / na - static_cast<double>(j) / nb) * (x - x_prev);
    while (i < a.size() && a[i] == x) ++i;
    while (j < b.size() && b[j] == x) ++j;
    x_prev = x;
  }
  return w;
}

double kolmogorov_q(double lambda) {
  if (!(lambda > 0.0)) return 1.0;
  if (lambda < 1.18) {
    // P_KS = sqrt(2 pi)/lambda * sum_k exp(-(2k-1)^2 pi^2 / (8 lambda^2)) converges fast here.
    const double y = std::exp(-M_PI * M_PI / (8.0 * lambda * lambda));
    double s = 0.0;
    for (int k = 1; k <= 6; ++k) s += std::pow(y, (2 * k - 1) * (2 * k - 1));
    return 1.0 - std::sqrt(2.0 * M_PI) / lambda * s;
  }
  double s = 0.0;
  for (int k = 1; k <= 100; ++k) {
    const double term = std::exp(-2.0 * k * k * lambda * lambda);
    s += (k % 2 ? 1.0 : -1.0) * term;
    if (term < 1e-18) break;
  }
  return std::clamp(2.0 * s, 0.0, 1.0);
}

KsResult ks_test(std::vector<double> a, std::vector<double> b) {
  require_nonempty(a, b, "ks_test");
  std::sort(a.begin(), a.end());
  std::sort(b.begin(), b.end());
  const double na = static_cast<double>(a.size()), nb = static_cast<double>(b.size());
  std::size_t i = 0, j = 0;
  double d = 0.0;
  while (i < a.size() && j < b.size()) {
    const double x = std::min(a[i], b[j]);
    while (i < a.size() && a[i] == x) ++i;  // ties: step both CDFs past x before comparing
    while (j < b.size() && b[j] == x) ++j;
    d = std::max(d, std::fabs(static_cast<double>(i) / na - static_cast<double>(j) / nb));
  }
  // After one sample is exhausted its CDF is 1; the other only rises towards 1, so D is found.
  KsResult r;
  r.statistic = d;
  r.n_effective = na * nb / (na + nb);
  const double sq = std::sqrt(r.n_effective);
  r.p_value = kolmogorov_q((sq + 0.12 + 0.11 / sq) * d);
  return r;
}

double js_divergence(const std::vector<double>& p, const std::vector<double>& q) {
  if (p.size() != q.size()) throw Error("js_divergence: densities on different grids");
  double sp = 0.0, sq = 0.0;
  for (std::size_t k = 0; k < p.size(); ++k) {
    if (p[k] < 0.0 || q[k] < 0.0 || !std::isfinite(p[k]) || !std::isfinite(q[k]))
      throw Error("js_divergence: negative or non-finite density value");
    sp += p[k];
    sq += q[k];
  }
  if (!(sp > 0.0) || !(sq > 0.0)) throw Error("js_divergence: all-zero density");
  double js = 0.0;
  for (std::size_t k = 0; k < p.size(); ++k) {
    const double a = p[k] / sp, b = q[k] / sq, m = 0.5 * (a + b);
    if (a > 0.0) js += 0.5 * a * std::log2(a / m);
    if (b > 0.0) js += 0.5 * b * std::log2(b / m);
  }
  return std::clamp(js, 0.0, 1.0);
}

double energy_distance_exact(const std::vector<Point2>& a, const std::vector<Point2>& b) {
  if (a.empty() || b.empty()) throw Error("energy_distance: empty sample");
  const double na = static_cast<double>(a.size()), nb = static_cast<double>(b.size());
  const double e = 2.0 * pair_sum(a, b) / (na * nb) - pair_sum(a, a) / (na * na) - pair_sum(b, b) / (nb * nb);
  return std::max(e, 0.0);  // >= 0 in exact arithmetic; clamp rounding noise
}

double energy_distance(const std::vector<Point2>& a, const std::vector<Point2>& b, const EnergyOptions& options) {
  if (a.empty() || b.empty()) throw Error("energy_distance: empty sample");
  if (static_cast<double>(a.size()) * static_cast<double>(b.size()) <= options.max_pairs)
    return energy_distance_exact(a, b);
  const auto m = static_cast<std::size_t>(std::max(2.0, std::floor(std::sqrt(options.max_pairs))));
  std::mt19937_64 rng(options.seed);
  const std::vector<Point2> sa = subsample(a, m, rng);
  const std::vector<Point2> sb = subsample(b, m, rng);
  return energy_distance_exact(sa, sb);
}

}  // namespace gx::cmp
