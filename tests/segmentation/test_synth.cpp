#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "gx/seg/filters.hpp"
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

namespace {
gx::seg::Volume render_all(const gx::Packing& p, const gx::seg::SynthParams& P) {
  gx::seg::SynthTruth t;
  return gx::seg::render_synthetic(p, P, &t);
}
}  // namespace

// Streaming in z-chunks only bounds memory: chunks of 1 page (smaller than the blur radius), 3 and 7
// pages give exactly (bit for bit) the voxels of a single chunk, with every effect on (blur, rings,
// cupping, Gaussian + Poisson noise, FOV mask, crops in z and xy).
TEST(SynthRender, StreamedChunksAreBitIdentical) {
  gx::Packing p = segtest::small_packing(60, 3);
  gx::seg::SynthParams P;
  P.voxels_per_diameter = 9;
  P.blur = 1.2; P.noise = 6; P.poisson_scale = 1.0; P.rings = 5; P.rotation_offset = 3; P.cupping = 0.1;
  P.fov_mask = true; P.crop_z0 = 4; P.crop_z1 = 40; P.crop_xy = 2;
  P.chunk_pages = 100000;
  const gx::seg::Volume ref = render_all(p, P);
  ASSERT_EQ(ref.nz, 36);
  for (int chunk : {1, 3, 7}) {
    P.chunk_pages = chunk;
    const gx::seg::Volume v = render_all(p, P);
    ASSERT_EQ(v.size(), ref.size());
    std::size_t diff = 0;
    for (std::size_t i = 0; i < v.size(); ++i) diff += std::memcmp(&v.data[i], &ref.data[i], sizeof(float)) != 0;
    EXPECT_EQ(diff, 0u) << "chunk " << chunk;
  }
  // The page callback sees pages in order with the header's size.
  int next = 0;
  gx::seg::Volume h;
  P.chunk_pages = 5;
  gx::seg::render_synthetic_pages(
      p, P, nullptr, [&](const gx::seg::Volume& hd) { h = hd; },
      [&](int k, const float* page) {
        EXPECT_EQ(k, next++);
        EXPECT_EQ(std::memcmp(page, ref.data.data() + ref.index(0, 0, k), sizeof(float) * h.nx * h.ny), 0);
      });
  EXPECT_EQ(next, ref.nz);
  EXPECT_TRUE(h.data.empty());
}

// Independent check of the streamed PSF: rendering with blur sigma equals rendering without blur
// followed by the whole-volume gaussian_blur of filters.cpp, bit for bit (same sampled kernel,
// replicated borders).
TEST(SynthRender, StreamedBlurEqualsWholeVolumeBlur) {
  gx::Packing p = segtest::small_packing(60, 4);
  gx::seg::SynthParams P;
  P.voxels_per_diameter = 8;
  P.noise = 0; P.cupping = 0.05; P.chunk_pages = 4;
  P.blur = 0;
  gx::seg::Volume sharp = render_all(p, P);
  gx::seg::gaussian_blur(sharp, 0.9);
  P.blur = 0.9;
  const gx::seg::Volume v = render_all(p, P);
  ASSERT_EQ(v.size(), sharp.size());
  std::size_t diff = 0;
  for (std::size_t i = 0; i < v.size(); ++i) diff += v.data[i] != sharp.data[i];
  EXPECT_EQ(diff, 0u);
}
