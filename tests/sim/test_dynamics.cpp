// Dynamics against analytic cases: energy conservation, sliding -> rolling at 5/7 v0, free fall,
// a resting column (static Hertz overlaps), a sphere on a vibrating plate leaving it at
// sin(phase) = 1/Gamma.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "gx/sim/contact_model.hpp"
#include "gx/sim/dem_system.hpp"
#include "sim_test_util.hpp"

using namespace gx::sim;
using gx::sim::test::params;
using gx::sim::test::table1;

namespace {
constexpr double kR = 1.15e-3;

// Total energy: kinetic + gravitational + Hertz elastic (pairs and walls), by brute force.
double total_energy(const DemSystem& sys) {
  const auto& p = sys.particles();
  const double e_eff = sys.pair_coefficients().e_eff;
  double e = sys.kinetic_energy();
  const double g = sys.params().gravity, R = sys.walls().cylinder.radius, zb = sys.walls().bottom.z(sys.time());
  for (std::size_t i = 0; i < p.size(); ++i) {
    e += p.mass[i] * g * p.z[i];
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      const double d = std::sqrt(std::pow(p.x[i] - p.x[j], 2) + std::pow(p.y[i] - p.y[j], 2) + std::pow(p.z[i] - p.z[j], 2));
      const double delta = p.radius[i] + p.radius[j] - d;
      if (delta > 0) e += hertz_elastic_energy(e_eff, p.radius[i] * p.radius[j] / (p.radius[i] + p.radius[j]), delta);
    }
    const double db = p.radius[i] - (p.z[i] - zb);
    if (db > 0) e += hertz_elastic_energy(e_eff, p.radius[i], db);
    const double dc = p.radius[i] - (R - std::hypot(p.x[i], p.y[i]));
    if (dc > 0) e += hertz_elastic_energy(e_eff, p.radius[i], dc);
  }
  return e;
}
}  // namespace

TEST(Dynamics, EnergyConservedWithoutDampingAndFriction) {
  const Material m = table1(1.0, 0.0, 63e6);  // e = 1: beta = 0; soft, so that contacts are frequent
  SystemParams sp = params(m, 0.05, 9.8);
  Walls w;
  w.cylinder.radius = 4 * kR;
  DemSystem sys(sp, w);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  int id = 0;
  for (int layer = 0; layer < 6; ++layer)
    for (int k = 0; k < 4; ++k) {
      const double a = k * kPi / 2 + layer;
      sys.particles().add(id++, 1.6 * kR * std::cos(a), 1.6 * kR * std::sin(a), kR * (1.2 + 2.3 * layer), kR, m.density);
      sys.particles().vx.back() = 0.2 * u(rng);
      sys.particles().vy.back() = 0.2 * u(rng);
      sys.particles().vz.back() = 0.2 * u(rng);
    }
  sys.initialise();
  const double e0 = total_energy(sys);
  double worst = 0;
  for (int block = 0; block < 100; ++block) {
    sys.run(1000);
    worst = std::max(worst, std::fabs(total_energy(sys) - e0) / e0);
  }
  std::printf("energy drift over 1e5 steps: max |dE|/E = %.3g (contacts now %zu)\n", worst, sys.force_stats().contacts);
  EXPECT_LT(worst, 1e-4);
  EXPECT_GT(sys.list().builds(), 1u);  // the list was rebuilt while energy stayed conserved
}

TEST(Dynamics, SlidingSphereRollsAtFiveSevenths) {
  const Material m = table1(0.6, 0.5);
  SystemParams sp = params(m, 0.1, 9.8);
  DemSystem sys(sp, gx::sim::test::far_walls());
  auto& p = sys.particles();
  const double mass = m.density * 4.0 / 3.0 * kPi * kR * kR * kR;
  // Start at the static Hertz overlap so that it does not bounce.
  const double e_eff = effective_youngs_modulus(m, m);
  const double delta0 = std::pow(mass * 9.8 / (4.0 / 3.0 * e_eff * std::sqrt(kR)), 2.0 / 3.0);
  p.add(0, -0.5, 0, kR - delta0, kR, m.density);
  const double v0 = 0.5;
  p.vx[0] = v0;
  sys.initialise();
  // Sliding lasts 2 v0 / (7 mu g) = 0.029 s; run 0.06 s.
  const long steps = static_cast<long>(0.06 / sp.dt);
  sys.run(steps);
  const double v = p.vx[0], w = p.wy[0];
  std::printf("rolling: v = %.6f (5/7 v0 = %.6f), w r = %.6f\n", v, 5.0 / 7.0 * v0, w * kR);
  EXPECT_NEAR(v, 5.0 / 7.0 * v0, 0.002 * v0);
  EXPECT_NEAR(w * kR, v, 0.002 * v0);  // rolling without slipping: v = w r (w about +y for +x motion)
}

TEST(Dynamics, FreeFallIsExact) {
  const Material m = table1();
  SystemParams sp = params(m, 0.2, 9.8);
  sp.walls_enabled = false;
  DemSystem sys(sp, gx::sim::test::far_walls());
  sys.particles().add(0, 0, 0, 0.5, kR, m.density);
  sys.particles().vz[0] = 0.3;
  sys.initialise();
  sys.run(20000);
  const double t = sys.time();
  EXPECT_NEAR(sys.particles().z[0], 0.5 + 0.3 * t - 0.5 * 9.8 * t * t, 1e-12);
  EXPECT_NEAR(sys.particles().vz[0], 0.3 - 9.8 * t, 1e-12);
}

TEST(Dynamics, RestingColumnHasStaticHertzOverlaps) {
  // k spheres stacked on the plate; contact c from the bottom carries (k - c) m g, so its overlap is
  // delta_c = ((k - c) m g / (4/3 E* sqrt(R*)))^(2/3), R* = r/2 between spheres and r at the plate.
  const Material m = table1(0.6, 0.0);
  SystemParams sp = params(m, 0.2, 9.8);
  DemSystem sys(sp, gx::sim::test::far_walls());
  const int k = 5;
  for (int c = 0; c < k; ++c) sys.particles().add(c, 0, 0, kR + 2 * kR * c, kR, m.density);
  sys.initialise();
  sys.run(400000);  // damped to rest
  auto& p = sys.particles();
  const double e_eff = effective_youngs_modulus(m, m);
  std::vector<double> z(k);
  for (std::size_t i = 0; i < p.size(); ++i) z[p.id[i]] = p.z[i];
  const double mg = p.mass[0] * 9.8;
  const double d_plate = std::pow(k * mg / (4.0 / 3.0 * e_eff * std::sqrt(kR)), 2.0 / 3.0);
  EXPECT_NEAR(kR - z[0], d_plate, 1e-3 * d_plate);
  for (int c = 1; c < k; ++c) {
    const double expected = std::pow((k - c) * mg / (4.0 / 3.0 * e_eff * std::sqrt(kR / 2)), 2.0 / 3.0);
    EXPECT_NEAR(2 * kR - (z[c] - z[c - 1]), expected, 1e-3 * expected) << c;
  }
  EXPECT_LT(sys.kinetic_energy(), 1e-15);
}

TEST(Dynamics, SphereLeavesVibratingPlateAtExpectedPhase) {
  // Plate z_b = A sin(w t): the resting sphere separates when the plate's acceleration reaches -g,
  // i.e. sin(w t) = 1/Gamma with Gamma = A w^2 / g (first period, rising part of the cycle).
  const Material m = table1(0.6, 0.0);
  SystemParams sp = params(m, 0.2, 9.8);
  Walls w = gx::sim::test::far_walls();
  w.bottom.amplitude = 0.1 * 2 * kR;
  w.bottom.frequency = 50.0;
  DemSystem sys(sp, w);
  const double mass = m.density * 4.0 / 3.0 * kPi * kR * kR * kR;
  const double e_eff = effective_youngs_modulus(m, m);
  const double delta0 = std::pow(mass * 9.8 / (4.0 / 3.0 * e_eff * std::sqrt(kR)), 2.0 / 3.0);
  // Start at the lowest point (phase -pi/2, plate velocity 0) so that the start gives no kick.
  sys.walls().bottom.active = true;
  sys.walls().bottom.t0 = 0.25 / 50.0;
  sys.particles().add(0, 0, 0, -w.bottom.amplitude + kR - delta0, kR, m.density);
  sys.initialise();
  const double gamma = w.bottom.amplitude * std::pow(w.bottom.omega(), 2) / 9.8;
  double phase_off = -1;
  while (sys.time() < 2.0 / 50.0) {
    sys.step();
    const double gap = sys.particles().z[0] - kR - sys.walls().bottom.z(sys.time());
    if (gap > 0) {
      phase_off = w.bottom.omega() * (sys.time() - sys.walls().bottom.t0);
      break;
    }
  }
  const double expected = std::asin(1.0 / gamma);
  std::printf("lift-off phase %.3f deg (expected %.3f deg, Gamma %.3f)\n", phase_off * 180 / kPi, expected * 180 / kPi, gamma);
  // The contact unloads over a finite time (elastic overlap delta0 relaxes): within 1 degree.
  EXPECT_NEAR(phase_off, expected, 1.0 * kPi / 180);
}
