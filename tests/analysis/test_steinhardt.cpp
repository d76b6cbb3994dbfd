// Steinhardt Q_l and W-hat_l: perfect-lattice reference values (metrics.md, 12 digits), BCC over
// its 14 first+second shell neighbours (independent scipy.special.sph_harm + sympy wigner_3j
// evaluation: Q4 0.036369648372665, W4 0.159317373133081, Q6 0.510688230856951,
// W6 0.013160600730647), rotation and scale invariance, and the Q_l < 1e-6 rule.
#include <gtest/gtest.h>

#include <cmath>

#include "fixture_reader.hpp"
#include "gx/ana/neighbours.hpp"
#include "gx/ana/order_index.hpp"
#include "gx/ana/steinhardt.hpp"
#include "gx/errors.hpp"
#include "lattices.hpp"

namespace {

using gx::ana::NeighbourList;
using gx::ana::OrderIndex;
using gx::ana::Steinhardt;

struct Values {
  double q4, q6, w4, w6;
};

// Every particle of a perfect lattice equals the reference; 5e-12: the metrics.md values carry 12
// decimals.
void expect_all(const gx::test::Config& c, const Values& v, int k = 12) {
  NeighbourList nl(k);
  nl.compute(c.pos, c.box);
  Steinhardt st({4, 6});
  st.compute(nl, c.pos, c.box);
  for (std::size_t i = 0; i < c.pos.size(); ++i) {
    ASSERT_NEAR(st.Ql(4)[i], v.q4, 5e-12) << i;
    ASSERT_NEAR(st.Ql(6)[i], v.q6, 5e-12) << i;
    ASSERT_NEAR(st.Wl_hat(4)[i], v.w4, 5e-12) << i;
    ASSERT_NEAR(st.Wl_hat(6)[i], v.w6, 5e-12) << i;
  }
}

TEST(Steinhardt, PerfectFcc) {
  expect_all(gx::test::fcc(4), {0.190940653956, 0.574524259714, -0.159317373133, -0.013160600731});
}

TEST(Steinhardt, PerfectHcp) {
  expect_all(gx::test::hcp(6, 4, 4), {0.097222222222, 0.484761685224, 0.134097046880, -0.012441959465});
}

TEST(Steinhardt, PerfectBcc14Neighbours) {
  expect_all(gx::test::bcc(5), {0.036369648372665, 0.510688230856951, 0.159317373133081, 0.013160600730647}, 14);
}

TEST(Steinhardt, IcosahedronCentre) {
  const auto c = gx::test::icosahedron();
  NeighbourList nl(12);
  nl.compute(c.pos, gx::Container{});
  Steinhardt st({4, 6});
  st.compute(nl, c.pos, gx::Container{});
  EXPECT_NEAR(st.Ql(6)[0], 0.663324958071, 5e-12);
  EXPECT_NEAR(st.Wl_hat(6)[0], -0.169753894958, 5e-12);
  EXPECT_LT(st.Ql(4)[0], 1e-6);
  EXPECT_EQ(st.Wl_hat(4)[0], 0.0);  // Q4 < 1e-6: W-hat4 := 0, not 0/0
  // A vertex has HCP's W-hat4 (metrics.md).
  EXPECT_NEAR(st.Wl_hat(4)[1], 0.134097046880, 5e-12);
}

TEST(Steinhardt, SurfaceHexagonFromSlabFixture) {
  // Bottom (111) layer of the slab fixture: the free-surface reference of metrics.md.
  const auto p = gx::test::read_fixture_xyz("fcc111_slab_periodic_xy.xyz");
  NeighbourList nl(12);
  nl.compute(p.position, p.container);
  Steinhardt st({4, 6});
  st.compute(nl, p.position, p.container);
  double zmin = 1e300;
  for (const auto& r : p.position) zmin = std::min(zmin, r[2]);
  int n = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (p.position[i][2] > zmin + 0.1) continue;
    ++n;
    EXPECT_NEAR(st.Ql(4)[i], 0.09375, 5e-12);
    EXPECT_NEAR(st.Ql(6)[i], 0.361913588184, 5e-12);
    EXPECT_NEAR(st.Wl_hat(4)[i], -0.158623255729, 5e-12);
    EXPECT_NEAR(st.Wl_hat(6)[i], -0.029553197597, 5e-12);
  }
  EXPECT_GT(n, 50);
}

TEST(Steinhardt, RotationAndScaleInvariance) {
  auto c = gx::test::fcc(4);
  gx::test::add_noise(c.pos, 0.04, 21);
  const gx::Container open;
  NeighbourList nl(12);
  nl.compute(c.pos, open);
  Steinhardt st({4, 6});
  st.compute(nl, c.pos, open);
  OrderIndex oi;
  oi.compute(nl, st);
  for (uint64_t seed : {1u, 2u, 3u, 4u}) {
    const Eigen::Matrix3d R = gx::test::random_rotation(seed);
    const double scale = seed == 4 ? 1e-3 : 1.0;  // metres-sized beads give the same numbers
    gx::Vec3List q;
    for (const auto& r : c.pos) q.push_back(scale * (R * (r - gx::Vec3(2, 3, 1))));
    NeighbourList nr(12);
    nr.compute(q, open);
    Steinhardt sr({4, 6});
    sr.compute(nr, q, open);
    OrderIndex orr;
    orr.compute(nr, sr);
    std::size_t checked = 0;
    for (std::size_t i = 0; i < q.size(); ++i) {
      // Skip particles whose 12th/13th neighbours are nearly tied (rotation rounding may swap them).
      std::vector<int32_t> a(nl.neighbours(i), nl.neighbours(i) + 12), b(nr.neighbours(i), nr.neighbours(i) + 12);
      std::sort(a.begin(), a.end());
      std::sort(b.begin(), b.end());
      if (a != b) continue;
      ++checked;
      ASSERT_NEAR(sr.Ql(4)[i], st.Ql(4)[i], 1e-12);
      ASSERT_NEAR(sr.Ql(6)[i], st.Ql(6)[i], 1e-12);
      ASSERT_NEAR(sr.Wl_hat(4)[i], st.Wl_hat(4)[i], 1e-12);
      ASSERT_NEAR(sr.Wl_hat(6)[i], st.Wl_hat(6)[i], 1e-12);
      bool nb_same = true;  // S6 also needs the neighbours' neighbour sets unchanged
      for (int t = 0; t < 12; ++t) {
        const int j = nl.neighbours(i)[t];
        std::vector<int32_t> x(nl.neighbours(j), nl.neighbours(j) + 12), y(nr.neighbours(j), nr.neighbours(j) + 12);
        std::sort(x.begin(), x.end());
        std::sort(y.begin(), y.end());
        nb_same &= x == y;
      }
      if (nb_same) ASSERT_NEAR(orr.s6()[i], oi.s6()[i], 1e-12);
    }
    EXPECT_GT(checked, q.size() * 9 / 10);
  }
}

TEST(Steinhardt, QlmIsTheMeanAndErrorsAreTyped) {
  // One particle with its 12 FCC neighbours: q_00 = Y_00 = 1/sqrt(4 pi) (mean, not sum).
  const auto c = gx::test::fcc(3);
  NeighbourList nl(12);
  nl.compute(c.pos, c.box);
  Steinhardt st({0, 6});
  st.compute(nl, c.pos, c.box);
  EXPECT_NEAR(st.qlm(0, 5, 0).real(), 0.28209479177387814, 1e-15);
  EXPECT_NEAR(st.Ql(0)[5], 1.0, 1e-15);
  EXPECT_THROW(st.Ql(4), gx::UsageError);
  EXPECT_THROW(Steinhardt({6, 6}), gx::UsageError);
  Steinhardt s2({4, 6}, {6});
  s2.compute(nl, c.pos, c.box);
  EXPECT_THROW(s2.qlm_re(4), gx::UsageError);
  EXPECT_TRUE(s2.has_qlm(6));
  // Coincident particles: typed error naming both indices.
  auto pos = c.pos;
  pos.push_back(pos[7]);
  NeighbourList n2(12);
  n2.compute(pos, c.box);
  try {
    s2.compute(n2, pos, c.box);
    FAIL();
  } catch (const gx::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("7"), std::string::npos);
  }
}

}  // namespace
