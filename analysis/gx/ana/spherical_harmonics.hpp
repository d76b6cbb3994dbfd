// Orthonormal spherical harmonics Y_l^m with the Condon-Shortley phase (seed paper eq 2).
//
// Y_l^m(theta, phi) = (-1)^m sqrt((2l+1)/(4 pi) (l-m)!/(l+m)!) P_l^m(cos theta) e^{i m phi}, with
// P_l^m the associated Legendre function without the phase; i.e. for m >= 0,
// Y_l^m = std::sph_legendre(l, m, theta) e^{i m phi}, and Y_l^{-m} = (-1)^m conj(Y_l^m).
// Evaluated from a unit bond vector (x, y, z) without trigonometry: cos theta = z and
// sin^m(theta) e^{i m phi} = (x + i y)^m, so Y_l^m = Pbar_l^m(z) (x + i y)^m where Pbar_l^m is the
// normalised Legendre polynomial part, computed by the standard stable three-term recurrences.
// Frame: the caller's (container frame for packings); theta is measured from +z.
#pragma once
#include <complex>
#include <cstddef>
#include <vector>

#include "gx/packing.hpp"

namespace gx::ana {

class SphericalHarmonics {
 public:
  explicit SphericalHarmonics(int lmax);
  int lmax() const { return lmax_; }
  // Number of (l, m >= 0) entries for l = 0..lmax.
  std::size_t count() const { return static_cast<std::size_t>(lmax_ + 1) * (lmax_ + 2) / 2; }
  static std::size_t index(int l, int m) { return static_cast<std::size_t>(l) * (l + 1) / 2 + m; }
  // Fills re[index(l, m)], im[index(l, m)] = Y_l^m for l = 0..lmax, m = 0..l. (x, y, z) must be a
  // unit vector (no check: this is the inner loop).
  void evaluate(double x, double y, double z, double* re, double* im) const;
  // Adds Y_l^m (same layout) to re_sum / im_sum: the fused form of the bond loop of eq 3.
  // want_l (lmax+1 flags, or null = all): degrees to accumulate (the recurrence still runs
  // through every l).
  void accumulate(double x, double y, double z, double* re_sum, double* im_sum,
                  const unsigned char* want_l = nullptr) const;

 private:
  int lmax_;
  std::vector<double> a_, b_;   // recurrence coefficients per index(l, m)
  std::vector<double> diag_;    // Pbar_m^m factors: -sqrt((2m+1)/(2m))
  std::vector<double> sub_;     // Pbar_{m+1}^m factor: sqrt(2m+3)
};

// Y_4^m and Y_6^m (m >= 0) only, the degrees of every per-particle metric of the paper, from
// hard-coded polynomial forms: Y_l^m = Pbar_l^m(z) (x + i y)^m with
// Pbar_l^m(z) = (-1)^m sqrt((2l+1)/(4 pi) (l-m)!/(l+m)!) d^m P_l(z)/dz^m, a polynomial of parity
// l-m, stored as z^((l-m)%2) times a polynomial in z^2. Coefficients are exact rationals times the
// normalisation, computed once in long double. Same function as SphericalHarmonics (differs by
// rounding only, ~1e-16) at about a third of its cost: no l = 0..3 or odd-l columns.
class SphericalHarmonics46 {
 public:
  SphericalHarmonics46();
  // Adds Y_4^m to r4[m], i4[m] (m = 0..4) when do4, and Y_6^m to r6[m], i6[m] (m = 0..6) when
  // do6. (x, y, z) must be a unit vector.
  inline void accumulate(double x, double y, double z, bool do4, double* r4, double* i4, bool do6, double* r6,
                         double* i6) const {
    double cr[7], ci[7];  // (x + i y)^m
    cr[0] = 1.0;
    ci[0] = 0.0;
    cr[1] = x;
    ci[1] = y;
    for (int m = 2; m <= 6; ++m) {
      cr[m] = cr[m - 1] * x - ci[m - 1] * y;
      ci[m] = cr[m - 1] * y + ci[m - 1] * x;
    }
    const double z2 = z * z;
    if (do4) {
      const double p[5] = {c4_[0][0] + z2 * (c4_[0][1] + z2 * c4_[0][2]), z * (c4_[1][0] + z2 * c4_[1][1]),
                           c4_[2][0] + z2 * c4_[2][1], z * c4_[3][0], c4_[4][0]};
      for (int m = 0; m <= 4; ++m) {
        r4[m] += p[m] * cr[m];
        i4[m] += p[m] * ci[m];
      }
    }
    if (do6) {
      const double p[7] = {c6_[0][0] + z2 * (c6_[0][1] + z2 * (c6_[0][2] + z2 * c6_[0][3])),
                           z * (c6_[1][0] + z2 * (c6_[1][1] + z2 * c6_[1][2])),
                           c6_[2][0] + z2 * (c6_[2][1] + z2 * c6_[2][2]),
                           z * (c6_[3][0] + z2 * c6_[3][1]),
                           c6_[4][0] + z2 * c6_[4][1],
                           z * c6_[5][0],
                           c6_[6][0]};
      for (int m = 0; m <= 6; ++m) {
        r6[m] += p[m] * cr[m];
        i6[m] += p[m] * ci[m];
      }
    }
  }

  // Sum over nb bonds (unit vectors x[t], y[t], z[t]) of Y_4^m and Y_6^m, added to r4/i4
  // (m = 0..4) and r6/i6 (m = 0..6): the bond loop of eq 3 for both degrees at once, two bonds
  // per SSE2 register (x86-64-v2 baseline). Summation order, fixed by the bond sequence: even
  // bonds and odd bonds are summed separately in sequence order, then added (even + odd), the
  // last bond of an odd count last. Same terms as accumulate(), differently rounded (~1e-16).
  void accumulate_bonds(const double* x, const double* y, const double* z, int nb, double* r4, double* i4,
                        double* r6, double* i6) const;

 private:
  double c4_[5][3] = {};  // c4_[m][j]: coefficient of z^((4-m)%2) (z^2)^j in Pbar_4^m
  double c6_[7][4] = {};
};

// Convenience: Y_l^m (any -l <= m <= l) of the direction of v (v != 0; normalised here).
std::complex<double> spherical_harmonic(int l, int m, const Vec3& v);

}  // namespace gx::ana
