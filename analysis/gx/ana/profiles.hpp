// Radial and axial density profiles of a packing in its container (container frame: axis z,
// origin at the bottom-plate centre).
//
// Radial (cylinders): bins of width w (`bin_width_diameters` * d, d = mean diameter) in the
// distance from the cylindrical wall, xi = R - rho, bin k = [k w, (k+1) w) (the innermost bin is
// cut at the axis), restricted to z in [z_lo, z_hi]:
//   number density   n_k   = (centres in the bin) / V_k,          V_k = pi (rho_out^2 - rho_in^2)(z_hi - z_lo)
//   packing fraction phi_k = sum_i |sphere_i ∩ bin_k ∩ z range| / V_k
// The sphere-shell intersection is integrated over z by Gauss-Legendre quadrature (`quadrature`
// nodes on each piece between the kinks, where a slice circle touches a bin edge) of the exact
// circle-circle intersection area of each slice; the sum over all bins of a sphere inside the
// wall is exact, a single bin is accurate to ~1e-6 of the sphere volume. This is the standard oscillating
// wall profile (peaks at xi = r, r + ~0.87 d, ...).
// Axial (cylinders and boxes): bins of width w along z from z_lo; phi_k uses the exact volume of
// the sphere slab, the bin volume is the cross-section (pi R^2 or the box's x-y area) times w.
// Default z range: [0, H] for cylinders (H = lid_z or the estimated bed height, see
// packing_fraction.hpp), [lo.z, hi.z] for boxes.
#pragma once
#include <cstdint>
#include <limits>
#include <vector>

#include "gx/packing.hpp"

namespace gx::ana {

struct ProfileOptions {
  double bin_width_diameters = 0.05;
  double z_lo = std::numeric_limits<double>::quiet_NaN();  // NaN: default range
  double z_hi = std::numeric_limits<double>::quiet_NaN();
  int quadrature = 12;  // Gauss-Legendre nodes per smooth piece of a sphere's z extent
  int threads = 0;
};

struct Profile {
  std::vector<double> coordinate;        // bin centre: xi (wall distance, m) or z (m)
  std::vector<double> lower, upper;      // bin bounds (m)
  std::vector<int64_t> count;            // centres in the bin
  std::vector<double> number_density;    // m^-3
  std::vector<double> packing_fraction;  // dimensionless
  double diameter = 0;                   // d used for the bin width (m)
};

class DensityProfiles {
 public:
  explicit DensityProfiles(ProfileOptions options = {});
  // Kind::none: throws InputError. Radial profile only for cylinders (empty otherwise).
  void compute(const Vec3List& positions, const std::vector<double>& radii, const Container& container);
  const Profile& radial() const { return radial_; }
  const Profile& axial() const { return axial_; }
  double z_lo() const { return z_lo_; }
  double z_hi() const { return z_hi_; }

 private:
  ProfileOptions options_;
  Profile radial_, axial_;
  double z_lo_ = 0, z_hi_ = 0;
};

// Area of the intersection of a circle of radius a centred at the origin with a circle of radius s
// whose centre is at distance c (exact lens formula; exposed for tests).
double circle_intersection_area(double a, double s, double c);

}  // namespace gx::ana
