// Fixed-range histograms and a smoothed 2D density, the inputs of `compare`'s Jensen-Shannon
// divergences: both sides of a comparison must use the same bins, so the standard views below are
// fixed (never data-dependent).
//
// Histogram1D: nbins equal bins on [lo, hi); a value equal to hi goes into the last bin; values
// outside are counted as underflow / overflow and NaN values as `nan` (none enters the density).
// density()[k] = count_k / (in-range total * width), so sum_k density_k * width = 1;
// probability()[k] = count_k / in-range total.
// Standard views:
//   S6 full range   [-12, 12], 48 bins of 0.5 (S6, eq 7, ranges over -12..12: metrics.md)
//   S6 paper view   [0, 12],   24 bins of 0.5 (the paper's Fig. 9 axis; negatives are underflow)
//   Voronoi phi     [0.5, 0.8], 60 bins of 0.005 (local packing fraction, voronoi.hpp)
//
// Density2D: Gaussian kernel density of (x, y) samples on a fixed grid of nx * ny cells over
// [x_lo, x_hi] x [y_lo, y_hi] with fixed bandwidths (hx, hy): every sample spreads the mass of
// a 2D normal N(sample, diag(hx^2, hy^2)) over the cells, each cell receiving the exact
// integral of the kernel over the cell (erf differences, truncated at 5 bandwidths). The grid
// is then normalised to integrate to 1 over the window (sum density * cell area = 1): it is
// the density conditional on the window. Standard view for (W-hat4, Q6) (paper Fig. 7):
//   W-hat4 in [-0.25, 0.25], 100 cells of 0.005; Q6 in [0, 0.7], 140 cells of 0.005;
//   bandwidth hx = hy = 0.01 (two cells).
#pragma once
#include <cstdint>
#include <vector>

namespace gx::ana {

class Histogram1D {
 public:
  Histogram1D(double lo, double hi, int nbins);
  static Histogram1D s6_full() { return Histogram1D(-12.0, 12.0, 48); }
  static Histogram1D s6_paper() { return Histogram1D(0.0, 12.0, 24); }
  static Histogram1D voronoi_phi() { return Histogram1D(0.5, 0.8, 60); }

  void add(double value, double weight = 1.0);
  void add(const std::vector<double>& values);
  // Only the values with mask[i] != 0.
  void add(const std::vector<double>& values, const std::vector<uint8_t>& mask);
  void clear();

  int bins() const { return static_cast<int>(counts_.size()); }
  double lo() const { return lo_; }
  double hi() const { return hi_; }
  double width() const { return width_; }
  double bin_centre(int k) const { return lo_ + (k + 0.5) * width_; }
  const std::vector<double>& counts() const { return counts_; }
  double total() const { return total_; }  // in range
  double underflow() const { return under_; }
  double overflow() const { return over_; }
  double nan_count() const { return nan_; }
  std::vector<double> density() const;
  std::vector<double> probability() const;

 private:
  double lo_, hi_, width_;
  std::vector<double> counts_;
  double total_ = 0, under_ = 0, over_ = 0, nan_ = 0;
};

class Density2D {
 public:
  Density2D(double x_lo, double x_hi, int nx, double y_lo, double y_hi, int ny, double hx, double hy);
  // (W-hat4, Q6) standard view: x = W-hat4, y = Q6.
  static Density2D w4_q6() { return Density2D(-0.25, 0.25, 100, 0.0, 0.7, 140, 0.01, 0.01); }

  void add(double x, double y, double weight = 1.0);
  // One sample's kernel on this grid (the cells it reaches and its mass per cell along each axis),
  // computed once and added many times with different weights: resamples of a fixed sample
  // (compare's bootstrap) then need no erf. add(kernel(x, y), w) equals add(x, y, w) bit for bit.
  struct Kernel {
    int i0 = 0, j0 = 0;
    std::vector<double> wx, wy;
    bool finite = false;
  };
  Kernel kernel(double x, double y) const;
  void add(const Kernel& k, double weight = 1.0);
  void add(const std::vector<double>& x, const std::vector<double>& y);
  void add(const std::vector<double>& x, const std::vector<double>& y, const std::vector<uint8_t>& mask);

  int nx() const { return nx_; }
  int ny() const { return ny_; }
  double cell_area() const { return dx_ * dy_; }
  double x_centre(int i) const { return x_lo_ + (i + 0.5) * dx_; }
  double y_centre(int j) const { return y_lo_ + (j + 0.5) * dy_; }
  double samples() const { return samples_; }  // finite samples added (weights)
  double mass_in_window() const;              // kernel mass that fell on the grid
  // Row-major nx * ny (index i * ny + j), integrates to 1; all zeros when nothing fell on the grid.
  std::vector<double> density() const;
  // Cell probabilities (sum 1).
  std::vector<double> probability() const;

 private:
  double x_lo_, x_hi_, y_lo_, y_hi_, dx_, dy_, hx_, hy_;
  int nx_, ny_;
  std::vector<double> mass_;
  double samples_ = 0;
  std::vector<double> wx_, wy_;
};

}  // namespace gx::ana
