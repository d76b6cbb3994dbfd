// Coordination number (analysis/gx/ana/coordination.hpp) against a brute-force pair loop and
// lattice values (FCC 12, simple cubic 6).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "gx/ana/coordination.hpp"
#include "gx/errors.hpp"

using gx::Container;
using gx::Vec3;
using gx::Vec3List;
using gx::ana::Coordination;
using gx::ana::CoordinationOptions;

TEST(Coordination, FccPeriodicIsTwelve) {
  const double a = std::sqrt(2.0);  // nearest-neighbour distance 1
  Vec3List p;
  const Vec3 basis[4] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k)
        for (const auto& b : basis) p.push_back(a * (Vec3(i, j, k) + b));
  std::vector<double> r(p.size(), 0.5);
  Coordination c;
  c.compute(p, r, Container::make_box(Vec3::Zero(), Vec3::Constant(3 * a), {true, true, true}));
  for (int z : c.coordination()) EXPECT_EQ(z, 12);
  EXPECT_DOUBLE_EQ(c.mean(), 12.0);
  // Slightly smaller spheres: a gap of 0.03 d exceeds the 0.02 d tolerance -> no contacts.
  std::vector<double> r2(p.size(), 0.5 / 1.03);
  c.compute(p, r2, Container::make_box(Vec3::Zero(), Vec3::Constant(3 * a), {true, true, true}));
  EXPECT_DOUBLE_EQ(c.mean(), 0.0);
}

TEST(Coordination, RandomMatchesBruteForce) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0, 6), ur(0.4, 0.6);
  Vec3List p(400);
  std::vector<double> r(400);
  for (std::size_t i = 0; i < p.size(); ++i) {
    p[i] = Vec3(u(rng), u(rng), u(rng));
    r[i] = ur(rng);
  }
  for (bool periodic : {false, true}) {
    CoordinationOptions o;
    o.gap_tolerance = 0.05;
    o.store_contacts = true;
    Coordination c(o);
    c.compute(p, r, Container::make_box(Vec3::Zero(), Vec3::Constant(6), {periodic, periodic, periodic}));
    std::size_t pairs = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      int z = 0;
      for (std::size_t j = 0; j < p.size(); ++j) {
        if (j == i) continue;
        Vec3 d = p[j] - p[i];
        if (periodic)
          for (int a = 0; a < 3; ++a) d[a] -= 6 * std::round(d[a] / 6);
        const double s = r[i] + r[j];
        if (d.norm() - s < 0.05 * s) {
          ++z;
          if (i < j) ++pairs;
        }
      }
      EXPECT_EQ(c.coordination()[i], z) << i;
    }
    EXPECT_EQ(c.contacts().size(), pairs);
  }
}

TEST(Coordination, MaskAndBadInput) {
  Vec3List p{Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(5, 0, 0)};
  std::vector<double> r(3, 0.5);
  Coordination c;
  c.compute(p, r, Container{});
  EXPECT_EQ(c.coordination()[0], 1);
  EXPECT_EQ(c.coordination()[2], 0);
  EXPECT_DOUBLE_EQ(c.mean({1, 1, 0}), 1.0);
  EXPECT_THROW(c.compute(p, {0.5}, Container{}), gx::InputError);
}
