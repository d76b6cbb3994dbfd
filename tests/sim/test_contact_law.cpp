// Contact law against analytic Hertz values (material.hpp formulas; Johnson, Contact Mechanics,
// ch. 11) and the LIGGGHTS restitution target.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "gx/sim/contact_model.hpp"
#include "gx/sim/dem_system.hpp"
#include "sim_test_util.hpp"

using namespace gx::sim;
using gx::sim::test::far_walls;
using gx::sim::test::params;
using gx::sim::test::table1;

namespace {
constexpr double kR = 1.15e-3;  // Table 1: d = 2.3 mm

struct Collision {
  double restitution;
  double duration;
  double max_overlap;
};

// Two equal spheres approaching head-on at relative speed v (no gravity, no walls).
Collision binary_collision(const Material& m, double v, double dt_fraction = 0.01) {
  SystemParams sp = params(m, dt_fraction);
  sp.walls_enabled = false;
  DemSystem sys(sp, far_walls());
  auto& p = sys.particles();
  p.add(0, -kR - 1e-9, 0.3, 0.5, kR, m.density);
  p.add(1, kR + 1e-9, 0.3, 0.5, kR, m.density);
  p.vx[0] = 0.5 * v;
  p.vx[1] = -0.5 * v;
  sys.initialise();
  double t_in = -1, t_out = -1, maxov = 0;
  for (long s = 0; s < 10000000; ++s) {
    sys.step();
    const double gap = std::fabs(p.x[1] - p.x[0]) - 2 * kR;
    if (gap < 0 && t_in < 0) t_in = sys.time();
    if (gap < 0) maxov = std::max(maxov, -gap);
    if (t_in >= 0 && gap >= 0) {
      t_out = sys.time();
      break;
    }
  }
  const double vrel_after = (p.id[0] == 0 ? p.vx[1] - p.vx[0] : p.vx[0] - p.vx[1]);
  return {vrel_after / v, t_out - t_in, maxov};
}
}  // namespace

TEST(ContactLaw, NormalForceFollowsDeltaThreeHalves) {
  // F_n(delta) / delta^(3/2) = 4/3 E* sqrt(R*) for v = 0 (Hertz), at any overlap.
  const Material m = table1();
  PairCoefficients c{effective_youngs_modulus(m, m), effective_shear_modulus(m, m), restitution_beta(m.restitution), 0.0};
  const double reff = kR / 2, meff = 1e-5;
  const double expected = 4.0 / 3.0 * c.e_eff * std::sqrt(reff);
  const double en[3] = {1, 0, 0}, vr[3] = {0, 0, 0}, wr[3] = {0, 0, 0};
  for (double delta : {1e-9, 1e-8, 1e-7, 1e-6, 1e-5}) {
    double xi[3] = {0, 0, 0}, f[3], tq[3];
    const double fn = hertz_contact<TangentialModel::history>(c, ContactModelSpec{}, delta, reff, damping_prefactors(c, meff), en, vr, wr, 1e-7, xi, f, tq);
    EXPECT_NEAR(fn / std::pow(delta, 1.5), expected, 1e-12 * expected) << delta;
    EXPECT_DOUBLE_EQ(f[0], fn);
  }
  // E* for identical materials: E / (2 (1 - nu^2)); G* = E / (4 (2 - nu)(1 + nu)).
  EXPECT_NEAR(c.e_eff, 63e9 / (2 * (1 - 0.04)), 1e-3);
  EXPECT_NEAR(c.g_eff, 63e9 / (4 * 1.8 * 1.2), 1e-3);
  // beta(0.6) = ln 0.6 / sqrt(ln^2 0.6 + pi^2) = -0.16048...
  EXPECT_NEAR(restitution_beta(0.6), std::log(0.6) / std::sqrt(std::log(0.6) * std::log(0.6) + kPi * kPi), 1e-15);
}

TEST(ContactLaw, BinaryHeadOnRestitution) {
  for (double v : {0.05, 0.5}) {
    const Collision c = binary_collision(table1(0.6), v);
    std::printf("binary head-on v=%g: e=%.5f\n", v, c.restitution);
    EXPECT_NEAR(c.restitution, 0.6, 0.006) << "v = " << v;  // issue: within 1 %
  }
}

TEST(ContactLaw, HertzContactDurationUndamped) {
  const Material m = table1(1.0);
  const double v = 0.2;
  const Collision c = binary_collision(m, v, 0.005);
  const double mass = m.density * 4.0 / 3.0 * kPi * kR * kR * kR;
  const double e_eff = effective_youngs_modulus(m, m);
  const double tc = hertz_contact_duration(mass / 2, kR / 2, e_eff, v);
  const double dmax = hertz_max_overlap(mass / 2, kR / 2, e_eff, v);
  std::printf("contact duration %.6g s (analytic %.6g), max overlap %.6g (analytic %.6g)\n", c.duration, tc, c.max_overlap, dmax);
  EXPECT_NEAR(c.duration, tc, 0.02 * tc);  // issue: within 2 %
  EXPECT_NEAR(c.max_overlap, dmax, 0.005 * dmax);
  EXPECT_NEAR(c.restitution, 1.0, 1e-4);  // undamped: elastic
}

TEST(ContactLaw, SphereOnPlateRestitution) {
  const Material m = table1(0.6);
  SystemParams sp = params(m, 0.01);
  Walls w = far_walls();
  DemSystem sys(sp, w);
  auto& p = sys.particles();
  p.add(0, 0, 0, kR + 1e-9, kR, m.density);
  const double v = 0.1;
  p.vz[0] = -v;
  sys.initialise();
  bool touched = false;
  for (long s = 0; s < 10000000; ++s) {
    sys.step();
    if (p.z[0] < kR) touched = true;
    if (touched && p.z[0] > kR) break;
  }
  std::printf("sphere-plate e=%.5f\n", p.vz[0] / v);
  EXPECT_NEAR(p.vz[0] / v, 0.6, 0.006);
}
