// Global packing fraction of docs/metrics.md "Packing fraction": particle volume over
// the container volume up to the bed height, phi = sum_i (4/3 pi r_i^3) / V_container(H).
//
// Every sphere counts whole (spheres do not cross the plate or the wall in a real packing; a
// sphere sticking out of the bed top is part of the bed).
// Bed height H (container frame, z up from the bottom plate):
// - the lid position lid_z when the cylinder has one, or `bed_height` when given;
// - else the mean of z_i + r_i over the top layer: the particles whose top z_i + r_i lies within
//   `top_layer_diameters` (default 1 d) of the highest particle top. This is the height of the
//   bed's (rough) top surface; max(z + r) alone would count the voids between the top spheres.
// Box containers: the box volume when z is periodic or has no free top (the box is the
// container); otherwise (estimate_box_top) the box cross-section times (H - lo.z), H as above.
// Core variant: particles whose centres lie at least `core_margin_diameters` (2 d) from the wall,
// the plate and the bed top, over the volume of that core region. Counting whole spheres by their
// centres is an unbiased estimate of the core's packing fraction for a homogeneous core.
// d = mean diameter. Units: volumes in m^3, heights in m.
#pragma once
#include <limits>
#include <vector>

#include "gx/packing.hpp"

namespace gx::ana {

struct PackingFractionOptions {
  double bed_height = std::numeric_limits<double>::quiet_NaN();  // NaN: lid or estimated
  double top_layer_diameters = 1.0;
  double core_margin_diameters = 2.0;
  bool estimate_box_top = false;  // non-periodic box: estimate the bed top instead of using hi.z
};

struct PackingFractionResult {
  double phi = std::numeric_limits<double>::quiet_NaN();       // global
  double bed_height = std::numeric_limits<double>::quiet_NaN();  // H (m), container frame
  bool bed_height_estimated = false;
  double particle_volume = 0, container_volume = 0;  // m^3
  std::size_t n = 0;
  double phi_core = std::numeric_limits<double>::quiet_NaN();  // NaN when the core is empty
  double core_volume = 0;
  std::size_t n_core = 0;
};

class PackingFraction {
 public:
  explicit PackingFraction(PackingFractionOptions options = {});
  // Throws gx::InputError for Kind::none (no container volume), size mismatches, bad radii.
  void compute(const Vec3List& positions, const std::vector<double>& radii, const Container& container);
  const PackingFractionResult& result() const { return result_; }

 private:
  PackingFractionOptions options_;
  PackingFractionResult result_;
};

// The estimated bed height (mean top of the top layer, see above), in the container frame.
double estimate_bed_height(const Vec3List& positions, const std::vector<double>& radii,
                           double top_layer_diameters = 1.0);

}  // namespace gx::ana
