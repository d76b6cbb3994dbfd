// Random dense packings of spheres in a cylinder, for tests, benchmarks and sample data.
//
// Algorithm (documented so that results can be reproduced): N centres are drawn uniformly in the
// cylinder (radius R_c, height H chosen for a target packing fraction phi0 = 0.5) with radii
// r_i = r (1 + p g_i), g_i ~ N(0,1) clipped to +-2. The radii are scaled by s, grown from 0.5 to 1 in
// 50 stages; at each stage (and then up to `max_iterations` times at s = 1) every overlapping pair is
// pushed apart along its centre line by half the overlap each (cell list), every sphere is pushed
// back inside the wall (rho <= R_c - r_i) and above the plate (z >= r_i), and all spheres are
// moved down by 0.002 r (a weak gravity that compacts the bed; the top is free). It stops when the
// largest overlap is below 1e-5 r or the iterations run out (overlaps then stay below ~1e-3 r:
// 0.01 voxel at 16 voxels per diameter, invisible in a rendering; the tests check 1e-3 r). Not a mechanically stable packing, but dense (phi ~ 0.55-0.6)
// and random, with wall and plate layers like a poured bed. Units: those of r and R_c; frame:
// container frame (axis z, origin at the centre of the bottom plate).
#pragma once
#include <cstdint>

#include "gx/packing.hpp"

namespace gx::seg {

struct SyntheticPackingParams {
  int n = 300;
  double radius = 1.15e-3;           // mean bead radius (m)
  double polydispersity = 0.0;       // relative sd of radii
  double container_radius = 0.0;     // inner cylinder radius (m); <= 0: chosen for aspect ~1
  double target_fraction = 0.5;      // initial fraction used to size the bed height
  int max_iterations = 4000;
  uint64_t seed = 1;
};

// Returns the packing in the container frame, Container::make_cylinder(R_c), ids 1..N. Its
// `observables["max_overlap_rel"]` holds the final largest overlap / r.
Packing make_synthetic_packing(const SyntheticPackingParams& params);

}  // namespace gx::seg
