// Contact (coordination) number: Z_i = number of particles j != i with
//   |r_ij| - (r_i + r_j) < gap_tolerance * d_ij,   d_ij = r_i + r_j (the pair's mean diameter),
// i.e. touching or overlapping spheres and spheres closer than the tolerance (XCT centroids and
// DEM overlaps are never exactly at contact). Default tolerance 0.02 d. Periodic box axes use
// minimum-image bonds (all images within the cutoff when the box is small); other containers are
// non-periodic and walls are not particles. Cell list with cutoff 2 r_max (1 + tolerance).
#pragma once
#include <cstdint>
#include <utility>
#include <vector>

#include "gx/packing.hpp"

namespace gx::ana {

struct CoordinationOptions {
  double gap_tolerance = 0.02;  // units of d_ij
  bool store_contacts = false;  // keep the contact pairs (i < j)
  int threads = 0;              // 0 = OpenMP default
};

class Coordination {
 public:
  explicit Coordination(CoordinationOptions options = {});
  void compute(const Vec3List& positions, const std::vector<double>& radii, const Container& container);
  const std::vector<int32_t>& coordination() const { return z_; }
  double mean() const { return mean_; }  // over all particles
  // Mean over the particles with mask[i] != 0 (e.g. not flagged cut); NaN when none.
  double mean(const std::vector<uint8_t>& mask) const;
  const std::vector<std::pair<int64_t, int64_t>>& contacts() const { return contacts_; }

 private:
  CoordinationOptions options_;
  std::vector<int32_t> z_;
  double mean_ = 0;
  std::vector<std::pair<int64_t, int64_t>> contacts_;
};

}  // namespace gx::ana
