// Regions of paper Fig. 3 in the container frame (axis z, origin at the bottom-plate centre):
//   CW  (cylindrical wall layer): gap R - (rho_i + r_i) < g d, rho_i = sqrt(x^2 + y^2);
//   BW  (bottom wall layer):      gap z_i - r_i < g d (bottom plate at z = 0);
//   top (lid or free surface):    lid known (Cylinder::lid_z finite): lid_z - (z_i + r_i) < g d;
//                                 otherwise the bed's top surface (below);
//   core: none of these bits. A particle can be CW and BW at once (counted in both).
// g = layer_gap_diameters (0.5, metrics.md), d = the mean particle diameter of the packing (one
// layer thickness for the whole bed, so a small bead is not pulled out of the layer).
// Box containers: the layers lie at the non-periodic faces: x/y faces -> CW (side walls),
// the z-low face -> BW, and top from the bed surface when z is non-periodic (a box's z-high face
// is usually far above the bed; if the bed reaches it, the bed surface is that face).
// Container::Kind::none: every particle is core.
//
// Bed top surface (no lid): the (x, y) plane is cut into square columns of width
// top_column_diameters * d; H(column) = max (z_j + r_j) over the particles in it; the surface
// height at particle i is the max of H over its column and the 8 neighbouring columns (so an
// empty or shallow column beside the particle cannot make a buried particle "top"); i is top if
// surface - (z_i + r_i) < g d. The top layer of a rough bed whose tops scatter by more than g d
// over about 1.5 columns may be missed in places: a local-surface rule, documented as such.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include "gx/ana/order_analysis.hpp"
#include "gx/packing.hpp"

namespace gx::ana {

struct RegionOptions {
  double layer_gap_diameters = 0.5;
  double top_column_diameters = 1.0;
};

class Regions {
 public:
  explicit Regions(RegionOptions options = {});
  // Throws gx::InputError if radii are missing / non-positive or the cylinder radius is not > 0.
  void compute(const Packing& packing);
  const std::vector<int32_t>& mask() const { return mask_; }  // RegionBit per particle
  double diameter() const { return d_; }                      // the d used for the layer test
  std::size_t count(int32_t bit) const;                        // particles with that bit
  std::size_t count_core() const;                              // mask == 0
  std::size_t count_cw_and_bw() const;

 private:
  void top_from_surface(const Packing& p, double gap);
  RegionOptions opt_;
  double d_ = 0;
  std::vector<int32_t> mask_;
};

}  // namespace gx::ana
