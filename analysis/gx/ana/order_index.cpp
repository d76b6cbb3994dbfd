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

// S6 / f6 pass over all particles; L > 0 fixes the degree at compile time (unrolled; the same
// operations in the same order as the run-time form, so the same values).
template <int L>
void cos_simi_pass(const NeighbourList& nl, const double* re, const double* im, const double* inv_norm, int l,
                   double threshold, std::vector<double>& s_out, std::vector<int32_t>& c_out,
                   std::vector<double>& f_out) {
  const std::size_t n = nl.size();
  const int k = nl.k();
  const int ll = L > 0 ? L : l;
  const std::size_t w = ll + 1;
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    const int32_t* nb = nl.neighbours(i);
    const double* ar = re + i * w;
    const double* ai = im + i * w;
    const double ni = inv_norm[i];
    double s = 0;
    int c = 0;
    for (int t = 0; t < k; ++t) {
      const std::size_t j = nb[t];
      double cs = 0.0;
      if (ni != 0.0 && inv_norm[j] != 0.0) {
        const double* br = re + j * w;
        const double* bi = im + j * w;
        double d = ar[0] * br[0] + ai[0] * bi[0];
        for (int m = 1; m <= ll; ++m) d += 2.0 * (ar[m] * br[m] + ai[m] * bi[m]);
        cs = d * ni * inv_norm[j];
      }
      s += cs;
      if (cs > threshold) ++c;
    }
    s_out[i] = s;
    c_out[i] = c;
    f_out[i] = static_cast<double>(c) / k;
  }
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
  std::vector<double> inv_norm;
  k_ = k;
  // Output arrays zero-filled concurrently (no serial fill phase).
#pragma omp parallel sections
  {
#pragma omp section
    inv_norm.assign(n, 0.0);
#pragma omp section
    s_.assign(n, 0.0);
#pragma omp section
    f_.assign(n, 0.0);
#pragma omp section
    conn_.assign(n, 0);
  }
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    const double nn = norm_of(&re[i * w], &im[i * w], l, Q[i]);
    inv_norm[i] = nn > 0 ? 1.0 / nn : 0.0;
  }
  if (l == 6)
    cos_simi_pass<6>(nl, re.data(), im.data(), inv_norm.data(), l, threshold_, s_, conn_, f_);
  else if (l == 4)
    cos_simi_pass<4>(nl, re.data(), im.data(), inv_norm.data(), l, threshold_, s_, conn_, f_);
  else
    cos_simi_pass<0>(nl, re.data(), im.data(), inv_norm.data(), l, threshold_, s_, conn_, f_);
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
