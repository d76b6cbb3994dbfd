// SphericalHarmonics46 (hard-coded l = 4, 6 polynomial forms) against the general recurrence
// (SphericalHarmonics, itself tested against std::sph_legendre) on random unit vectors and the
// poles: the same function, so agreement to rounding (1e-14 absolute: |Y| < 1.3, ~10 flops).
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "gx/ana/spherical_harmonics.hpp"

using gx::ana::SphericalHarmonics;
using gx::ana::SphericalHarmonics46;

TEST(SphericalHarmonics46, MatchesRecurrence) {
  const SphericalHarmonics sh(6);
  const SphericalHarmonics46 f;
  std::mt19937_64 rng(7);
  std::normal_distribution<double> nd;
  std::vector<double> re(sh.count()), im(sh.count());
  for (int t = 0; t < 2000; ++t) {
    double v[3] = {nd(rng), nd(rng), nd(rng)};
    if (t == 0) v[0] = v[1] = 0, v[2] = 1;
    if (t == 1) v[0] = v[1] = 0, v[2] = -1;
    const double n = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    sh.evaluate(v[0] / n, v[1] / n, v[2] / n, re.data(), im.data());
    double r4[5] = {}, i4[5] = {}, r6[7] = {}, i6[7] = {};
    f.accumulate(v[0] / n, v[1] / n, v[2] / n, true, r4, i4, true, r6, i6);
    for (int m = 0; m <= 4; ++m) {
      EXPECT_NEAR(r4[m], re[SphericalHarmonics::index(4, m)], 1e-14);
      EXPECT_NEAR(i4[m], im[SphericalHarmonics::index(4, m)], 1e-14);
    }
    for (int m = 0; m <= 6; ++m) {
      EXPECT_NEAR(r6[m], re[SphericalHarmonics::index(6, m)], 1e-14);
      EXPECT_NEAR(i6[m], im[SphericalHarmonics::index(6, m)], 1e-14);
    }
  }
  // do4 / do6 flags leave the other degree untouched.
  double r4[5] = {}, i4[5] = {}, r6[7] = {}, i6[7] = {};
  f.accumulate(0.6, 0.0, 0.8, false, r4, i4, true, r6, i6);
  for (int m = 0; m <= 4; ++m) EXPECT_EQ(r4[m], 0.0);
}

TEST(SphericalHarmonics46, BondSumsMatchScalarSums) {
  // accumulate_bonds (two bonds per SSE2 register) against the scalar accumulate over the same
  // bonds, for every bond count 0..13 (odd counts exercise the scalar tail): the same terms, only
  // the summation order differs, so agreement to rounding (|Y| <= 1, <= 13 terms: 1e-14).
  const SphericalHarmonics46 f;
  std::mt19937_64 rng(11);
  std::normal_distribution<double> nd;
  for (int nb = 0; nb <= 13; ++nb)
    for (int rep = 0; rep < 20; ++rep) {
      std::vector<double> x(nb), y(nb), z(nb);
      for (int t = 0; t < nb; ++t) {
        double v[3] = {nd(rng), nd(rng), nd(rng)};
        const double n = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
        x[t] = v[0] / n, y[t] = v[1] / n, z[t] = v[2] / n;
      }
      double r4[5] = {}, i4[5] = {}, r6[7] = {}, i6[7] = {};
      double s4[5] = {}, j4[5] = {}, s6[7] = {}, j6[7] = {};
      f.accumulate_bonds(x.data(), y.data(), z.data(), nb, r4, i4, r6, i6);
      for (int t = 0; t < nb; ++t) f.accumulate(x[t], y[t], z[t], true, s4, j4, true, s6, j6);
      for (int m = 0; m <= 4; ++m) {
        EXPECT_NEAR(r4[m], s4[m], 1e-14);
        EXPECT_NEAR(i4[m], j4[m], 1e-14);
      }
      for (int m = 0; m <= 6; ++m) {
        EXPECT_NEAR(r6[m], s6[m], 1e-14);
        EXPECT_NEAR(i6[m], j6[m], 1e-14);
      }
      if (nb == 0)
        for (int m = 0; m <= 6; ++m) EXPECT_EQ(r6[m], 0.0);
    }
}
