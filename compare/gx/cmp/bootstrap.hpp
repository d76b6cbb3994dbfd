// Uncertainty of a distance between two particle samples: percentile bootstrap over particles,
// and the split-half noise floor of the experiment (the same distance between two disjoint random
// halves of the experiment: what the distance looks like when both sides are the same packing).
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
};

struct Interval {
  double value = 0.0;  // the statistic on the full samples
  double lo = 0.0, hi = 0.0;  // percentile interval; NaN when replicates == 0
  double se = 0.0;            // standard deviation of the replicates (NaN when replicates < 2)
  int replicates = 0;
};

// Resamples A (size na) and B (size nb) independently with replacement, B times. The interval is
// the (1-level)/2 and (1+level)/2 empirical quantiles of the replicates (linear interpolation
// between order statistics, type 7).
Interval bootstrap_interval(std::size_t na, std::size_t nb, const Statistic& f, const BootstrapOptions& options);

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

// Type-7 quantile of unsorted values (q in [0, 1]).
double quantile(std::vector<double> values, double q);

}  // namespace gx::cmp
