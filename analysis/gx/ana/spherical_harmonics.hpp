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

// Convenience: Y_l^m (any -l <= m <= l) of the direction of v (v != 0; normalised here).
std::complex<double> spherical_harmonic(int l, int m, const Vec3& v);

}  // namespace gx::ana
