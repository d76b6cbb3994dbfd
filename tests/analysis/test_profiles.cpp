// Radial / axial density profiles (analysis/gx/ana/profiles.hpp). Oracles: exact lens areas,
// sphere volume conservation, exact slab volumes, hand-counted bins.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "gx/ana/profiles.hpp"
#include "gx/errors.hpp"

using gx::Container;
using gx::Vec3;
using gx::Vec3List;
using gx::ana::circle_intersection_area;
using gx::ana::DensityProfiles;
using gx::ana::ProfileOptions;

namespace {
constexpr double kPi = 3.14159265358979323846;
}

TEST(Profiles, CircleIntersectionArea) {
  EXPECT_NEAR(circle_intersection_area(2, 1, 0.5), kPi, 1e-15);   // contained
  EXPECT_NEAR(circle_intersection_area(1, 1, 3), 0.0, 1e-15);     // disjoint
  // Two unit circles at distance 1: 2 pi / 3 - sqrt(3) / 2.
  EXPECT_NEAR(circle_intersection_area(1, 1, 1), 2 * kPi / 3 - std::sqrt(3.0) / 2, 1e-14);
  // Equal circles at distance 0: full.
  EXPECT_NEAR(circle_intersection_area(1, 1, 0), kPi, 1e-15);
}

TEST(Profiles, VolumeConservationAndAxialSlabs) {
  const double R = 4.0;
  Container c = Container::make_cylinder(R);
  c.cylinder.lid_z = 6.0;
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> u(-1, 1), uz(0.5, 5.5);
  Vec3List p;
  while (p.size() < 300) {
    Vec3 x(R * u(rng), R * u(rng), uz(rng));
    if (std::hypot(x.x(), x.y()) < R - 0.5) p.push_back(x);
  }
  std::vector<double> r(p.size(), 0.5);
  ProfileOptions o;
  o.bin_width_diameters = 0.1;
  DensityProfiles prof(o);
  prof.compute(p, r, c);
  const auto& rad = prof.radial();
  double vs = 0, vs_ax = 0;
  int64_t cnt = 0;
  for (std::size_t k = 0; k < rad.count.size(); ++k) {
    const double vb = kPi * (std::pow(R - rad.lower[k], 2) - std::pow(R - rad.upper[k], 2)) * 6.0;
    vs += rad.packing_fraction[k] * vb;
    cnt += rad.count[k];
    EXPECT_NEAR(rad.number_density[k], rad.count[k] / vb, 1e-12);
  }
  const double vtot = p.size() * kPi / 6;
  EXPECT_EQ(cnt, 300);
  EXPECT_NEAR(vs / vtot, 1.0, 1e-12);  // every sphere lies inside: quadrature of pi s^2 is exact
  const auto& ax = prof.axial();
  for (std::size_t k = 0; k < ax.count.size(); ++k) vs_ax += ax.packing_fraction[k] * kPi * R * R * (ax.upper[k] - ax.lower[k]);
  EXPECT_NEAR(vs_ax / vtot, 1.0, 1e-12);
  // One sphere: the axial bin [z, z + 0.1 d] holds pi (r^2 t - t^3/3) for t = 0.1.
  DensityProfiles one(o);
  one.compute({Vec3(0, 0, 2.0)}, {0.5}, c);
  const double t = 0.1;
  const int k = 20;  // bin [2.0, 2.1)
  EXPECT_NEAR(one.axial().lower[k], 2.0, 1e-12);
  EXPECT_NEAR(one.axial().packing_fraction[k] * kPi * R * R * 0.1, kPi * (0.25 * t - t * t * t / 3), 1e-12);
}

TEST(Profiles, RadialShellOfSphereAtTheAxis) {
  // A sphere centred on the axis: its volume within rho < a is known in closed form,
  // V(a) = 4/3 pi r^3 - 4/3 pi (r^2 - a^2)^{3/2} for a < r. Bin k of width w holds V(R - k w) - V(R - (k+1) w).
  const double R = 1.0, r = 0.5;
  Container c = Container::make_cylinder(R);
  c.cylinder.lid_z = 2.0;
  ProfileOptions o;
  o.bin_width_diameters = 0.1;
  DensityProfiles prof(o);
  prof.compute({Vec3(0, 0, 1.0)}, {r}, c);
  auto V = [&](double a) {
    if (a >= r) return 4.0 / 3 * kPi * r * r * r;
    return 4.0 / 3 * kPi * r * r * r - 4.0 / 3 * kPi * std::pow(r * r - a * a, 1.5);
  };
  const auto& rad = prof.radial();
  for (std::size_t k = 0; k < rad.count.size(); ++k) {
    const double a0 = R - rad.upper[k], a1 = R - rad.lower[k];
    const double vb = kPi * (a1 * a1 - a0 * a0) * 2.0;
    // Piecewise quadrature between the kinks: 1e-6 of the sphere volume.
    EXPECT_NEAR(rad.packing_fraction[k] * vb, V(a1) - V(a0), 1e-6 * V(1)) << k;
  }
  EXPECT_EQ(rad.count.back(), 1);
}

TEST(Profiles, BadInput) {
  DensityProfiles p;
  EXPECT_THROW(p.compute({Vec3(0, 0, 1)}, {0.5}, Container{}), gx::InputError);
  ProfileOptions o;
  o.bin_width_diameters = 0;
  EXPECT_THROW(DensityProfiles{o}, gx::UsageError);
}
