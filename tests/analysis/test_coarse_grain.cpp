// Gaussian coarse-graining (coarse_grain.hpp): the reference grid of
// tests/data/orientorder/cg_random_dense_open.csv (h = S6 of random_dense_open, r = 0.5),
// analytic single-particle values, truncation, 0/0 -> NaN, central slices.
#include <gtest/gtest.h>

#include <cmath>

#include "fixture_reader.hpp"
#include "gx/ana/coarse_grain.hpp"
#include "gx/ana/neighbours.hpp"
#include "gx/ana/order_index.hpp"
#include "gx/ana/steinhardt.hpp"
#include "gx/errors.hpp"

namespace {

using namespace gx::ana;

TEST(CoarseGrain, MatchesFixtureGrid) {
  const auto p = gx::test::read_fixture_xyz("random_dense_open.xyz");
  NeighbourList nl(12);
  nl.compute(p.position, p.container);
  Steinhardt st({6});
  st.compute(nl, p.position, p.container);
  OrderIndex oi;
  oi.compute(nl, st);
  CoarseGrain cg(3.0);
  cg.set_particles(p.position, {0.5}, oi.s6());
  const auto ref = gx::test::read_csv("cg_random_dense_open.csv");
  ASSERT_EQ(ref.rows.size(), 343u);
  gx::Vec3List pts;
  for (std::size_t r = 0; r < ref.rows.size(); ++r) pts.emplace_back(ref.num(r, "x"), ref.num(r, "y"), ref.num(r, "z"));
  std::vector<double> dens, w;
  cg.evaluate(pts, dens, w);
  // S6 agrees with the reference to ~1e-14 and a point sums a few dozen kernels of height
  // <= 1.0: 1e-11 absolute.
  for (std::size_t r = 0; r < pts.size(); ++r) {
    EXPECT_NEAR(dens[r], ref.num(r, "rho_S6_normalised"), 1e-11) << r;
    EXPECT_NEAR(dens[r] * CoarseGrain::literal_factor(0.5), ref.num(r, "rho_S6_eq11_literal"), 1e-12) << r;
    const double m = ref.num(r, "S6_local_weighted_mean");
    if (std::isnan(m)) EXPECT_EQ(w[r], 0.0);
    else EXPECT_NEAR(dens[r] / w[r], m, 1e-10) << r;
  }
}

TEST(CoarseGrain, SingleParticleAnalytic) {
  CoarseGrain cg(3.0);
  const double r = 0.7;
  cg.set_particles({gx::Vec3(1, 2, 3)}, {r}, {2.5});
  const double norm = 1.0 / (std::pow(2 * 3.14159265358979323846, 1.5) * r * r * r);
  std::vector<double> d, w;
  cg.evaluate({gx::Vec3(1, 2, 3), gx::Vec3(1 + r, 2, 3), gx::Vec3(1, 2, 3 + 2.999 * r), gx::Vec3(1, 2, 3 + 3.001 * r)}, d, w);
  EXPECT_NEAR(d[0], 2.5 * norm, 1e-14);
  EXPECT_NEAR(d[1], 2.5 * norm * std::exp(-0.5), 1e-14);
  EXPECT_NEAR(w[2], norm * std::exp(-0.5 * 2.999 * 2.999), 1e-16);
  EXPECT_EQ(w[3], 0.0);  // truncated at 3 r
  // Not renormalised: integral over the grid = sum h * 0.97070911 (mass inside 3 sigma).
  const auto g = Grid3::spanning(gx::Vec3(1 - 3 * r, 2 - 3 * r, 3 - 3 * r), gx::Vec3(1 + 3 * r, 2 + 3 * r, 3 + 3 * r), {121, 121, 121});
  const auto f = cg.on_grid(g);
  double integral = 0;
  for (double v : f.density) integral += v;
  integral *= g.spacing.prod();
  EXPECT_NEAR(integral / 2.5, 0.9707091134651118, 2e-3);  // Riemann sum of a truncated Gaussian
}

TEST(CoarseGrain, MeanFieldSlicesAndNaN) {
  CoarseGrain cg;
  cg.set_particles({gx::Vec3(0, 0, 0), gx::Vec3(0.3, 0, 0)}, {0.5, 0.5}, {4.0, 4.0});
  const auto g = Grid3::spanning(gx::Vec3(-1, -1, -1), gx::Vec3(5, 1, 1), {7, 3, 5});
  const auto f = cg.on_grid(g);
  EXPECT_NEAR(f.mean[g.index(1, 1, 2)], 4.0, 1e-14);  // constant field: mean = 4 wherever defined
  EXPECT_TRUE(std::isnan(f.mean[g.index(6, 1, 2)]));   // x = 5: no kernel reaches (0/0 -> NaN)
  EXPECT_EQ(f.density[g.index(6, 1, 2)], 0.0);
  const auto sx = f.central_slice(0, 0), sz = f.central_slice(2, 1);
  EXPECT_EQ(sx.index, 3);
  EXPECT_EQ(sx.nu, 3);
  EXPECT_EQ(sx.nv, 5);
  EXPECT_EQ(sx.at(1, 2), f.density[g.index(3, 1, 2)]);
  EXPECT_EQ(sz.nu, 7);
  EXPECT_EQ(sz.nv, 3);
  EXPECT_NEAR(sz.at(1, 1), 4.0, 1e-14);
  EXPECT_THROW(cg.set_particles({gx::Vec3::Zero()}, {0.0}, {1.0}), gx::InputError);
  EXPECT_THROW(cg.set_particles({gx::Vec3::Zero()}, {0.5}, {1.0, 2.0}), gx::InputError);
}

}  // namespace
