// Gaussian coarse-graining of a per-particle field (seed paper eqs 10-11, as fixed by
// docs/metrics.md "Coarse-graining"):
//   phi_i(d) = exp(-|d|^2 / (2 r_i^2)) / ((2 pi)^{3/2} r_i^3)   for |d| <= w = cutoff * r_i (3 r_i),
//              0 beyond (truncated, NOT renormalised: the kernel keeps 97.07 % of its mass),
//   r_i = the particle radius (the paper's eq 11 lacks the 1/r^3 normalisation; that literal
//   form is phi * r^3, see literal_factor()).
//   density field  rho_h(P) = sum_i h_i phi_i(P - P_i)                         (eq 10)
//   local mean     hbar(P)  = sum_i h_i phi_i(P - P_i) / sum_i phi_i(P - P_i)  (what a colour map
//                  of "coarse-grained S6" shows); NaN where no kernel reaches P (0/0).
// Units: rho_h is [h] / length^3; hbar is [h]. Frame: that of the positions.
#pragma once
#include <array>
#include <cstddef>
#include <vector>

#include "gx/packing.hpp"

namespace gx::ana {

// Regular grid: point(i, j, k) = origin + (i sx, j sy, k sz); index = (k * ny + j) * nx + i.
struct Grid3 {
  Vec3 origin = Vec3::Zero();
  Vec3 spacing = Vec3::Ones();
  std::array<int, 3> n{0, 0, 0};
  std::size_t size() const { return static_cast<std::size_t>(n[0]) * n[1] * n[2]; }
  std::size_t index(int i, int j, int k) const { return (static_cast<std::size_t>(k) * n[1] + j) * n[0] + i; }
  Vec3 point(int i, int j, int k) const { return origin + Vec3(i * spacing[0], j * spacing[1], k * spacing[2]); }
  // n points per axis spanning [lo, hi] inclusive (n >= 2 per axis; n = 1: the centre).
  static Grid3 spanning(const Vec3& lo, const Vec3& hi, std::array<int, 3> n);
};

// A 2D slice: values[v * nu + u]; (u, v) are the two remaining axes in increasing order
// (x slice: u = y, v = z; y slice: u = x, v = z; z slice: u = x, v = y).
struct Slice2D {
  int axis = 0;          // the normal axis
  int index = 0;         // grid index along the normal axis
  double coordinate = 0; // its coordinate
  int nu = 0, nv = 0;
  std::vector<double> values;
  double at(int u, int v) const { return values[static_cast<std::size_t>(v) * nu + u]; }
};

struct CoarseGrainedField {
  Grid3 grid;
  std::vector<double> density;  // sum h phi
  std::vector<double> weight;   // sum phi
  std::vector<double> mean;     // density / weight, NaN where weight == 0
  // Central slice normal to axis (index n/2: the exact centre plane for odd n, the plane just
  // above the centre for even n). which: 0 density, 1 mean, 2 weight.
  Slice2D central_slice(int axis, int which = 1) const;
};

class CoarseGrain {
 public:
  explicit CoarseGrain(double cutoff_radii = 3.0);
  // radius: N values, or 1 value for all. h: N values. Throws gx::InputError on size mismatch,
  // non-positive radius or non-finite input.
  void set_particles(const Vec3List& positions, const std::vector<double>& radius, const std::vector<double>& h);
  // At arbitrary points: density and weight (sum phi) per point.
  void evaluate(const Vec3List& points, std::vector<double>& density, std::vector<double>& weight) const;
  CoarseGrainedField on_grid(const Grid3& grid) const;
  // phi * literal_factor(r) = the paper's literal eq 11 kernel (no 1/r^3): r^3.
  static double literal_factor(double r) { return r * r * r; }
  // The normalised, untruncated kernel value.
  static double kernel(double d2, double r);

 private:
  double cutoff_;
  Vec3List pos_;
  std::vector<double> r_, h_;
  // Cell list over the particles (cell edge = the largest cutoff).
  double cell_ = 1;
  Vec3 lo_ = Vec3::Zero();
  std::array<int, 3> nc_{1, 1, 1};
  std::vector<int64_t> start_;
  std::vector<int32_t> order_;
};

}  // namespace gx::ana
