// Permutation tests of W1 and KS between two 1D samples (S6 of the experiment and of a frame) in
// O(n) per permutation: the pooled sample is sorted once, a permutation relabels it, and both
// statistics come from one sweep of the two step CDFs (docs/compare.md, "Uncertainty"):
//   W1 = sum_i |F_a(x_i) - F_b(x_i)| (x_{i+1} - x_i),  KS = max over distinct x_i of |F_a - F_b|,
// the same values as wasserstein1() and ks_test() (distances.hpp; tested against them). Used for
// the per-frame curve, where the generic permutation_test (bootstrap.hpp) would sort every time.
// p = (1 + #{D_perm >= D}) / (1 + P); null_q95 = the 95th percentile of D_perm.
#pragma once
#include <cstdint>
#include <vector>

#include "gx/cmp/bootstrap.hpp"

namespace gx::cmp {

struct Permutation1DResult {
  PermutationTest w1, ks;
};

// Compute object: Permutation1D p(options); p.compute(a, b); p.result().
class Permutation1D {
 public:
  explicit Permutation1D(PermutationOptions options = {}) : options_(options) {}
  // Throws gx::Error on an empty sample or a non-finite value.
  void compute(const std::vector<double>& a, const std::vector<double>& b);
  const Permutation1DResult& result() const { return result_; }

 private:
  PermutationOptions options_;
  Permutation1DResult result_;
};

}  // namespace gx::cmp
