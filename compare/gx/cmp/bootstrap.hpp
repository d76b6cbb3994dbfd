// Uncertainty of a distance between two particle samples (docs/compare.md, "Uncertainty"):
// - a bias-corrected estimate and a normal bootstrap interval around it: plug-in distances (W1,
//   KS, JS, energy) are biased upwards at finite n, and the bootstrap replicates D* sit above
//   D-hat by about the same bias, so
//     estimate = 2 D-hat - mean(D*),  interval = estimate -/+ z se(D*),  z = Phi^-1((1 + level) / 2),
//   clipped at 0 for a distance (a distance is not negative). The basic interval
//   [2 D-hat - q_hi(D*), 2 D-hat - q_lo(D*)] and the percentile interval [q_lo, q_hi] are kept
//   beside it: the percentile one is biased upwards (its coverage of a small distance is near 0),
//   the basic one covers 89-91 % at n = 300 where the normal one covers >= 91 %. Coverage measured
//   by simulation: tests/compare/test_coverage.cpp, docs/compare.md.
// - a permutation test of "same distribution": the pooled sample relabelled at random at the
//   actual sizes; p = (1 + #{D_perm >= D-hat}) / (1 + P); the 95th percentile of D_perm is the
//   noise floor at those sizes.
// - the split-half noise floor of the experiment (kept for the per-frame figures).
//
// The statistic is given as a callback on index lists, so one routine serves every distance:
// f(ia, ib) evaluates the distance between the particles ia of side A and ib of side B.
// Replicate index sets are drawn in order from one std::mt19937_64(seed), so results depend only
// on the seed (not on the thread count); the callback must be thread-safe (replicates run in
// parallel with OpenMP).
#pragma once
#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

namespace gx::cmp {

using IndexList = std::vector<std::size_t>;
using Statistic = std::function<double(const IndexList& ia, const IndexList& ib)>;

struct BootstrapOptions {
  int replicates = 200;  // B; 0 disables (interval = NaN)
  double level = 0.95;   // two-sided percentile interval
  uint64_t seed = 20240611;
  bool nonnegative = true;  // a distance: estimate and interval clipped at 0 (false: signed, e.g. differences)
  // Statistics that subsample for speed (the energy distance): r = (1/na + 1/nb) / (1/ma + 1/mb)
  // for subsamples of ma, mb points (1: none). The replicates then have the bias and variance of
  // size m, and are scaled to the full sizes, as for a V-statistic (bias and variance ~ 1/n):
  //   estimate = D - r (mean(D*) - D),  se = sqrt(r) se(D*),
  // with D the full-size plug-in (bootstrap_interval's `plug_in`).
  double subsample_ratio = 1.0;
};

struct Interval {
  double value = 0.0;  // the plug-in statistic on the full samples, D-hat
  double estimate = 0.0;  // bias-corrected: max(0, 2 D-hat - mean(D*)); D-hat when replicates == 0
  double lo = 0.0, hi = 0.0;  // estimate -/+ z se, clipped at 0; NaN when replicates < 2
  double basic_lo = 0.0, basic_hi = 0.0;  // basic bootstrap interval, clipped at 0 (for reference)
  double pct_lo = 0.0, pct_hi = 0.0;  // percentile interval of D* (biased upwards; for reference)
  double se = 0.0;            // standard deviation of the replicates (NaN when replicates < 2)
  int replicates = 0;
};

// Resamples A (size na) and B (size nb) independently with replacement, B times. q_lo, q_hi are
// the (1-level)/2 and (1+level)/2 empirical quantiles of the replicates (linear interpolation
// between order statistics, type 7); see the header comment for the interval.
// plug_in (optional): the statistic on the full samples when f subsamples (subsample_ratio < 1).
Interval bootstrap_interval(std::size_t na, std::size_t nb, const Statistic& f, const BootstrapOptions& options,
                            const Statistic* plug_in = nullptr);

struct NoiseFloor {
  double mean = 0.0;  // mean over the splits of f(half 1, half 2)
  double sd = 0.0;    // spread over the splits (0 for one split)
  int splits = 0;
  std::size_t half_size = 0;
};
// Splits 0..n-1 into two disjoint random halves (floor(n/2) each) `splits` times and evaluates
// f(half1, half2), where f indexes the same sample on both sides. Note that each half holds n/2
// particles, so a finite-sample statistic (W1, KS, JS) sits slightly above the floor it would have
// at the full size n; the report says so.
NoiseFloor split_half_noise_floor(std::size_t n, const Statistic& f, int splits, uint64_t seed);

struct PermutationOptions {
  int permutations = 200;  // P; 0 disables (p = NaN)
  uint64_t seed = 20240612;
};
struct PermutationTest {
  double statistic = 0.0;  // D-hat
  double p_value = 0.0;    // (1 + #{D_perm >= D-hat}) / (1 + P)
  double null_q95 = 0.0;   // 95th percentile of D_perm: the noise floor at sizes (na, nb)
  double null_mean = 0.0;
  int permutations = 0;
};
// f indexes the pooled sample: 0..na-1 are A, na..na+nb-1 are B. Each permutation shuffles the
// pooled indices and evaluates f(first na, last nb). Index sets are drawn in order from one
// std::mt19937_64(seed); evaluations run in parallel (f must be thread-safe).
PermutationTest permutation_test(std::size_t na, std::size_t nb, const Statistic& f, const PermutationOptions& options);

// Type-7 quantile of unsorted values (q in [0, 1]).
double quantile(std::vector<double> values, double q);

}  // namespace gx::cmp
