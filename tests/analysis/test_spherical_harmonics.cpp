// Y_lm from the unit vector against std::sph_legendre(l, m, theta) e^{i m phi} (the libstdc++
// special function, an independent implementation). Tolerance 1e-14 absolute for l <= 8. For
// 9 <= l <= 12 it is 3e-14: a double "unit" vector is unit only to ~1 ulp, and near the poles
// Y_l0 changes by about l(l+1)/2 |Y| per unit of z, so the two sides (one uses z, the other theta)
// legitimately differ by up to 78 * 1.3 * 2.2e-16 = 2.2e-14 at l = 12 (checked with mpmath at
// 40 digits on the worst case: ours is within 1.5e-14 of the exact value for the given z).
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <random>

#include "gx/ana/spherical_harmonics.hpp"

namespace {

using gx::ana::SphericalHarmonics;

TEST(SphericalHarmonics, MatchesStdSphLegendre) {
  const int L = 12;
  SphericalHarmonics sh(L);
  std::vector<double> re(sh.count()), im(sh.count());
  std::mt19937_64 rng(11);
  std::normal_distribution<double> nd;
  double worst = 0, worst_high = 0;
  for (int s = 0; s < 2000; ++s) {
    gx::Vec3 v(nd(rng), nd(rng), nd(rng));
    if (s == 0) v = gx::Vec3(0, 0, 1);   // north pole
    if (s == 1) v = gx::Vec3(0, 0, -1);  // south pole
    if (s == 2) v = gx::Vec3(1, 0, 0);   // equator
    if (s == 3) v = gx::Vec3(-1, -1e-300, 0);  // phi = -pi side
    v.normalize();
    sh.evaluate(v[0], v[1], v[2], re.data(), im.data());
    // atan2 for theta: acos(z) is ill-conditioned near the poles and would put its error into the
    // reference (mpmath check of the worst case: our value is within 2e-15 of the exact one).
    const double theta = std::atan2(std::hypot(v[0], v[1]), v[2]), phi = std::atan2(v[1], v[0]);
    for (int l = 0; l <= L; ++l)
      for (int m = 0; m <= l; ++m) {
        const std::complex<double> want = std::sph_legendre(l, m, theta) * std::polar(1.0, m * phi);
        const auto idx = SphericalHarmonics::index(l, m);
        const double e = std::abs(std::complex<double>(re[idx], im[idx]) - want);
        (l <= 8 ? worst : worst_high) = std::max(l <= 8 ? worst : worst_high, e);
      }
  }
  EXPECT_LE(worst, 1e-14);
  EXPECT_LE(worst_high, 3e-14);
}

TEST(SphericalHarmonics, NegativeMAndKnownValues) {
  const gx::Vec3 v(0.3, -0.4, 0.2);
  const gx::Vec3 u = v.normalized();
  for (int l = 0; l <= 8; ++l)
    for (int m = 1; m <= l; ++m) {
      const auto p = gx::ana::spherical_harmonic(l, m, v), q = gx::ana::spherical_harmonic(l, -m, v);
      EXPECT_NEAR(std::abs(q - ((m % 2) ? -1.0 : 1.0) * std::conj(p)), 0.0, 1e-15);
    }
  // Closed forms: Y_1^1 = -sqrt(3/(8 pi)) (x + i y), Y_2^0 = sqrt(5/(16 pi)) (3 z^2 - 1).
  const double pi = 3.14159265358979323846;
  const auto y11 = gx::ana::spherical_harmonic(1, 1, v);
  EXPECT_NEAR(y11.real(), -std::sqrt(3 / (8 * pi)) * u[0], 1e-15);
  EXPECT_NEAR(y11.imag(), -std::sqrt(3 / (8 * pi)) * u[1], 1e-15);
  EXPECT_NEAR(gx::ana::spherical_harmonic(2, 0, v).real(), std::sqrt(5 / (16 * pi)) * (3 * u[2] * u[2] - 1), 1e-15);
}

TEST(SphericalHarmonics, AdditionTheorem) {
  // sum_m |Y_lm|^2 = (2l+1)/(4 pi) for every direction (Unsold's theorem).
  SphericalHarmonics sh(10);
  std::vector<double> re(sh.count()), im(sh.count());
  const gx::Vec3 v = gx::Vec3(-0.7, 0.1, 0.55).normalized();
  sh.evaluate(v[0], v[1], v[2], re.data(), im.data());
  for (int l = 0; l <= 10; ++l) {
    double s = 0;
    for (int m = 0; m <= l; ++m) {
      const auto i = SphericalHarmonics::index(l, m);
      s += (m ? 2.0 : 1.0) * (re[i] * re[i] + im[i] * im[i]);
    }
    EXPECT_NEAR(s, (2 * l + 1) / (4 * 3.14159265358979323846), 1e-14);
  }
}

}  // namespace

namespace {
TEST(SphericalHarmonics, AccumulateEqualsEvaluate) {
  // lmax 4, 6, 8 take the unrolled path, the others the generic one; both must equal evaluate().
  for (int L : {3, 4, 6, 8, 10}) {
    gx::ana::SphericalHarmonics sh(L);
    std::vector<double> re(sh.count()), im(sh.count()), rs(sh.count(), 1.0), is(sh.count(), -2.0);
    std::vector<unsigned char> want(L + 1, 1);
    want[1] = 0;  // a skipped degree stays untouched
    const gx::Vec3 v = gx::Vec3(0.2, -0.9, 0.35).normalized();
    sh.evaluate(v[0], v[1], v[2], re.data(), im.data());
    sh.accumulate(v[0], v[1], v[2], rs.data(), is.data(), want.data());
    for (int l = 0; l <= L; ++l)
      for (int m = 0; m <= l; ++m) {
        const auto i = gx::ana::SphericalHarmonics::index(l, m);
        EXPECT_NEAR(rs[i], 1.0 + (l == 1 ? 0.0 : re[i]), 1e-15) << L << " " << l << " " << m;
        EXPECT_NEAR(is[i], -2.0 + (l == 1 ? 0.0 : im[i]), 1e-15) << L << " " << l << " " << m;
      }
  }
}
}  // namespace
