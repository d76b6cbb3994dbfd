// Order index of the seed paper (eqs 6-9, as fixed by docs/metrics.md "Order index"):
//   CosSimi(i, j) = Re[sum_{m=-6..6} q6m(i) conj(q6m(j))] / (|q6(i)| |q6(j)|)      (eq 6)
//                   (0 when either vector is zero, i.e. Q6 < 1e-6)
//   S6(i) = sum_{j in N12(i)} CosSimi(i, j), range -12..12, not clamped             (eq 7)
//   f6(i) = (1/k) #{j in N12(i) : CosSimi(i, j) > threshold}, strict, threshold 0.7 (eq 9)
//   F6    = mean of f6 over the included particles                                  (eq 8)
// The degree l is a parameter (6 in the paper). Dimensionless.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include "gx/ana/neighbours.hpp"
#include "gx/ana/steinhardt.hpp"

namespace gx::ana {

// CosSimi of particles i and j from a Steinhardt result that stored q_lm of degree l.
double cos_simi(const Steinhardt& st, int l, std::size_t i, std::size_t j);

class OrderIndex {
 public:
  explicit OrderIndex(double threshold = 0.7, int l = 6);
  void compute(const NeighbourList& neighbours, const Steinhardt& steinhardt);
  const std::vector<double>& s6() const { return s_; }
  const std::vector<double>& f6() const { return f_; }
  // Number of connected neighbours (CosSimi > threshold) per particle: f6 * k.
  const std::vector<int32_t>& connections() const { return conn_; }
  // F6 over particles with included[i] != 0 (all when included is empty); NaN if none.
  double F6(const std::vector<uint8_t>& included = {}) const;
  double threshold() const { return threshold_; }

 private:
  double threshold_;
  int l_;
  int k_ = 12;
  std::vector<double> s_, f_;
  std::vector<int32_t> conn_;
};

}  // namespace gx::ana
