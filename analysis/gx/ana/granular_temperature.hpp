// Granular temperature per particle (seed paper eq 12, as fixed by docs/metrics.md
// "Granular temperature"):
//   ensemble E(i) = {i} + N12(i) (n = 13, default) or N12(i) alone (n = 12, include_self = false);
//   GT_a(i) = (1/n) sum_{k in E(i)} (v_k,a - mean_{E(i)} v_a)^2, a = x, y, z (population variance
//   of the raw velocities, no mean-flow subtraction beyond the ensemble mean);
//   GT(i) = (GT_x + GT_y + GT_z) / 3.
// Units: velocity^2 (m^2/s^2 for SI packings).
//
// Group averages (paper Fig. 4): solid-like = at least `min_connections` connected neighbours
// (CosSimi > 0.7, i.e. OrderIndex::connections()); liquid-like (LL) = fewer. Solid-like particles
// split into highly crystallised (HC, S6 > 10) and moderately ordered (MO, S6 <= 10). The paper's
// "connection criterion" is that of its ref. [49] (ten Wolde / Frenkel style): a particle is
// solid-like with 7 or more connections out of its 12 neighbours, so the default is 7. With it,
// a liquid-like particle has S6 <= 6 + 6 * 0.7 = 10.2, consistent with the paper's remark that
// no liquid-like particle exceeds S6 = 10 in practice.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include "gx/ana/neighbours.hpp"
#include "gx/packing.hpp"

namespace gx::ana {

class GranularTemperature {
 public:
  explicit GranularTemperature(bool include_self = true);
  // velocities: N entries (same order as the neighbour list). Throws gx::InputError if sizes
  // differ or a velocity is not finite.
  void compute(const NeighbourList& neighbours, const Vec3List& velocities);
  const std::vector<double>& gt() const { return gt_; }
  const std::vector<double>& gt_axis(int a) const { return axis_[a]; }  // GT_x, GT_y, GT_z
  bool include_self() const { return include_self_; }

 private:
  bool include_self_;
  std::vector<double> gt_;
  std::vector<double> axis_[3];
};

// Mean GT of the three groups of paper Fig. 4 (NaN for an empty group).
struct GtGroupAverages {
  double highly_crystallised = 0, moderately_ordered = 0, liquid_like = 0, all = 0;
  std::size_t n_highly_crystallised = 0, n_moderately_ordered = 0, n_liquid_like = 0, n_all = 0;
};
// included: empty = all particles count.
GtGroupAverages gt_group_averages(const std::vector<double>& gt, const std::vector<double>& s6,
                                  const std::vector<int32_t>& connections,
                                  const std::vector<uint8_t>& included = {}, int min_connections = 7,
                                  double s6_highly_crystallised = 10.0);

}  // namespace gx::ana
