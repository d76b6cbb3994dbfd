// Global packing fraction (analysis/gx/ana/packing_fraction.hpp). Oracles: hand-computed volumes.
#include <gtest/gtest.h>

#include <cmath>

#include "gx/ana/packing_fraction.hpp"
#include "gx/errors.hpp"

using gx::Container;
using gx::Vec3;
using gx::Vec3List;
using gx::ana::PackingFraction;
using gx::ana::PackingFractionOptions;

namespace {
constexpr double kPi = 3.14159265358979323846;
}

TEST(PackingFraction, CylinderWithLid) {
  Container c = Container::make_cylinder(5.0);
  c.cylinder.lid_z = 4.0;
  Vec3List p{Vec3(0, 0, 1), Vec3(2, 0, 1), Vec3(0, 0, 3), Vec3(4.4, 0, 0.5)};
  std::vector<double> r(4, 0.5);
  PackingFraction pf;
  pf.compute(p, r, c);
  EXPECT_DOUBLE_EQ(pf.result().bed_height, 4.0);
  EXPECT_FALSE(pf.result().bed_height_estimated);
  const double vs = 4 * (4.0 / 3.0) * kPi * 0.125;
  EXPECT_NEAR(pf.result().phi, vs / (kPi * 25 * 4), 1e-15);
  // Core: 2 d = 2 from wall, plate and lid -> rho <= 3, z in [2, 2]: empty height -> NaN.
  EXPECT_TRUE(std::isnan(pf.result().phi_core));
}

TEST(PackingFraction, EstimatedBedHeightAndCore) {
  // Two layers of a square lattice of unit spheres; top layer tops at z = 2 exactly, one
  // particle sticks out by 0.5 d (within the 1 d band): mean top = (2 * 99 + 2.5) / 100.
  Vec3List p;
  for (int i = -5; i < 5; ++i)
    for (int j = -5; j < 5; ++j) {
      p.push_back(Vec3(i + 0.5, j + 0.5, 0.5));
      p.push_back(Vec3(i + 0.5, j + 0.5, 1.5));
    }
  p.back().z() = 2.0;
  std::vector<double> r(p.size(), 0.5);
  PackingFractionOptions o;
  o.core_margin_diameters = 0.2;
  PackingFraction pf(o);
  pf.compute(p, r, Container::make_cylinder(8.0));
  const double H = (2.0 * 99 + 2.5) / 100;
  EXPECT_TRUE(pf.result().bed_height_estimated);
  EXPECT_NEAR(pf.result().bed_height, H, 1e-14);
  EXPECT_NEAR(pf.result().phi, 200 * (kPi / 6) / (kPi * 64 * H), 1e-14);
  // Core: rho <= 7.8, z in [0.2, H - 0.2 = 1.805]: all centres but the raised one (z = 2).
  EXPECT_EQ(pf.result().n_core, 199u);
  EXPECT_NEAR(pf.result().phi_core, 199 * (kPi / 6) / (kPi * 7.8 * 7.8 * (H - 0.4)), 1e-14);
}

TEST(PackingFraction, PeriodicFccBox) {
  const double a = 2.0;
  Vec3List p;
  const Vec3 basis[4] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k)
        for (const auto& b : basis) p.push_back(a * (Vec3(i, j, k) + b));
  std::vector<double> r(p.size(), a / (2 * std::sqrt(2.0)));
  PackingFraction pf;
  pf.compute(p, r, Container::make_box(Vec3::Zero(), Vec3::Constant(3 * a), {true, true, true}));
  EXPECT_NEAR(pf.result().phi, kPi / (3 * std::sqrt(2.0)), 1e-14);
  EXPECT_NEAR(pf.result().phi_core, pf.result().phi, 1e-14);  // periodic: no margins
}

TEST(PackingFraction, RejectsNoContainer) {
  PackingFraction pf;
  EXPECT_THROW(pf.compute({Vec3(0, 0, 0)}, {0.5}, Container{}), gx::InputError);
  EXPECT_THROW(pf.compute({Vec3(0, 0, 0)}, {0.5, 0.5}, Container::make_cylinder(1.0)), gx::InputError);
}
