// Granular temperature (eq 12): hand-computed ensembles, the n = 13 / n = 12 switch, invariance
// under a uniform velocity shift, group averages.
#include <gtest/gtest.h>

#include "gx/ana/granular_temperature.hpp"
#include "gx/ana/neighbours.hpp"
#include "gx/errors.hpp"
#include "lattices.hpp"

namespace {

using namespace gx::ana;

TEST(GranularTemperature, HandComputedIcosahedron) {
  // Icosahedron: the centre's 12 neighbours are the 12 vertices. Velocities: v_i = (i, 0, 0)
  // for particle i = 0..12 and v_z = 1 for i = 3 only.
  const auto c = gx::test::icosahedron();
  NeighbourList nl(12);
  nl.compute(c.pos, gx::Container{});
  gx::Vec3List v;
  for (int i = 0; i < 13; ++i) v.emplace_back(i, 0, i == 3 ? 1.0 : 0.0);
  GranularTemperature g13(true), g12(false);
  g13.compute(nl, v);
  g12.compute(nl, v);
  // n = 13: x values 0..12, population variance (13^2 - 1)/12 = 14; z: one 1 among 13 ->
  // 1/13 - 1/169 = 12/169. GT = (14 + 0 + 12/169) / 3.
  EXPECT_NEAR(g13.gt_axis(0)[0], 14.0, 1e-12);
  EXPECT_NEAR(g13.gt_axis(2)[0], 12.0 / 169.0, 1e-15);
  EXPECT_NEAR(g13.gt()[0], (14.0 + 12.0 / 169.0) / 3.0, 1e-12);
  // n = 12: x values 1..12: (144 - 1)/12; z: 1/12 - 1/144 = 11/144.
  EXPECT_NEAR(g12.gt()[0], (143.0 / 12.0 + 11.0 / 144.0) / 3.0, 1e-12);
}

TEST(GranularTemperature, UniformShiftAndRigidFlowGiveZero) {
  auto c = gx::test::fcc(3);
  NeighbourList nl(12);
  nl.compute(c.pos, c.box);
  gx::Vec3List v(c.pos.size(), gx::Vec3(3.0, -1.0, 1e3));
  GranularTemperature g;
  g.compute(nl, v);
  for (double x : g.gt()) EXPECT_EQ(x, 0.0);
  EXPECT_THROW(g.compute(nl, gx::Vec3List(3)), gx::InputError);
}

TEST(GranularTemperature, GroupAverages) {
  const std::vector<double> gt = {1, 2, 3, 4, 5};
  const std::vector<double> s6 = {11, 10, 10.1, 3, 11.5};
  const std::vector<int32_t> conn = {12, 9, 6, 2, 12};
  const auto g = gt_group_averages(gt, s6, conn, {1, 1, 1, 1, 0}, 7, 10.0);
  EXPECT_EQ(g.n_highly_crystallised, 1u);  // particle 0 (4 excluded)
  EXPECT_EQ(g.n_moderately_ordered, 1u);   // particle 1: S6 = 10 is not > 10
  EXPECT_EQ(g.n_liquid_like, 2u);          // particles 2 (6 < 7 connections even with S6 > 10) and 3
  EXPECT_DOUBLE_EQ(g.highly_crystallised, 1.0);
  EXPECT_DOUBLE_EQ(g.moderately_ordered, 2.0);
  EXPECT_DOUBLE_EQ(g.liquid_like, 3.5);
  EXPECT_DOUBLE_EQ(g.all, 2.5);
  const auto e = gt_group_averages({1.0}, {0.0}, {0}, {}, 7, 10.0);
  EXPECT_TRUE(std::isnan(e.highly_crystallised));
}

}  // namespace
