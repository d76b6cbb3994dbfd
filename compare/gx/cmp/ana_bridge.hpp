// The one place where gx::cmp calls the analysis back-end's distribution and field tools
// (histograms, the fixed-grid smoothed (W-hat4, Q6) density, Voronoi packing fractions, the global
// packing fraction, radial density profiles, coarse-grained S6 slices). gx::cmp never re-implements
// them: both sides go through the same functions, so the comparison uses one set of definitions.
// Lengths handed back here are in units of the side's own mean diameter d (the comparison is
// scale-free; sides with different diameters are compared in units of d).
#pragma once
#include <cstddef>
#include <string>
#include <vector>

#include "gx/packing.hpp"

namespace gx::cmp {

// Values on a regular grid, cell centres x_lo + (i + 1/2) dx; v[iy * nx + ix].
struct Grid2D {
  double x_lo = 0, x_hi = 1, y_lo = 0, y_hi = 1;
  int nx = 0, ny = 0;
  std::vector<double> v;
  double x(int ix) const { return x_lo + (ix + 0.5) * (x_hi - x_lo) / nx; }
  double y(int iy) const { return y_lo + (iy + 0.5) * (y_hi - y_lo) / ny; }
};

struct Hist1D {
  double lo = 0, hi = 1;
  std::vector<double> density;  // normalised: sum density * width = 1 (0 when no data)
  std::vector<double> count;
  double width() const { return density.empty() ? 0.0 : (hi - lo) / density.size(); }
  double centre(std::size_t k) const { return lo + (k + 0.5) * width(); }
};

// Fixed axes shared by both sides (so densities and histograms are comparable).
// Defaults: the standard (W-hat4, Q6) view of gx::ana::Density2D::w4_q6() (cells of 0.005,
// Gaussian bandwidth 0.01 on both axes).
struct DensityGrid {
  double w4_lo = -0.25, w4_hi = 0.25;  // x: W-hat4
  double q6_lo = 0.0, q6_hi = 0.70;    // y: Q6
  int nx = 100, ny = 140;
  double h_w4 = 0.01, h_q6 = 0.01;     // kernel bandwidths
};

// Smoothed (W-hat4, Q6) density of the particles `subset` (indices into w4/q6; empty = all) on the
// fixed grid (gx::ana::Density2D), as cell probabilities (sum 1; all zero when nothing fell on the
// grid). Repeated indices count repeatedly (bootstrap resamples).
Grid2D q6w4_density(const std::vector<double>& w4, const std::vector<double>& q6,
                    const std::vector<std::size_t>& subset, const DensityGrid& grid = {});

// gx::ana::Histogram1D on [lo, hi) with `bins` bins (values outside are under/overflow and do not
// enter the density; a value equal to hi goes into the last bin).
Hist1D histogram_1d(const std::vector<double>& values, double lo, double hi, int bins);

struct PackingFractions {
  double global = 0.0;           // particle volume / container volume up to the bed height
  std::vector<double> voronoi;   // per included particle with a valid cell (cells cut by unknown boundaries dropped)
  std::size_t n_cells_dropped = 0;
  bool available = false;
  std::string note;              // why not available, or what was estimated
};
// `included` lists the particles that count in statistics (the cut ones are still cell neighbours).
PackingFractions packing_fractions(const Packing& packing, const std::vector<std::size_t>& included);

struct RadialProfile {
  std::vector<double> r;        // bin centres in units of d: distance from the cylindrical wall (cylinders), or z (boxes)
  std::vector<double> density;  // solid (packing) fraction per bin (gx::ana::DensityProfiles)
  std::string coordinate = "xi/d (distance from the cylindrical wall)";
  bool available = false;
  std::string note;
};
// Cylinders: the radial profile against the wall distance; boxes: the axial profile (z).
RadialProfile radial_density(const Packing& packing);

struct CgSlices {
  Grid2D xz, yz, xy;  // local mean S6 on the three central planes, axes in units of d
  bool available = false;
  std::string note;
};
// `s6` per particle of the packing; NaN entries (cut particles) are left out of the field.
// Planes through the centre of the particles' bounding box (cylinders: through the axis), sampled
// every d/5 with gx::ana::CoarseGrain::evaluate (kernel width = particle radius, cut at 3 r).
CgSlices coarse_grained_s6(const Packing& packing, const std::vector<double>& s6);

}  // namespace gx::cmp
