#include <gtest/gtest.h>

#include <cmath>

#include "seg_test_util.hpp"

TEST(SyntheticPacking, DenseNonOverlappingInsideCylinder) {
  gx::Packing p = segtest::small_packing(300, 5);
  ASSERT_EQ(p.size(), 300u);
  const double rc = p.container.cylinder.radius, r = p.radius[0];
  double vol = 0, ztop = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    EXPECT_LE(std::hypot(p.position[i].x(), p.position[i].y()) + p.radius[i], rc * (1 + 1e-3));
    EXPECT_GE(p.position[i].z() - p.radius[i], -1e-4 * r);
    for (std::size_t j = 0; j < i; ++j) EXPECT_GE((p.position[i] - p.position[j]).norm(), (p.radius[i] + p.radius[j]) * (1 - 1e-3));
    vol += 4.0 / 3.0 * M_PI * std::pow(p.radius[i], 3);
    ztop = std::max(ztop, p.position[i].z());
  }
  // Packing fraction of the bed below its top bead centre layer (loose bound: RSA alone reaches 0.38).
  EXPECT_GT(vol / (M_PI * rc * rc * (ztop + r)), 0.45);
}

// Exact partial volume: the rendered occupancy integrates to 4/3 pi r^3 and its centroid is the centre.
TEST(SynthRender, PartialVolumeIsExact) {
  gx::Packing p;
  p.position.push_back(gx::Vec3(0.123e-3, -0.077e-3, 1.0e-3));
  p.radius.push_back(1.15e-3);
  p.id.push_back(1);
  gx::seg::SynthParams P;
  P.voxels_per_diameter = 13;
  P.blur = 0; P.noise = 0; P.container = false; P.mu_pore = 0; P.mu_air = 0; P.mu_bead = 1;
  gx::seg::SynthTruth t;
  gx::seg::Volume v = gx::seg::render_synthetic(p, P, &t);
  double s = 0;
  gx::Vec3 m = gx::Vec3::Zero();
  for (int k = 0; k < v.nz; ++k)
    for (int j = 0; j < v.ny; ++j)
      for (int i = 0; i < v.nx; ++i) { s += v.at(i, j, k); m += v.at(i, j, k) * gx::Vec3(i, j, k); }
  const double r = t.radius_vox[0];
  EXPECT_NEAR(s / (4.0 / 3.0 * M_PI * r * r * r), 1.0, 2e-3);  // 6x6 sub-columns: error ~1e-3
  EXPECT_NEAR((m / s - t.centre_vox[0]).norm(), 0.0, 5e-3);
  EXPECT_NEAR(t.voxel_size_mm, 2.3 / 13, 1e-9);
}
