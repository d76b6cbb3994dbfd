#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "gx/seg/subvoxel_fit.hpp"

using gx::seg::blurred_ball;

// P(0; R, s) is the chi(3) CDF at R/s: erf(u/sqrt2) - sqrt(2/pi) u exp(-u^2/2), u = R/s.
TEST(BlurredBall, CentreValueIsChi3Cdf) {
  for (double R : {2.0, 5.0, 8.0}) for (double s : {0.5, 1.0, 2.0}) {
    const double u = R / s;
    const double want = std::erf(u / std::sqrt(2.0)) - std::sqrt(2.0 / M_PI) * u * std::exp(-u * u / 2);
    EXPECT_NEAR(blurred_ball(0.0, R, s), want, 2e-3) << R << " " << s;  // d clamped to 1e-3
  }
}

// Monte Carlo oracle: fraction of N(p, s^2 I) samples inside the ball; 400k samples, sd <= 8e-4.
TEST(BlurredBall, MatchesMonteCarloConvolution) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0, 1);
  const double R = 6.0, s = 1.3;
  for (double d : {0.0, 3.0, 5.5, 6.0, 7.0, 9.0}) {
    int in = 0;
    const int n = 400000;
    for (int i = 0; i < n; ++i) {
      double x = d + s * g(rng), y = s * g(rng), z = s * g(rng);
      in += x * x + y * y + z * z < R * R;
    }
    EXPECT_NEAR(blurred_ball(d, R, s), double(in) / n, 4e-3) << d;
  }
}

TEST(BlurredBall, DerivativesMatchFiniteDifferences) {
  for (double d : {0.5, 4.0, 6.2, 8.0}) {
    const double R = 6.0, s = 1.1, h = 1e-5;
    double dd, dR, ds;
    blurred_ball(d, R, s, &dd, &dR, &ds);
    EXPECT_NEAR(dd, (blurred_ball(d + h, R, s) - blurred_ball(d - h, R, s)) / (2 * h), 1e-6);
    EXPECT_NEAR(dR, (blurred_ball(d, R + h, s) - blurred_ball(d, R - h, s)) / (2 * h), 1e-6);
    EXPECT_NEAR(ds, (blurred_ball(d, R, s + h) - blurred_ball(d, R, s - h)) / (2 * h), 1e-6);
  }
}

// A single rendered blurred ball at a sub-voxel position: the fit recovers it (noise-free model data).
TEST(SphereFitter, RecoversModelBall) {
  gx::seg::Volume v;
  v.nx = v.ny = v.nz = 32;
  v.data.resize(v.size());
  const gx::Vec3 c(15.3, 16.7, 15.55);
  const double R = 7.2, s = 1.0;
  for (int k = 0; k < 32; ++k)
    for (int j = 0; j < 32; ++j)
      for (int i = 0; i < 32; ++i)
        v.at(i, j, k) = float(80 + 90 * blurred_ball((gx::Vec3(i, j, k) - c).norm(), R, s));
  gx::seg::SphereFit init;
  init.centre = gx::Vec3(15, 17, 16);
  init.radius = 6.5;
  init.sigma = 1.5;
  init.fg = 150;
  init.bg = 90;
  auto fits = gx::seg::SphereFitter(20, 1).compute(v, gx::seg::FitDomain{}, {init});
  ASSERT_EQ(fits.size(), 1u);
  EXPECT_TRUE(fits[0].ok);
  EXPECT_NEAR((fits[0].centre - c).norm(), 0.0, 1e-3);
  EXPECT_NEAR(fits[0].radius, R, 1e-3);
  EXPECT_NEAR(fits[0].sigma, s, 1e-3);
  EXPECT_NEAR(fits[0].fg, 170, 0.05);
  EXPECT_NEAR(fits[0].bg, 80, 0.05);
}

// Rendered (partial volume + PSF + noise) pair of touching beads: both fitted to < 0.05 voxel.
#include "gx/seg/synth_render.hpp"
TEST(SphereFitter, RecoversRenderedTouchingPair) {
  gx::Packing p;
  p.position.push_back(gx::Vec3(0.0101e-3, 0.0203e-3, 1.5e-3));
  p.position.push_back(gx::Vec3(2.3e-3 * 0.6, 2.3e-3 * 0.8, 1.5e-3));
  p.radius = {1.15e-3, 1.15e-3};
  p.id = {1, 2};
  gx::seg::SynthParams P;
  P.voxels_per_diameter = 14;
  P.blur = 0.8;
  P.noise = 2;
  P.container = false;
  gx::seg::SynthTruth t;
  gx::seg::Volume v = gx::seg::render_synthetic(p, P, &t);
  std::vector<gx::seg::SphereFit> init(2);
  for (int b = 0; b < 2; ++b) {
    init[b].centre = t.centre_vox[b] + gx::Vec3(0.4, -0.3, 0.3);
    init[b].radius = 6;
    init[b].sigma = 1;
    init[b].fg = 160;
    init[b].bg = 90;
  }
  auto fits = gx::seg::SphereFitter(15, 3).compute(v, gx::seg::FitDomain{}, init);
  for (int b = 0; b < 2; ++b) {
    EXPECT_TRUE(fits[b].ok);
    EXPECT_LT((fits[b].centre - t.centre_vox[b]).norm(), 0.05) << b;
    EXPECT_NEAR(fits[b].radius, 7.0, 0.05);
    EXPECT_LT(fits[b].rms, 2.5);  // noise sd 2 + quantisation 0.29
  }
}

// `active`: inactive beads are returned unchanged; an active one is fitted as without the mask.
TEST(SphereFitter, ActiveMaskFitsOnlyFlaggedBeads) {
  gx::seg::Volume v;
  v.nx = 64; v.ny = v.nz = 32;
  v.data.resize(v.size());
  const gx::Vec3 c1(15.3, 16.7, 15.55), c2(45.6, 15.2, 16.1);
  for (int k = 0; k < v.nz; ++k)
    for (int j = 0; j < v.ny; ++j)
      for (int i = 0; i < v.nx; ++i)
        v.at(i, j, k) = float(80 + 90 * (blurred_ball((gx::Vec3(i, j, k) - c1).norm(), 7.0, 1.0) +
                                         blurred_ball((gx::Vec3(i, j, k) - c2).norm(), 7.0, 1.0)));
  gx::seg::SphereFit a, b;
  a.centre = gx::Vec3(15, 17, 16); b.centre = gx::Vec3(46, 15, 16);
  a.radius = b.radius = 6.8; a.sigma = b.sigma = 1.2; a.fg = b.fg = 160; a.bg = b.bg = 85;
  const std::vector<char> only_second{0, 1};
  auto fits = gx::seg::SphereFitter(20, 1).compute(v, gx::seg::FitDomain{}, {a, b}, &only_second);
  EXPECT_EQ(fits[0].centre, a.centre);
  EXPECT_EQ(fits[0].change, 0.0);
  EXPECT_TRUE(fits[1].ok);
  EXPECT_NEAR((fits[1].centre - c2).norm(), 0.0, 2e-3);
  EXPECT_GT(fits[1].change, 0.3);
}

// ball_usable is the conservative test the fitter uses to skip the per-voxel domain test: where it
// says yes, every point of the ball must pass usable() (checked on 2000 random points per ball, the
// surface included); balls far from every limit must get a yes (else the shortcut never fires).
TEST(FitDomain, BallUsableImpliesEveryPointUsable) {
  gx::seg::FitDomain dom;
  dom.has_cylinder = true;
  dom.axis_point = gx::Vec3(50.3, 49.7, 0);
  dom.axis_dir = gx::Vec3(0.02, -0.01, 1).normalized();
  dom.r_limit = 40;
  dom.has_plate = true;
  dom.s_min = 8.5;
  dom.has_fov = true;
  dom.fov_x = 50; dom.fov_y = 50; dom.fov_r = 44;
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> pos(0, 100), rad(2, 15), u(-1, 1);
  int yes = 0;
  for (int b = 0; b < 400; ++b) {
    const gx::Vec3 c(pos(rng), pos(rng), pos(rng));
    const double r = rad(rng);
    if (!dom.ball_usable(c.x(), c.y(), c.z(), r)) continue;
    ++yes;
    for (int s = 0; s < 2000; ++s) {
      gx::Vec3 d(u(rng), u(rng), u(rng));
      if (d.norm() < 1e-9) continue;
      d *= (s % 2 ? 1.0 : std::cbrt(0.5 * (u(rng) + 1))) / d.norm();  // surface or inside
      const gx::Vec3 p = c + r * d;
      ASSERT_TRUE(dom.usable(p.x(), p.y(), p.z())) << "ball " << b << " point " << s;
    }
  }
  EXPECT_GT(yes, 20);
  EXPECT_TRUE(dom.ball_usable(50, 50, 40, 10));
  EXPECT_FALSE(dom.ball_usable(50, 50, 12, 10));  // reaches below the plate
  EXPECT_FALSE(dom.ball_usable(85, 50, 40, 10));  // crosses the wall
}
