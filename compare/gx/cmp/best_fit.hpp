// The best-fitting frame of a trajectory by W1(S6) against the experiment, and the set of frames
// statistically indistinguishable from it (docs/compare.md, "Best fit"):
//   k* = argmin_k W1(S6_exp, S6_k) over the frames of the matching window;
//   paired bootstrap over the experiment's particles: in replicate b one resample of the
//   experiment is shared by every frame (each frame resampled on its own), so that
//   Delta_k^b = W1_k^b - W1_k*^b keeps the pairing of the comparison;
//   p_k = (1 + #{Delta_k^b - Delta_k >= Delta_k}) / (1 + B), the one-sided test of
//   Delta_k <= 0 on the bootstrap distribution centred at Delta_k; frame k is indistinguishable
//   from k* when p_k >= alpha (0.05).
// Each bootstrap W1 is computed from resampling counts on the presorted samples in O(n) (no sort),
// equal to wasserstein1() on the resampled values (tested).
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

namespace gx::cmp {

struct BestFitOptions {
  int replicates = 200;  // B; 0 disables (only k* is found)
  double alpha = 0.05;
  uint64_t seed = 20240613;
};

struct BestFitResult {
  std::size_t best = 0;                // k* (index into the frames given)
  std::vector<double> w1;              // plug-in W1(S6) per frame
  std::vector<double> p_value;         // p_k (1 at k*; NaN without replicates)
  std::vector<std::size_t> indistinguishable;  // frames with p_k >= alpha, k* included, ascending
  int replicates = 0;
};

// Compute object: BestFit b(options); b.compute(exp_s6, frames_s6); b.result().
class BestFit {
 public:
  explicit BestFit(BestFitOptions options = {}) : options_(options) {}
  // Throws gx::Error on an empty experiment or frame, or no frames.
  void compute(const std::vector<double>& exp, const std::vector<std::vector<double>>& frames);
  const BestFitResult& result() const { return result_; }

 private:
  BestFitOptions options_;
  BestFitResult result_;
};

// W1 between two sorted samples with multiplicities (counts; sum of counts > 0 on each side).
// Exposed for tests.
double weighted_w1(const std::vector<double>& a, const std::vector<uint32_t>& ca, const std::vector<double>& b,
                   const std::vector<uint32_t>& cb);

}  // namespace gx::cmp
