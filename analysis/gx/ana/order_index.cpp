#include "gx/ana/order_index.hpp"

#include <cmath>
#include <limits>
#include <string>

#include "gx/errors.hpp"

namespace gx::ana {

namespace {
// Norm sqrt(sum_{m=-l..l} |q_lm|^2) from the m >= 0 storage; 0 when Q_l < 1e-6 (metrics.md).
double norm_of(const double* re, const double* im, int l, double Q) {
  if (Q < 1e-6) return 0.0;
  double s = re[0] * re[0] + im[0] * im[0];
  for (int m = 1; m <= l; ++m) s += 2.0 * (re[m] * re[m] + im[m] * im[m]);
  return std::sqrt(s);
}
// Re sum_{m=-l..l} a_m conj(b_m) = a_0 b_0 + 2 sum_{m>0} Re(a_m conj(b_m)) (the -m term is the
// complex conjugate of the +m term).
inline double dot(const double* ar, const double* ai, const double* br, const double* bi, int l) {
  double s = ar[0] * br[0] + ai[0] * bi[0];
  for (int m = 1; m <= l; ++m) s += 2.0 * (ar[m] * br[m] + ai[m] * bi[m]);
  return s;
}
}  // namespace

double cos_simi(const Steinhardt& st, int l, std::size_t i, std::size_t j) {
  const auto& re = st.qlm_re(l);
  const auto& im = st.qlm_im(l);
  const auto& Q = st.Ql(l);
  const std::size_t w = l + 1;
  const double ni = norm_of(&re[i * w], &im[i * w], l, Q[i]);
  const double nj = norm_of(&re[j * w], &im[j * w], l, Q[j]);
  if (ni == 0.0 || nj == 0.0) return 0.0;
  return dot(&re[i * w], &im[i * w], &re[j * w], &im[j * w], l) / (ni * nj);
}

OrderIndex::OrderIndex(double threshold, int l) : threshold_(threshold), l_(l) {
  if (!std::isfinite(threshold)) throw UsageError("OrderIndex: threshold must be finite");
}

void OrderIndex::compute(const NeighbourList& nl, const Steinhardt& st) {
  const std::size_t n = nl.size();
  if (st.size() != n) throw UsageError("OrderIndex: neighbour list and Steinhardt result differ in size");
  const auto& re = st.qlm_re(l_);
  const auto& im = st.qlm_im(l_);
  const auto& Q = st.Ql(l_);
  const int l = l_;
  const std::size_t w = l + 1;
  const int k = nl.k();
  std::vector<double> inv_norm(n);
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    const double nn = norm_of(&re[i * w], &im[i * w], l, Q[i]);
    inv_norm[i] = nn > 0 ? 1.0 / nn : 0.0;
  }
  k_ = k;
  s_.assign(n, 0.0);
  f_.assign(n, 0.0);
  conn_.assign(n, 0);
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    const int32_t* nb = nl.neighbours(i);
    double s = 0;
    int c = 0;
    for (int t = 0; t < k; ++t) {
      const std::size_t j = nb[t];
      double cs = 0.0;
      if (inv_norm[i] != 0.0 && inv_norm[j] != 0.0) {
        cs = dot(&re[i * w], &im[i * w], &re[j * w], &im[j * w], l) * inv_norm[i] * inv_norm[j];
      }
      s += cs;
      if (cs > threshold_) ++c;
    }
    s_[i] = s;
    conn_[i] = c;
    f_[i] = static_cast<double>(c) / k;
  }
}

double OrderIndex::F6(const std::vector<uint8_t>& included) const {
  // Integer connection count over k * N: exact up to the final division.
  int64_t sum = 0;
  std::size_t cnt = 0;
  for (std::size_t i = 0; i < conn_.size(); ++i)
    if (included.empty() || included[i]) {
      sum += conn_[i];
      ++cnt;
    }
  if (!cnt || f_.empty()) return std::numeric_limits<double>::quiet_NaN();
  return static_cast<double>(sum) / (static_cast<double>(k_) * cnt);
}

}  // namespace gx::ana
