#include "gx/ana/steinhardt.hpp"

#include <smmintrin.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <string>

#include "gx/ana/spherical_harmonics.hpp"
#include "gx/ana/wigner3j.hpp"
#include "gx/errors.hpp"

namespace gx::ana {

Steinhardt::Steinhardt(std::vector<int> ls, std::vector<int> keep_qlm) : ls_(std::move(ls)) {
  if (ls_.empty()) throw UsageError("Steinhardt: no degree l given");
  for (std::size_t a = 0; a < ls_.size(); ++a) {
    if (ls_[a] < 0 || ls_[a] > 32) throw UsageError("Steinhardt: l must be in 0..32, got " + std::to_string(ls_[a]));
    for (std::size_t b = 0; b < a; ++b)
      if (ls_[a] == ls_[b]) throw UsageError("Steinhardt: degree l = " + std::to_string(ls_[a]) + " given twice");
  }
  keep_.assign(ls_.size(), keep_qlm.empty());
  for (int l : keep_qlm) {
    auto it = std::find(ls_.begin(), ls_.end(), l);
    if (it == ls_.end()) throw UsageError("Steinhardt: keep_qlm degree " + std::to_string(l) + " not in ls");
    keep_[it - ls_.begin()] = true;
  }
}

int Steinhardt::slot(int l) const {
  auto it = std::find(ls_.begin(), ls_.end(), l);
  if (it == ls_.end()) throw UsageError("Steinhardt: degree l = " + std::to_string(l) + " was not computed");
  return static_cast<int>(it - ls_.begin());
}

const std::vector<double>& Steinhardt::Ql(int l) const { return Q_[slot(l)]; }
const std::vector<double>& Steinhardt::Wl_hat(int l) const { return W_[slot(l)]; }
bool Steinhardt::has_qlm(int l) const {
  auto it = std::find(ls_.begin(), ls_.end(), l);
  return it != ls_.end() && keep_[it - ls_.begin()];
}
const std::vector<double>& Steinhardt::qlm_re(int l) const {
  const int s = slot(l);
  if (!keep_[s]) throw UsageError("Steinhardt: q_lm of l = " + std::to_string(l) + " not stored");
  return re_[s];
}
const std::vector<double>& Steinhardt::qlm_im(int l) const {
  const int s = slot(l);
  if (!keep_[s]) throw UsageError("Steinhardt: q_lm of l = " + std::to_string(l) + " not stored");
  return im_[s];
}
std::complex<double> Steinhardt::qlm(int l, std::size_t i, int m) const {
  const auto& re = qlm_re(l);
  const auto& im = qlm_im(l);
  if (m < -l || m > l) throw UsageError("Steinhardt::qlm: |m| > l");
  const int am = std::abs(m);
  std::complex<double> q(re[i * (l + 1) + am], im[i * (l + 1) + am]);
  if (m < 0) q = ((am % 2) ? -1.0 : 1.0) * std::conj(q);
  return q;
}

void Steinhardt::compute(const NeighbourList& nl, const Vec3List& positions, const Container& container) {
  const std::size_t n = positions.size();
  if (nl.size() != n) throw UsageError("Steinhardt: neighbour list and positions differ in size");
  const Periodicity per = Periodicity::of(container);
  const int k = nl.k();
  n_ = n;
  const int nl_count = static_cast<int>(ls_.size());
  const int lmax = *std::max_element(ls_.begin(), ls_.end());
  const SphericalHarmonics sh(lmax);
  std::vector<unsigned char> want(lmax + 1, 0);
  for (int l : ls_) want[l] = 1;
  // Degrees 4 and 6 only (every metric of the paper): the hard-coded polynomial forms.
  const bool fast46 = std::all_of(ls_.begin(), ls_.end(), [](int l) { return l == 4 || l == 6; });
  const bool do4 = fast46 && want.size() > 4 && want[4], do6 = fast46 && want.size() > 6 && want[6];
  const SphericalHarmonics46 sh46;
  const std::size_t i4 = SphericalHarmonics::index(4, 0), i6 = SphericalHarmonics::index(6, 0);
  // W-hat numerator terms. For even l, (l l l; m1 m2 m3) is symmetric under column permutations
  // and Re(q_m1 q_m2 q_m3) is too, so only sorted m1 <= m2 <= m3 are kept, weighted by their
  // number of distinct permutations (exact small integers: same value as the full sum up to
  // summation order).
  std::vector<std::vector<Wigner3jTable::Entry>> w3j;
  for (int l : ls_) {
    Wigner3jTable t(l);
    std::vector<Wigner3jTable::Entry> e;
    for (const auto& x : t.entries) {
      if (l % 2 == 0) {
        if (!(x.m1 <= x.m2 && x.m2 <= x.m3)) continue;
        const int mult = (x.m1 == x.m2 && x.m2 == x.m3) ? 1 : (x.m1 == x.m2 || x.m2 == x.m3) ? 3 : 6;
        e.push_back({x.m1, x.m2, x.m3, mult * x.value});
      } else {
        e.push_back(x);
      }
    }
    w3j.push_back(std::move(e));
  }
  Q_.assign(nl_count, {});
  W_.assign(nl_count, {});
  re_.assign(nl_count, {});
  im_.assign(nl_count, {});
  // The output arrays are zero-filled (and their pages first touched) concurrently, one array
  // per thread at a time: a serial fill of ~150 MB would otherwise be a serial phase.
#pragma omp parallel for schedule(dynamic, 1)
  for (int task = 0; task < 4 * nl_count; ++task) {
    const int s = task % nl_count;
    switch (task / nl_count) {  // the large q_lm arrays first
      case 0:
        if (keep_[s]) re_[s].assign(n * (ls_[s] + 1), 0.0);
        break;
      case 1:
        if (keep_[s]) im_[s].assign(n * (ls_[s] + 1), 0.0);
        break;
      case 2: Q_[s].assign(n, 0.0); break;
      default: W_[s].assign(n, 0.0); break;
    }
  }
  std::atomic<int64_t> bad_i{-1};
  std::atomic<int64_t> bad_j{-1};
  const double inv_k = 1.0 / k;
  const double four_pi = 4.0 * 3.14159265358979323846;
  double inv_edge[3];
  for (int a = 0; a < 3; ++a) inv_edge[a] = per.periodic[a] ? 1.0 / per.edges[a] : 0.0;

#pragma omp parallel
  {
    const std::size_t nc = sh.count();
    std::vector<double> ar(std::max<std::size_t>(nc, 28)), ai(std::max<std::size_t>(nc, 28));  // >= l = 6 layout (fast path)
    std::vector<double> fr(2 * lmax + 1), fi(2 * lmax + 1);  // q_lm for m = -l..l
    std::vector<double> ux(k), uy(k), uz(k), r2v(k);         // unit bond vectors of one particle
#pragma omp for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      if (fast46) {  // only the l = 4, 6 columns are used
        std::fill(ar.begin() + i4, ar.begin() + i4 + 5, 0.0);
        std::fill(ai.begin() + i4, ai.begin() + i4 + 5, 0.0);
        std::fill(ar.begin() + i6, ar.begin() + i6 + 7, 0.0);
        std::fill(ai.begin() + i6, ai.begin() + i6 + 7, 0.0);
      } else {
        std::fill(ar.begin(), ar.end(), 0.0);
        std::fill(ai.begin(), ai.end(), 0.0);
      }
      const int32_t* nb = nl.neighbours(i);
      const Vec3& ri = positions[i];
      // Unit bond vectors first (the square roots and divisions of all k bonds pipeline), then
      // the harmonics; a zero bond is reported (and skipped) as before.
      int nbond = 0;
      // Bonds two at a time (SSE2/4.1): the scalar expression below, lane by lane. A pair with a
      // zero bond falls through to the scalar loop, which reports it.
      int t0 = 0;
      for (; t0 + 2 <= k; t0 += 2) {
        const Vec3& ra = positions[nb[t0]];
        const Vec3& rb = positions[nb[t0 + 1]];
        __m128d dx = _mm_sub_pd(_mm_set_pd(rb[0], ra[0]), _mm_set1_pd(ri[0]));
        __m128d dy = _mm_sub_pd(_mm_set_pd(rb[1], ra[1]), _mm_set1_pd(ri[1]));
        __m128d dz = _mm_sub_pd(_mm_set_pd(rb[2], ra[2]), _mm_set1_pd(ri[2]));
        constexpr int kRound = _MM_FROUND_CUR_DIRECTION | _MM_FROUND_NO_EXC;  // = std::nearbyint
        if (per.periodic[0])
          dx = _mm_sub_pd(dx, _mm_mul_pd(_mm_set1_pd(per.edges[0]),
                                         _mm_round_pd(_mm_mul_pd(dx, _mm_set1_pd(inv_edge[0])), kRound)));
        if (per.periodic[1])
          dy = _mm_sub_pd(dy, _mm_mul_pd(_mm_set1_pd(per.edges[1]),
                                         _mm_round_pd(_mm_mul_pd(dy, _mm_set1_pd(inv_edge[1])), kRound)));
        if (per.periodic[2])
          dz = _mm_sub_pd(dz, _mm_mul_pd(_mm_set1_pd(per.edges[2]),
                                         _mm_round_pd(_mm_mul_pd(dz, _mm_set1_pd(inv_edge[2])), kRound)));
        const __m128d r2 = _mm_add_pd(_mm_add_pd(_mm_mul_pd(dx, dx), _mm_mul_pd(dy, dy)), _mm_mul_pd(dz, dz));
        if (_mm_movemask_pd(_mm_cmpgt_pd(r2, _mm_setzero_pd())) != 3) break;  // a zero (or NaN) bond
        _mm_storeu_pd(ux.data() + nbond, dx);
        _mm_storeu_pd(uy.data() + nbond, dy);
        _mm_storeu_pd(uz.data() + nbond, dz);
        _mm_storeu_pd(r2v.data() + nbond, r2);
        nbond += 2;
      }
      for (int t = t0; t < k; ++t) {
        const Vec3& rj = positions[nb[t]];
        double d[3] = {rj[0] - ri[0], rj[1] - ri[1], rj[2] - ri[2]};
        for (int a = 0; a < 3; ++a)
          if (per.periodic[a]) d[a] -= per.edges[a] * std::nearbyint(d[a] * inv_edge[a]);
        const double r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        if (!(r2 > 0)) {
          int64_t expected = -1;
          if (bad_i.compare_exchange_strong(expected, static_cast<int64_t>(i))) bad_j = nb[t];
          continue;
        }
        ux[nbond] = d[0];
        uy[nbond] = d[1];
        uz[nbond] = d[2];
        r2v[nbond] = r2;
        ++nbond;
      }
      // Normalise: u = d * (1 / sqrt(r2)), two bonds at a time (IEEE sqrt and division: the
      // same values as the scalar expression).
      {
        int t = 0;
        const __m128d one = _mm_set1_pd(1.0);
        for (; t + 2 <= nbond; t += 2) {
          const __m128d inv = _mm_div_pd(one, _mm_sqrt_pd(_mm_loadu_pd(r2v.data() + t)));
          _mm_storeu_pd(ux.data() + t, _mm_mul_pd(_mm_loadu_pd(ux.data() + t), inv));
          _mm_storeu_pd(uy.data() + t, _mm_mul_pd(_mm_loadu_pd(uy.data() + t), inv));
          _mm_storeu_pd(uz.data() + t, _mm_mul_pd(_mm_loadu_pd(uz.data() + t), inv));
        }
        for (; t < nbond; ++t) {
          const double inv = 1.0 / std::sqrt(r2v[t]);
          ux[t] *= inv;
          uy[t] *= inv;
          uz[t] *= inv;
        }
      }
      if (do4 && do6) {  // both degrees (the paper's set): two bonds per SSE2 register
        sh46.accumulate_bonds(ux.data(), uy.data(), uz.data(), nbond, ar.data() + i4, ai.data() + i4, ar.data() + i6,
                              ai.data() + i6);
      } else {
        for (int t = 0; t < nbond; ++t) {
          if (fast46)
            sh46.accumulate(ux[t], uy[t], uz[t], do4, ar.data() + i4, ai.data() + i4, do6, ar.data() + i6,
                            ai.data() + i6);
          else
            sh.accumulate(ux[t], uy[t], uz[t], ar.data(), ai.data(), want.data());
        }
      }
      for (int s = 0; s < nl_count; ++s) {
        const int l = ls_[s];
        const std::size_t base = SphericalHarmonics::index(l, 0);
        double sum2 = 0;
        for (int m = 0; m <= l; ++m) {
          const double qr = ar[base + m] * inv_k, qi = ai[base + m] * inv_k;
          fr[l + m] = qr;
          fi[l + m] = qi;
          const double sg = (m % 2) ? -1.0 : 1.0;
          fr[l - m] = sg * qr;
          fi[l - m] = -sg * qi;
          sum2 += (m == 0 ? 1.0 : 2.0) * (qr * qr + qi * qi);
          if (keep_[s]) {
            re_[s][i * (l + 1) + m] = qr;
            im_[s][i * (l + 1) + m] = qi;
          }
        }
        const double Q = std::sqrt(four_pi / (2.0 * l + 1.0) * sum2);
        Q_[s][i] = Q;
        double W = 0.0;
        if (Q >= 1e-6) {
          double num = 0.0;
          for (const auto& e : w3j[s]) {
            const double ar1 = fr[l + e.m1], ai1 = fi[l + e.m1];
            const double ar2 = fr[l + e.m2], ai2 = fi[l + e.m2];
            const double ar3 = fr[l + e.m3], ai3 = fi[l + e.m3];
            const double pr = ar1 * ar2 - ai1 * ai2, pi = ar1 * ai2 + ai1 * ar2;
            num += e.value * (pr * ar3 - pi * ai3);
          }
          W = num / (sum2 * std::sqrt(sum2));
        }
        W_[s][i] = W;
      }
    }
  }
  if (bad_i >= 0)
    throw InputError("", "coincident particles (distance 0, no bond direction): indices " +
                             std::to_string(bad_i.load()) + " and " + std::to_string(bad_j.load()));
}

}  // namespace gx::ana
