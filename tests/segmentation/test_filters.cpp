// Distance map and chunked smoothing against brute-force oracles; the tabulated profile against
// the exact one.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "gx/seg/filters.hpp"
#include "gx/seg/subvoxel_fit.hpp"

namespace {

gx::seg::Volume random_volume(int nx, int ny, int nz, uint64_t seed) {
  gx::seg::Volume v;
  v.nx = nx; v.ny = ny; v.nz = nz;
  v.data.resize(v.size());
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(0, 255);
  for (float& x : v.data) x = u(rng);
  return v;
}

}  // namespace

// Oracle (brute force): min over all contour voxels (foreground voxels with a background voxel
// among their 26 in-volume neighbours) of the squared distance. This is the inside of ITK's
// SignedMaurerDistanceMapImageFilter, which the seeding thresholds were tuned on (checked: max
// |difference| 0 on the 100^3 volume of tests/cli/seg_roundtrip.sh).
TEST(DistanceMap, MatchesBruteForceOnRandomBlobs) {
  const int nx = 23, ny = 17, nz = 14;
  std::vector<uint8_t> mask(nx * ny * nz, 0);
  std::mt19937_64 rng(5);
  // Foreground = union of random balls (so there are deep interiors), a few random holes.
  std::uniform_real_distribution<double> ux(0, nx), uy(0, ny), uz(0, nz), ur(2, 6);
  for (int b = 0; b < 6; ++b) {
    const double cx = ux(rng), cy = uy(rng), cz = uz(rng), r = ur(rng);
    for (int k = 0; k < nz; ++k)
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i)
          if ((i - cx) * (i - cx) + (j - cy) * (j - cy) + (k - cz) * (k - cz) < r * r) mask[(k * ny + j) * nx + i] = 1;
  }
  for (int h = 0; h < 20; ++h) mask[rng() % mask.size()] = 0;
  auto idx = [&](int i, int j, int k) { return std::size_t((k * ny + j) * nx + i); };
  std::vector<uint8_t> contour(mask.size(), 0);
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        if (!mask[idx(i, j, k)]) continue;
        for (int c = std::max(0, k - 1); c <= std::min(nz - 1, k + 1); ++c)
          for (int b = std::max(0, j - 1); b <= std::min(ny - 1, j + 1); ++b)
            for (int a = std::max(0, i - 1); a <= std::min(nx - 1, i + 1); ++a)
              if (!mask[idx(a, b, c)]) contour[idx(i, j, k)] = 1;
      }
  const auto dm = gx::seg::distance_map(mask, nx, ny, nz);
  int checked = 0, interior = 0;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const std::size_t q = idx(i, j, k);
        if (!mask[q] || contour[q]) { EXPECT_EQ(dm.d2[q], 0); EXPECT_EQ(dm[q], 0.0f); continue; }
        long best = 65535;
        for (int c = 0; c < nz; ++c)
          for (int b = 0; b < ny; ++b)
            for (int a = 0; a < nx; ++a)
              if (contour[idx(a, b, c)]) best = std::min<long>(best, (a - i) * (a - i) + (b - j) * (b - j) + (c - k) * (c - k));
        ASSERT_EQ(dm.d2[q], best) << i << " " << j << " " << k;
        EXPECT_FLOAT_EQ(dm[q], float(std::sqrt(double(best))));
        ++interior;
      }
  for (auto m : mask) checked += m;
  EXPECT_GT(checked, 500);
  EXPECT_GT(interior, 100);
}

// Convention check: one background voxel in a foreground block. Its 26 neighbours are the contour
// (0: a corner neighbour is 0, not sqrt(3) - 1); beyond, the distance to the nearest of them.
TEST(DistanceMap, FullyConnectedContour) {
  const int n = 9;
  std::vector<uint8_t> mask(n * n * n, 1);
  auto q = [&](int i, int j, int k) { return std::size_t((k * n + j) * n + i); };
  mask[q(4, 4, 4)] = 0;
  const auto dm = gx::seg::distance_map(mask, n, n, n);
  EXPECT_EQ(dm[q(4, 4, 4)], 0.0f);
  EXPECT_EQ(dm[q(5, 5, 5)], 0.0f);
  EXPECT_EQ(dm[q(3, 5, 4)], 0.0f);
  EXPECT_FLOAT_EQ(dm[q(6, 4, 4)], 1.0f);
  EXPECT_FLOAT_EQ(dm[q(6, 6, 6)], std::sqrt(3.0f));
  EXPECT_FLOAT_EQ(dm[q(8, 4, 4)], 3.0f);  // the volume border is not background
}

TEST(DistanceMap, NoBackgroundSaturates) {
  std::vector<uint8_t> mask(5 * 4 * 3, 1);
  const auto dm = gx::seg::distance_map(mask, 5, 4, 3);
  for (auto d : dm.d2) EXPECT_EQ(d, 65535);
}

// The chunked smoothing + threshold equals gaussian_blur + threshold (same kernel) except for voxels
// within the 16-bit code resolution of the threshold; a fixed threshold gives the same mask.
TEST(SmoothThreshold, MatchesWholeVolumeBlur) {
  gx::seg::Volume v = random_volume(37, 29, 75, 9);  // 75 pages: several chunks? (chunk <= 32)
  for (int k = 0; k < v.nz; ++k)  // structure so that Otsu has two classes
    for (int j = 0; j < v.ny; ++j)
      for (int i = 0; i < v.nx; ++i)
        if ((i / 6 + j / 6 + k / 6) % 2) v.at(i, j, k) = 0.3f * v.at(i, j, k) + 170;
  std::vector<uint8_t> inside(v.nx * v.ny, 1);
  inside[3] = 0;
  std::vector<uint8_t> mask, mask_fixed;
  const double t = gx::seg::smooth_threshold(v, 1.1, inside, std::nan(""), mask);
  gx::seg::Volume b = v;
  gx::seg::gaussian_blur(b, 1.1);
  int differ = 0, near = 0;
  const double res = 255.0 / 65535;
  for (std::size_t q = 0; q < v.size(); ++q) {
    const bool want = inside[q % (v.nx * v.ny)] && b.data[q] > t;
    if (std::abs(b.data[q] - t) < 2 * res + 1e-3) { ++near; continue; }
    differ += want != bool(mask[q]);
  }
  EXPECT_EQ(differ, 0);
  EXPECT_LT(near, 50);
  gx::seg::smooth_threshold(v, 1.1, inside, t, mask_fixed);
  int differ_fixed = 0;
  for (std::size_t q = 0; q < v.size(); ++q)
    if (std::abs(b.data[q] - t) >= 1e-3) differ_fixed += (inside[q % (v.nx * v.ny)] && b.data[q] > t) != bool(mask_fixed[q]);
  EXPECT_EQ(differ_fixed, 0);
}

TEST(BlurredBall, TabulatedProfileMatchesExact) {
  double worst = 0, worst_d = 0;
  for (double R : {3.0, 8.0, 20.0})
    for (double s : {0.4, 1.0, 2.5})
      for (double d = 0; d < R + 8 * s; d += 0.0137) {
        double a1, b1, c1, a2, b2, c2;
        const double p1 = gx::seg::blurred_ball(d, R, s, &a1, &b1, &c1);
        const double p2 = gx::seg::blurred_ball_fast(d, R, s, &a2, &b2, &c2);
        worst = std::max(worst, std::abs(p1 - p2));
        worst_d = std::max({worst_d, std::abs(a1 - a2) * s, std::abs(b1 - b2) * s, std::abs(c1 - c2) * s});
      }
  EXPECT_LT(worst, 2e-5);    // the header's bound
  EXPECT_LT(worst_d, 1e-4);  // derivatives (times sigma: dimensionless)
}
