// Steinhardt bond-orientational order parameters per particle (seed paper eqs 2-5, as fixed by
// docs/metrics.md "Steinhardt parameters"):
//   q_lm(i)  = (1/k) sum_{j in N_k(i)} Y_l^m(r_ij / |r_ij|)       (eq 3; the MEAN, not the sum)
//   Q_l(i)   = sqrt(4 pi/(2l+1) sum_{m=-l..l} |q_lm(i)|^2)          (eq 4)
//   W-hat_l  = Re sum_{m1+m2+m3=0} (l l l; m1 m2 m3) q_lm1 q_lm2 q_lm3 / (sum_m |q_lm|^2)^{3/2}
//                                                                  (eq 5, same l in the denominator)
//   If Q_l < 1e-6: W-hat_l = 0 (and the unit vector q_l/|q_l| used by CosSimi is 0).
// Bond r_ij = r_j - r_i, minimum image on periodic box axes; Y_lm orthonormal with the
// Condon-Shortley phase (spherical_harmonics.hpp). Dimensionless; frame: the positions' frame
// (Q_l and W-hat_l are rotation invariant, q_lm are not).
#pragma once
#include <complex>
#include <cstddef>
#include <vector>

#include "gx/ana/neighbours.hpp"
#include "gx/packing.hpp"

namespace gx::ana {

class Steinhardt {
 public:
  // ls: the degrees (any l >= 0, even l in practice). keep_qlm: degrees whose q_lm are stored for
  // every particle (needed by CosSimi / OrderIndex); empty = store all of ls.
  explicit Steinhardt(std::vector<int> ls, std::vector<int> keep_qlm = {});
  // Throws gx::InputError naming the particle indices if a bond has zero length.
  void compute(const NeighbourList& neighbours, const Vec3List& positions, const Container& container);

  const std::vector<int>& ls() const { return ls_; }
  std::size_t size() const { return n_; }
  const std::vector<double>& Ql(int l) const;     // eq 4, N values
  const std::vector<double>& Wl_hat(int l) const; // eq 5, N values
  bool has_qlm(int l) const;
  // q_lm(i) for -l <= m <= l (negative m from q_l^{-m} = (-1)^m conj(q_l^m)).
  std::complex<double> qlm(int l, std::size_t i, int m) const;
  // Raw storage of m >= 0: re/im of q_l^m(i) at [i * (l+1) + m].
  const std::vector<double>& qlm_re(int l) const;
  const std::vector<double>& qlm_im(int l) const;

 private:
  int slot(int l) const;
  std::vector<int> ls_;
  std::vector<bool> keep_;
  std::size_t n_ = 0;
  std::vector<std::vector<double>> Q_, W_, re_, im_;
};

}  // namespace gx::ana
