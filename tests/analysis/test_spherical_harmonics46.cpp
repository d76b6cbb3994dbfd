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
