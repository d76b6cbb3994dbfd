// Wigner 3j by the Racah formula: exact values (sympy.physics.wigner.wigner_3j, exact rational
// arithmetic, evaluated to 20 digits), the closed form of (l l l; 0 0 0), orthogonality and
// column symmetries. Tolerances 1e-15 (values of order 0.1, long double evaluation).
#include <gtest/gtest.h>

#include <cmath>

#include "gx/ana/wigner3j.hpp"

namespace {

using gx::ana::wigner3j;

TEST(Wigner3j, KnownValues) {
  struct Case {
    int j1, j2, j3, m1, m2, m3;
    double v;
  } cases[] = {
      {2, 2, 2, 0, 0, 0, -0.23904572186687872799},     // -sqrt(2/35)
      {4, 4, 4, 0, 0, 0, 0.13409704688030225976},      // 3 sqrt(2/1001)
      {6, 6, 6, 0, 0, 0, -0.093059500211290752118},    // -20 sqrt(1/46189)
      {2, 2, 2, 1, -1, 0, 0.11952286093343936400},
      {6, 6, 6, 2, -3, 1, 0.045232086779460513421},
      {6, 6, 6, 6, -6, 0, 0.051182725116209913665},
      {4, 4, 4, -2, 3, -1, -0.062329799333897145187},
      {3, 2, 1, 1, -1, 0, 0.27602622373694168712},
      {12, 12, 12, 5, -7, 2, 0.052203804526380732090},
      {5, 4, 3, -2, 1, 1, 0.14103623609278535770},
  };
  for (const auto& c : cases)
    EXPECT_NEAR(wigner3j(c.j1, c.j2, c.j3, c.m1, c.m2, c.m3), c.v, 1e-15) << c.j1 << c.j2 << c.j3 << " " << c.m1 << c.m2 << c.m3;
  EXPECT_NEAR(wigner3j(2, 2, 2, 0, 0, 0), -std::sqrt(2.0 / 35.0), 1e-16);
  EXPECT_NEAR(wigner3j(4, 4, 4, 0, 0, 0), 3 * std::sqrt(2.0 / 1001.0), 1e-16);
}

TEST(Wigner3j, ClosedFormLLL000) {
  // (l l l; 0 0 0) with J = 3l even: (-1)^{J/2} sqrt((l!)^3 / (J+1)!) (J/2)! / ((J/2 - l)!)^3.
  for (int l = 0; l <= 12; l += 2) {
    const int J = 3 * l;
    const double lf = std::tgamma(l + 1.0);
    const double v = ((J / 2) % 2 ? -1.0 : 1.0) * std::sqrt(lf * lf * lf / std::tgamma(J + 2.0)) *
                     std::tgamma(J / 2 + 1.0) / std::pow(std::tgamma(J / 2 - l + 1.0), 3);
    EXPECT_NEAR(wigner3j(l, l, l, 0, 0, 0), v, 1e-15 * std::max(1.0, std::abs(v))) << l;
  }
  for (int l = 1; l <= 11; l += 2) EXPECT_EQ(wigner3j(l, l, l, 0, 0, 0), 0.0) << l;  // odd J
}

TEST(Wigner3j, Orthogonality) {
  // sum_{m1,m2} (j1 j2 j3; m1 m2 m3)(j1 j2 j3'; m1 m2 m3) = delta(j3,j3') / (2 j3 + 1).
  for (int j1 : {2, 4, 6})
    for (int j2 : {3, 4, 6})
      for (int j3 = std::abs(j1 - j2); j3 <= j1 + j2; ++j3)
        for (int j3p = std::abs(j1 - j2); j3p <= j1 + j2; ++j3p)
          for (int m3 = -std::min(j3, j3p); m3 <= std::min(j3, j3p); m3 += std::max(1, std::min(j3, j3p))) {
            double s = 0;
            for (int m1 = -j1; m1 <= j1; ++m1) {
              const int m2 = -m1 - m3;
              if (std::abs(m2) > j2) continue;
              s += wigner3j(j1, j2, j3, m1, m2, m3) * wigner3j(j1, j2, j3p, m1, m2, m3);
            }
            EXPECT_NEAR(s, j3 == j3p ? 1.0 / (2 * j3 + 1) : 0.0, 1e-14) << j1 << j2 << j3 << j3p << m3;
          }
}

TEST(Wigner3j, ColumnSymmetries) {
  for (int j1 = 0; j1 <= 6; ++j1)
    for (int j2 = 0; j2 <= 6; ++j2)
      for (int j3 = std::abs(j1 - j2); j3 <= j1 + j2; ++j3)
        for (int m1 = -j1; m1 <= j1; ++m1)
          for (int m2 = -j2; m2 <= j2; ++m2) {
            const int m3 = -m1 - m2;
            if (std::abs(m3) > j3) continue;
            const double v = wigner3j(j1, j2, j3, m1, m2, m3);
            const double odd = ((j1 + j2 + j3) % 2) ? -1.0 : 1.0;
            EXPECT_NEAR(wigner3j(j2, j3, j1, m2, m3, m1), v, 1e-15);        // cyclic
            EXPECT_NEAR(wigner3j(j3, j1, j2, m3, m1, m2), v, 1e-15);        // cyclic
            EXPECT_NEAR(wigner3j(j2, j1, j3, m2, m1, m3), odd * v, 1e-15);  // odd permutation
            EXPECT_NEAR(wigner3j(j1, j2, j3, -m1, -m2, -m3), odd * v, 1e-15);
          }
}

TEST(Wigner3j, SelectionRulesAndTable) {
  EXPECT_EQ(wigner3j(2, 2, 2, 1, 1, 0), 0.0);  // m sum != 0
  EXPECT_EQ(wigner3j(1, 1, 3, 0, 0, 0), 0.0);  // triangle
  EXPECT_EQ(wigner3j(2, 2, 2, 3, -3, 0), 0.0); // |m| > j
  gx::ana::Wigner3jTable t(6);
  for (const auto& e : t.entries) EXPECT_EQ(e.value, wigner3j(6, 6, 6, e.m1, e.m2, e.m3));
  EXPECT_EQ(t.get(2, -3, 1), wigner3j(6, 6, 6, 2, -3, 1));
  EXPECT_EQ(t.get(2, 3, 1), 0.0);
}

}  // namespace
