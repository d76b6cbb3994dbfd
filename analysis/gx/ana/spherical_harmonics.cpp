#include "gx/ana/spherical_harmonics.hpp"

#include <emmintrin.h>

#include <cmath>
#include <string>

#include "gx/errors.hpp"

namespace gx::ana {

SphericalHarmonics::SphericalHarmonics(int lmax) : lmax_(lmax) {
  if (lmax < 0 || lmax > 200) throw UsageError("spherical harmonics: lmax must be in 0..200, got " + std::to_string(lmax));
  const std::size_t n = count();
  a_.assign(n, 0.0);
  b_.assign(n, 0.0);
  diag_.assign(lmax + 1, 0.0);
  sub_.assign(lmax + 1, 0.0);
  for (int m = 1; m <= lmax; ++m) diag_[m] = -std::sqrt((2.0 * m + 1.0) / (2.0 * m));
  for (int m = 0; m <= lmax; ++m) sub_[m] = std::sqrt(2.0 * m + 3.0);
  for (int l = 2; l <= lmax; ++l)
    for (int m = 0; m <= l - 2; ++m) {
      const double l2 = double(l) * l, m2 = double(m) * m, lm1 = double(l - 1);
      a_[index(l, m)] = std::sqrt((4.0 * l2 - 1.0) / (l2 - m2));
      b_[index(l, m)] = std::sqrt((lm1 * lm1 - m2) / (4.0 * lm1 * lm1 - 1.0));
    }
}

void SphericalHarmonics::evaluate(double x, double y, double z, double* re, double* im) const {
  const int L = lmax_;
  // Pbar_l^m(z) into re[] first (polynomial part, phase included), then multiply by (x+iy)^m.
  double pmm = 0.28209479177387814347;  // 1 / sqrt(4 pi)
  for (int m = 0; m <= L; ++m) {
    if (m > 0) pmm *= diag_[m];
    re[index(m, m)] = pmm;
    if (m + 1 <= L) re[index(m + 1, m)] = sub_[m] * z * pmm;
    for (int l = m + 2; l <= L; ++l) {
      const std::size_t id = index(l, m);
      re[id] = a_[id] * (z * re[index(l - 1, m)] - b_[id] * re[index(l - 2, m)]);
    }
  }
  // e^{i m phi} sin^m theta = (x + i y)^m, applied column by column.
  double cr = 1.0, ci = 0.0;
  for (int m = 0; m <= L; ++m) {
    if (m > 0) {
      const double t = cr * x - ci * y;
      ci = cr * y + ci * x;
      cr = t;
    }
    for (int l = m; l <= L; ++l) {
      const std::size_t id = index(l, m);
      const double p = re[id];
      re[id] = p * cr;
      im[id] = p * ci;
    }
  }
}

namespace {
// The associated-Legendre recurrence in z with (x + iy)^m by complex multiplication. FixedL > 0
// fixes the degree at compile time so the compiler unrolls it (the l <= 8 case of every Steinhardt
// computation of the paper); FixedL = 0 takes the degree at run time (lmax <= 200).
template <int FixedL>
void accumulate_recurrence(int runtime_l, const double* a, const double* b, const double* diag, const double* sub,
                           double x, double y, double z, double* rs, double* is, const unsigned char* want) {
  const int L = FixedL > 0 ? FixedL : runtime_l;
  double col[FixedL > 0 ? FixedL + 1 : 201];  // Pbar_l^m for the current m, l = m..L
  double pmm = 0.28209479177387814347;
  double cr = 1.0, ci = 0.0;
  for (int m = 0; m <= L; ++m) {
    if (m > 0) {
      pmm *= diag[m];
      const double t = cr * x - ci * y;
      ci = cr * y + ci * x;
      cr = t;
    }
    col[m] = pmm;
    if (m + 1 <= L) col[m + 1] = sub[m] * z * pmm;
    for (int l = m + 2; l <= L; ++l) {
      const std::size_t id = SphericalHarmonics::index(l, m);
      col[l] = a[id] * (z * col[l - 1] - b[id] * col[l - 2]);
    }
    for (int l = m; l <= L; ++l) {
      if (want && !want[l]) continue;
      const std::size_t id = SphericalHarmonics::index(l, m);
      rs[id] += col[l] * cr;
      is[id] += col[l] * ci;
    }
  }
}
}  // namespace

void SphericalHarmonics::accumulate(double x, double y, double z, double* rs, double* is,
                                    const unsigned char* want) const {
  const double *a = a_.data(), *b = b_.data(), *d = diag_.data(), *s = sub_.data();
  switch (lmax_) {
    case 4: return accumulate_recurrence<4>(4, a, b, d, s, x, y, z, rs, is, want);
    case 6: return accumulate_recurrence<6>(6, a, b, d, s, x, y, z, rs, is, want);
    case 8: return accumulate_recurrence<8>(8, a, b, d, s, x, y, z, rs, is, want);
    default: return accumulate_recurrence<0>(lmax_, a, b, d, s, x, y, z, rs, is, want);
  }
}

namespace {
// Coefficients of Pbar_l^m(z) = z^((l-m)%2) sum_j c[j] (z^2)^j (see the header).
void legendre_coefficients(int l, int m, double* c) {
  // P_l(z) = 2^-l sum_k (-1)^k C(l,k) C(2l-2k,l) z^(l-2k) (Rodrigues' formula expanded).
  const auto binom = [](int a, int b) {
    long double r = 1;
    for (int t = 1; t <= b; ++t) r = r * (a - b + t) / t;
    return r;
  };
  const auto fact = [](int a) {
    long double r = 1;
    for (int t = 2; t <= a; ++t) r *= t;
    return r;
  };
  const long double pi = 3.141592653589793238462643383279502884L;
  long double norm = std::sqrt((2.0L * l + 1.0L) / (4.0L * pi) * fact(l - m) / fact(l + m));
  if (m % 2) norm = -norm;
  const int nj = (l - m) / 2 + 1;
  for (int j = 0; j < nj; ++j) c[j] = 0.0;
  for (int k = 0; 2 * k <= l; ++k) {
    const int p = l - 2 * k;  // power of z in P_l
    if (p < m) continue;
    long double a = ((k % 2) ? -1.0L : 1.0L) * binom(l, k) * binom(2 * l - 2 * k, l) / std::pow(2.0L, l);
    a *= fact(p) / fact(p - m);  // d^m/dz^m z^p
    const int j = (p - m) / 2;   // z^(p-m) = z^((l-m)%2) (z^2)^j
    c[j] = static_cast<double>(a * norm);
  }
}
}  // namespace

SphericalHarmonics46::SphericalHarmonics46() {
  for (int m = 0; m <= 4; ++m) legendre_coefficients(4, m, c4_[m]);
  for (int m = 0; m <= 6; ++m) legendre_coefficients(6, m, c6_[m]);
}

void SphericalHarmonics46::accumulate_bonds(const double* x, const double* y, const double* z, int nb, double* r4,
                                            double* i4, double* r6, double* i6) const {
  __m128d a4r[5], a4i[5], a6r[7], a6i[7];
  for (int m = 0; m < 5; ++m) a4r[m] = a4i[m] = _mm_setzero_pd();
  for (int m = 0; m < 7; ++m) a6r[m] = a6i[m] = _mm_setzero_pd();
  const auto C = [](double v) { return _mm_set1_pd(v); };
  const auto mul = [](__m128d a, __m128d b) { return _mm_mul_pd(a, b); };
  const auto add = [](__m128d a, __m128d b) { return _mm_add_pd(a, b); };
  const auto sub = [](__m128d a, __m128d b) { return _mm_sub_pd(a, b); };
  int t = 0;
  for (; t + 2 <= nb; t += 2) {
    const __m128d vx = _mm_loadu_pd(x + t), vy = _mm_loadu_pd(y + t), vz = _mm_loadu_pd(z + t);
    __m128d cr[7], ci[7];  // (x + i y)^m, as the scalar form computes it
    cr[1] = vx;
    ci[1] = vy;
    for (int m = 2; m <= 6; ++m) {
      cr[m] = sub(mul(cr[m - 1], vx), mul(ci[m - 1], vy));
      ci[m] = add(mul(cr[m - 1], vy), mul(ci[m - 1], vx));
    }
    const __m128d z2 = mul(vz, vz);
    // Pbar_4^m and Pbar_6^m, the Horner forms of the scalar accumulate().
    const __m128d p40 = add(C(c4_[0][0]), mul(z2, add(C(c4_[0][1]), mul(z2, C(c4_[0][2])))));
    const __m128d p41 = mul(vz, add(C(c4_[1][0]), mul(z2, C(c4_[1][1]))));
    const __m128d p42 = add(C(c4_[2][0]), mul(z2, C(c4_[2][1])));
    const __m128d p43 = mul(vz, C(c4_[3][0]));
    const __m128d p44 = C(c4_[4][0]);
    const __m128d p60 =
        add(C(c6_[0][0]), mul(z2, add(C(c6_[0][1]), mul(z2, add(C(c6_[0][2]), mul(z2, C(c6_[0][3])))))));
    const __m128d p61 = mul(vz, add(C(c6_[1][0]), mul(z2, add(C(c6_[1][1]), mul(z2, C(c6_[1][2]))))));
    const __m128d p62 = add(C(c6_[2][0]), mul(z2, add(C(c6_[2][1]), mul(z2, C(c6_[2][2])))));
    const __m128d p63 = mul(vz, add(C(c6_[3][0]), mul(z2, C(c6_[3][1]))));
    const __m128d p64 = add(C(c6_[4][0]), mul(z2, C(c6_[4][1])));
    const __m128d p65 = mul(vz, C(c6_[5][0]));
    const __m128d p66 = C(c6_[6][0]);
    a4r[0] = add(a4r[0], p40);  // (x + iy)^0 = 1
    a6r[0] = add(a6r[0], p60);
    const __m128d p4[5] = {p40, p41, p42, p43, p44};
    const __m128d p6[7] = {p60, p61, p62, p63, p64, p65, p66};
    for (int m = 1; m <= 4; ++m) {
      a4r[m] = add(a4r[m], mul(p4[m], cr[m]));
      a4i[m] = add(a4i[m], mul(p4[m], ci[m]));
    }
    for (int m = 1; m <= 6; ++m) {
      a6r[m] = add(a6r[m], mul(p6[m], cr[m]));
      a6i[m] = add(a6i[m], mul(p6[m], ci[m]));
    }
  }
  const auto lanes = [](__m128d v) {
    double d[2];
    _mm_storeu_pd(d, v);
    return d[0] + d[1];
  };
  for (int m = 0; m <= 4; ++m) {
    r4[m] += lanes(a4r[m]);
    i4[m] += lanes(a4i[m]);
  }
  for (int m = 0; m <= 6; ++m) {
    r6[m] += lanes(a6r[m]);
    i6[m] += lanes(a6i[m]);
  }
  if (t < nb) accumulate(x[t], y[t], z[t], true, r4, i4, true, r6, i6);
}

std::complex<double> spherical_harmonic(int l, int m, const Vec3& v) {
  if (l < 0 || m < -l || m > l) throw UsageError("spherical_harmonic: need 0 <= |m| <= l");
  const double n = v.norm();
  if (!(n > 0)) throw UsageError("spherical_harmonic: zero vector has no direction");
  SphericalHarmonics sh(l);
  std::vector<double> re(sh.count()), im(sh.count());
  sh.evaluate(v[0] / n, v[1] / n, v[2] / n, re.data(), im.data());
  const int am = m < 0 ? -m : m;
  std::complex<double> y(re[SphericalHarmonics::index(l, am)], im[SphericalHarmonics::index(l, am)]);
  if (m < 0) y = ((am % 2) ? -1.0 : 1.0) * std::conj(y);
  return y;
}

}  // namespace gx::ana
