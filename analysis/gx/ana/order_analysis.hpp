// Facade over the metric back-end: the whole per-particle metric set of the seed paper for one
// frame, computed the same way for experiment and simulation (docs/metrics.md decides every
// definition; per-region F6: docs/metrics.md "Order index" and "Regions"). Used by `analyze`,
// `demsim --until-F6`, and `compare`.
//
// Per particle: Q4, Q6 (eq 4), W-hat4, W-hat6 (eq 5), S6 (eq 7), f6 (eq 9), structure class,
// region (paper Fig. 3), granular temperature (eq 12, needs velocities). Per frame: F6 (eq 8) over
// included particles, per region (CW, BW, core, top), and over interior particles.
// Frame: container frame (axis z, origin at the bottom-plate centre) for cylinders.
#pragma once
#include <cstdint>
#include <vector>

#include "gx/packing.hpp"

namespace gx::ana {

// Region bits (a particle can be CW and BW at once; core = no bit set).
enum RegionBit : int32_t { kRegionCore = 0, kRegionCW = 1, kRegionBW = 2, kRegionTop = 4 };

// Structure classes on (Q6, W-hat4) and W-hat6 (paper Figs. 5-7); see structure_class.hpp for the
// windows and tolerances. Values are stable: they are stored in files.
enum StructureClass : int32_t {
  kClassOther = 0,
  kClassFCC = 1,
  kClassHCP = 2,
  kClassSurfaceHexagon = 3,
  kClassBCC = 4,
  kClassDistortedHCP = 5,  // paper Fig. 6: 0.465 <= Q6 <= 0.505, W4 >= 0.08
  kClassRupture = 6,       // paper Fig. 6: 0.465 <= Q6 <= 0.505, |W4| <= 0.02
};
const char* structure_class_name(int32_t cls);

struct OrderOptions {
  int neighbours = 12;                // N12
  double f6_threshold = 0.7;          // CosSimi > threshold counts as connected (strict)
  double layer_gap_diameters = 0.5;   // region layer test: wall gap < this * d
  bool gt_include_self = true;        // eq 12 ensemble {i} + N12(i) (n = 13); false: N12 alone
  bool compute_gt = true;             // ignored when the packing has no velocities
  int liquid_min_connections = 7;     // GT groups: fewer connected neighbours = liquid-like
  bool store_neighbours = false;      // fill OrderResult::neighbours (48 bytes per particle; no tool needs it)
};

struct OrderResult {
  std::vector<double> q4, q6, w4, w6, s6, f6, gt;  // gt empty without velocities
  std::vector<int32_t> structure_class;            // StructureClass
  std::vector<int32_t> fig6_class;                 // kClassDistortedHCP / kClassRupture / kClassOther
  std::vector<int32_t> region;                     // RegionBit mask
  std::vector<uint8_t> included;                   // 1: counts in statistics (not flagged cut)
  std::vector<int32_t> neighbours;                 // N x k, sorted by (distance, index); only with store_neighbours
  double F6 = 0, F6_cw = 0, F6_bw = 0, F6_core = 0, F6_top = 0;
  std::size_t n_included = 0, n_cw = 0, n_bw = 0, n_core = 0, n_top = 0, n_cw_and_bw = 0;
  // Added: interior = core particles whose k neighbours are all core (no wall/top layer in the
  // neighbourhood). Region F6 values are NaN when the region holds no included particle.
  double F6_interior = 0;
  std::size_t n_interior = 0;
  std::vector<int32_t> connections;  // connected neighbours (CosSimi > threshold) per particle
  // Mean GT of the paper's Fig. 4 groups (NaN when empty or without velocities); see
  // granular_temperature.hpp for the group rules.
  double gt_mean = 0, gt_highly_crystallised = 0, gt_moderately_ordered = 0, gt_liquid_like = 0;
  double layer_diameter = 0;  // the d of the region layer test (mean diameter)
};

class OrderAnalysis {
 public:
  explicit OrderAnalysis(OrderOptions options = {});
  // Particles flagged kFlagCut stay neighbours but are excluded from every statistic.
  void compute(const Packing& packing);
  const OrderResult& result() const { return result_; }
  // Stores the results in packing.fields / int_fields / observables under the names of
  // docs/formats.md (q4 q6 w4 w6 s6 f6 gt class fig6_class region; F6 F6_cw F6_bw F6_core F6_top).
  void attach_to(Packing& packing) const;

 private:
  OrderOptions options_;
  OrderResult result_;
};

}  // namespace gx::ana
