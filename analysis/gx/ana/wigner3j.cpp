#include "gx/ana/wigner3j.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "gx/errors.hpp"

namespace gx::ana {

namespace {
long double factorial(int n) {
  static const std::vector<long double> table = [] {
    std::vector<long double> t(171);
    t[0] = 1.0L;
    for (int i = 1; i < 171; ++i) t[i] = t[i - 1] * static_cast<long double>(i);
    return t;
  }();
  return table[n];
}
// Exact binomial coefficient (n <= 66 fits in 64 bits); 0 outside 0 <= k <= n.
uint64_t binomial(int n, int k) {
  if (k < 0 || k > n) return 0;
  k = std::min(k, n - k);
  uint64_t r = 1;
  for (int i = 1; i <= k; ++i) r = r / i * (n - k + i) + r % i * (n - k + i) / i;
  return r;
}
}  // namespace

double wigner3j(int j1, int j2, int j3, int m1, int m2, int m3) {
  if (j1 < 0 || j2 < 0 || j3 < 0) throw UsageError("wigner3j: negative j");
  if (j1 + j2 + j3 + 1 > 170 || std::max({j1, j2, j3}) > 33) throw UsageError("wigner3j: j too large for the factorial table");
  if (m1 + m2 + m3 != 0) return 0.0;
  if (std::abs(m1) > j1 || std::abs(m2) > j2 || std::abs(m3) > j3) return 0.0;
  if (j3 > j1 + j2 || j3 < std::abs(j1 - j2)) return 0.0;
  // Racah's sum rewritten with binomials (a = j1+j2-j3, B = j1-j2+j3, C = -j1+j2+j3):
  //   sum_t (-1)^t / [t! (a-t)! (b-t)! (B-b+t)! (c-t)! (C-c+t)!]
  //     = sum_t (-1)^t binom(a, t) binom(B, b-t) binom(C, c-t) / (a! B! C!),  b = j1-m1, c = j2+m2.
  // The integer sum is exact in 128 bits for a, B, C <= 40 (binomials <= 1.4e11), so
  // cancellations (e.g. odd J with all m = 0) give exactly 0, and only the square-root
  // prefactor carries rounding.
  const int a = j1 + j2 - j3, B = j1 - j2 + j3, C = -j1 + j2 + j3, b = j1 - m1, c = j2 + m2;
  int tmin = 0;
  tmin = std::max(tmin, b - B);
  tmin = std::max(tmin, c - C);
  int tmax = a;
  tmax = std::min(tmax, b);
  tmax = std::min(tmax, c);
  long double sum = 0.0L;
  if (std::max({a, B, C}) <= 40) {
    __int128 s = 0;
    for (int t = tmin; t <= tmax; ++t) {
      const __int128 term = static_cast<__int128>(binomial(a, t)) * binomial(B, b - t) * binomial(C, c - t);
      s += (t % 2) ? -term : term;
    }
    sum = static_cast<long double>(s);
  } else {
    for (int t = tmin; t <= tmax; ++t) {
      const long double term = static_cast<long double>(binomial(a, t)) * binomial(B, b - t) * binomial(C, c - t);
      sum += (t % 2) ? -term : term;
    }
  }
  if (sum == 0.0L) return 0.0;
  // Remaining factor: sqrt(prod (j +- m)! / (a! B! C! (J+1)!)).
  const long double pre =
      std::sqrt(factorial(j1 + m1) * factorial(j1 - m1) * factorial(j2 + m2) * factorial(j2 - m2) *
                factorial(j3 + m3) * factorial(j3 - m3) /
                (factorial(a) * factorial(B) * factorial(C) * factorial(j1 + j2 + j3 + 1)));
  const int phase = j1 - j2 - m3;
  const long double sign = (((phase % 2) + 2) % 2) ? -1.0L : 1.0L;
  return static_cast<double>(sign * pre * sum);
}

Wigner3jTable::Wigner3jTable(int l_) : l(l_) {
  if (l < 0) throw UsageError("Wigner3jTable: negative l");
  const int w = 2 * l + 1;
  dense_.assign(static_cast<std::size_t>(w) * w, 0.0);
  for (int m1 = -l; m1 <= l; ++m1)
    for (int m2 = -l; m2 <= l; ++m2) {
      const int m3 = -m1 - m2;
      if (m3 < -l || m3 > l) continue;
      const double v = wigner3j(l, l, l, m1, m2, m3);
      dense_[static_cast<std::size_t>(m1 + l) * w + (m2 + l)] = v;
      if (v != 0.0) entries.push_back({m1, m2, m3, v});
    }
}

double Wigner3jTable::get(int m1, int m2, int m3) const {
  if (m1 + m2 + m3 != 0 || std::abs(m1) > l || std::abs(m2) > l || std::abs(m3) > l) return 0.0;
  const int w = 2 * l + 1;
  return dense_[static_cast<std::size_t>(m1 + l) * w + (m2 + l)];
}

}  // namespace gx::ana
