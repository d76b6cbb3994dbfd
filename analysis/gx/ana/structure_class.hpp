// Structure classes on (Q6, W-hat4) and W-hat6 (paper Figs. 5-7; docs/metrics.md "Structure classes").
//
// Reference points (perfect lattices, 12 neighbours, docs/metrics.md "Steinhardt parameters"):
//   FCC (Q6 0.5745, W4 -0.1593), HCP (0.4848, 0.1341), surface hexagon (0.3619, -0.1586).
// classify_structure(): nearest reference in the scaled (Q6, W4) plane,
//   dist^2 = ((Q6 - Q6_ref) / q6_scale)^2 + ((W4 - W4_ref) / w4_scale)^2,
// accepted when dist <= 1 (an elliptic window). The scales are the spread that positional noise
// gives each lattice: W4 is the noisier coordinate (5 % noise moves HCP's W4 from 0.134 to about
// 0.05 +- 0.06, and FCC's from -0.159 to about -0.06), so w4_scale = 0.16 and q6_scale = 0.10.
// Guards before the nearest-reference test:
//   * icosahedral-like (W6 <= ico_w6_max = -0.08): other. The icosahedron centre has W6 = -0.170
//     (FCC/HCP -0.013), Q6 0.663 and W4 = 0 (Q4 = 0); without the guard its (Q6, W4) would lie
//     within reach of FCC's window.
//   * BCC is a fourth reference point, a candidate only when W6 > 0 (paper Fig. 7; FCC and HCP
//     have W6 = -0.013 and -0.012). Its point is (Q6 0.53, W4 -0.08), not the textbook Q6 0.511:
//     0.511 is BCC over its 14 first+second shell neighbours, and with 12 neighbours BCC cuts
//     through the second shell (4 of 6 taken, tie-ambiguous); measured on BCC with 0-3 % noise,
//     12 neighbours: Q6 0.53-0.54, W4 -0.07 to -0.09, W6 about +0.009.
//     Rule: W6 > 0 and inside BCC's window -> BCC (it overlaps FCC's window: tie-broken BCC
//     subsets reach W4 -0.12, and FCC almost never has W6 > 0); otherwise nearest of FCC, HCP,
//     surface hexagon. A window, not "W6 > 0 wins": 10 % of HCP at 5 % noise has W6 > 0, but
//     its W4 > 0 lies outside BCC's window, so it stays HCP.
// Measured (periodic lattices, 12 neighbours, Gaussian noise sigma per component in d):
//   sigma 0.03: FCC 100 % fcc; HCP 99 % hcp; BCC 99.9 % bcc.
//   sigma 0.05: see test_structure_class.cpp for the asserted fractions.
// An icosahedral vertex (12 nearest = the centre, 5 ring neighbours, 6 farther particles) has
// HCP's W4 exactly (0.134) but Q6 = 0.231: it is 2.5 q6_scale from HCP and is "other": its
// neighbourhood is not a crystal, and Q6 is what says so.
// fig6_class(): the paper's Fig. 6 windows: distorted HCP 0.465 <= Q6 <= 0.505 with W4 >= 0.08,
// rupture 0.465 <= Q6 <= 0.505 with |W4| <= 0.02; otherwise kClassOther.
#pragma once
#include <cstdint>

#include "gx/ana/order_analysis.hpp"

namespace gx::ana {

struct StructureClassOptions {
  double q6_scale = 0.10;
  double w4_scale = 0.16;
  double window = 1.0;           // accepted scaled distance
  double ico_w6_max = -0.08;     // W6 <= this: icosahedral-like, other
  double bcc_q6 = 0.53;           // BCC reference point for 12 neighbours (see above)
  double bcc_w4 = -0.08;
  double bcc_w6_min = 0.0;       // BCC needs W6 > this (strict), paper Fig. 7
};

struct StructureReference {
  int32_t cls;
  double q6, w4;
};
// FCC, HCP, surface hexagon reference points (docs/metrics.md "Steinhardt parameters" values).
extern const StructureReference kStructureReferences[3];

int32_t classify_structure(double q6, double w4, double w6, const StructureClassOptions& options = {});
int32_t fig6_class(double q6, double w4);

}  // namespace gx::ana
