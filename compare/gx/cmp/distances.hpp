// Distances between the experiment's and the simulation's metric distributions.
//
// All functions take plain samples (one value or one 2D point per included particle); they are
// unit-free and know nothing about packings. Used per frame (distance against time) and for the
// matched frame with bootstrap intervals (bootstrap.hpp).
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace gx::cmp {

// 1-Wasserstein (earth mover's) distance between the empirical distributions of a and b:
// W1 = integral |F_a(x) - F_b(x)| dx, computed exactly from the two sorted samples (merge of the
// step CDFs). Units of the samples (S6 is dimensionless). Throws gx::Error on an empty sample.
double wasserstein1(std::vector<double> a, std::vector<double> b);

struct KsResult {
  double statistic = 0.0;  // D = sup_x |F_a(x) - F_b(x)|, in [0, 1]
  double p_value = 1.0;    // asymptotic, Q_KS(lambda) with lambda = (sqrt(ne) + 0.12 + 0.11/sqrt(ne)) D
  double n_effective = 0;  // ne = n m / (n + m)
};
// Two-sample Kolmogorov-Smirnov test. The p-value uses the Kolmogorov distribution with the
// standard effective-n correction (Stephens 1970; Numerical Recipes 3rd ed. eq 14.3.18), accurate
// for ne >= 4 or so; ties are handled by evaluating the CDFs after each distinct value.
KsResult ks_test(std::vector<double> a, std::vector<double> b);

// Kolmogorov survival function Q_KS(lambda) = 2 sum_{k>=1} (-1)^(k-1) exp(-2 k^2 lambda^2),
// with the small-lambda series 1 - sqrt(2 pi)/lambda sum exp(-(2k-1)^2 pi^2 / (8 lambda^2)).
double kolmogorov_q(double lambda);

// Jensen-Shannon divergence, base 2 (so in [0, 1]), between two non-negative densities given on
// the same grid (same length, same cell order). Each is normalised to sum 1 first; 0 log 0 = 0.
// JS = (KL(p || m) + KL(q || m)) / 2, m = (p + q) / 2. Throws gx::Error for a length mismatch,
// negative entries, or an all-zero density.
double js_divergence(const std::vector<double>& p, const std::vector<double>& q);

using Point2 = std::array<double, 2>;

struct EnergyOptions {
  // Exact V-statistic when n_a * n_b <= max_pairs; otherwise both samples are subsampled without
  // replacement to at most sqrt(max_pairs) points each with a fixed-seed generator, so the value
  // is reproducible. Default 4e6 pairs (2000 x 2000; ~10 ms per evaluation on one core).
  double max_pairs = 4.0e6;
  uint64_t seed = 12345;
};
// Energy distance (Szekely & Rizzo) between 2D samples with the Euclidean norm:
// E = 2 mean|x - y| - mean|x - x'| - mean|y - y'| (V-statistics: identical samples give exactly 0;
// E >= 0). The coordinates are used as given (here (W-hat4, Q6), both dimensionless).
double energy_distance(const std::vector<Point2>& a, const std::vector<Point2>& b,
                       const EnergyOptions& options = {});
// The exact V-statistic whatever the sizes (O(n^2); oracle for tests, matched frame).
double energy_distance_exact(const std::vector<Point2>& a, const std::vector<Point2>& b);

}  // namespace gx::cmp
