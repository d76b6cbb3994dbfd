// Wigner 3j symbols (j1 j2 j3; m1 m2 m3) for integer j, by the Racah formula, and the
// (l l l; m1 m2 m3) table used by W-hat_l (seed paper eq 5).
//
// Racah: (j1 j2 j3; m1 m2 m3) = delta(m1+m2+m3, 0) (-1)^(j1-j2-m3) sqrt(Delta(j1 j2 j3))
//   sqrt((j1+m1)!(j1-m1)!(j2+m2)!(j2-m2)!(j3+m3)!(j3-m3)!)
//   sum_t (-1)^t / [t! (j3-j2+t+m1)! (j3-j1+t-m2)! (j1+j2-j3-t)! (j1-t-m1)! (j2-t+m2)!],
// Delta = (j1+j2-j3)!(j1-j2+j3)!(-j1+j2+j3)! / (j1+j2+j3+1)!.
// The alternating sum is evaluated exactly (as an integer sum of binomial products in 128 bits,
// see wigner3j.cpp), so symbols that vanish by cancellation are exactly 0; the remaining
// square root of a factorial ratio is taken in long double (relative error ~1e-19). j <= 33.
#pragma once
#include <vector>

namespace gx::ana {

// 0 when the triangle condition, |m| <= j or m1+m2+m3 = 0 fails. Throws gx::UsageError for
// negative j or j > 33.
double wigner3j(int j1, int j2, int j3, int m1, int m2, int m3);

// Nonzero (l l l; m1 m2 m3) with m3 = -m1-m2, for the W-hat_l sum.
struct Wigner3jTable {
  struct Entry {
    int m1, m2, m3;
    double value;
  };
  explicit Wigner3jTable(int l);
  int l;
  std::vector<Entry> entries;
  double get(int m1, int m2, int m3) const;  // any m (0 if not in the table)

 private:
  std::vector<double> dense_;  // (2l+1) x (2l+1) over (m1, m2)
};

}  // namespace gx::ana
