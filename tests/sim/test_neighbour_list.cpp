// Verlet list against a brute-force oracle, and the contact history carried across rebuilds and
// spatial sorts.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <set>

#include "gx/sim/dem_system.hpp"
#include "gx/sim/neighbour_list.hpp"
#include "sim_test_util.hpp"

using namespace gx::sim;

TEST(NeighbourList, MatchesBruteForce) {
  ParticleData p;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0, 0.02), ur(0.0008, 0.0013);
  for (int i = 0; i < 800; ++i) p.add(i, u(rng), u(rng), u(rng), ur(rng), 2230);
  NeighbourList list(0.0002);
  list.build(p);
  std::set<std::pair<uint32_t, uint32_t>> got, want;
  for (uint32_t i = 0; i < p.size(); ++i)
    for (uint32_t k = list.start()[i]; k < list.start()[i + 1]; ++k) {
      EXPECT_GT(list.neighbours()[k], i);
      got.insert({i, list.neighbours()[k]});
    }
  for (uint32_t i = 0; i < p.size(); ++i)
    for (uint32_t j = i + 1; j < p.size(); ++j) {
      const double d2 = std::pow(p.x[i] - p.x[j], 2) + std::pow(p.y[i] - p.y[j], 2) + std::pow(p.z[i] - p.z[j], 2);
      const double c = p.radius[i] + p.radius[j] + 0.0002;
      if (d2 < c * c) want.insert({i, j});
    }
  EXPECT_EQ(got, want);
  EXPECT_GT(want.size(), 100u);
  // The spatial order is a permutation.
  std::vector<uint32_t> order = list.spatial_order(p);
  std::sort(order.begin(), order.end());
  for (uint32_t k = 0; k < order.size(); ++k) ASSERT_EQ(order[k], k);
}

TEST(NeighbourList, HistorySurvivesRebuildsAndSorting) {
  // A frictional pile computed with a huge skin (one build) and with a tiny one (rebuilds and
  // re-sorts all the time) must follow the same trajectory up to summation order.
  auto make = [](double skin) {
    const Material m = gx::sim::test::table1(0.6, 0.5, 63e6);
    SystemParams sp = gx::sim::test::params(m, 0.1, 9.8);
    sp.skin = skin;
    Walls w;
    w.cylinder.radius = 0.006;
    auto sys = std::make_unique<DemSystem>(sp, w);
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> u(-1, 1);
    int id = 0;
    for (int layer = 0; layer < 5; ++layer)
      for (int k = 0; k < 6; ++k) {
        const double a = k * kPi / 3 + 0.5 * layer;
        sys->particles().add(id++, 0.0026 * std::cos(a) + 1e-4 * u(rng), 0.0026 * std::sin(a) + 1e-4 * u(rng),
                             0.00114 + 0.00228 * layer, 0.00115, m.density);  // slightly pressed: contacts from the start
        sys->particles().vx.back() = 0.05 * u(rng);
      }
    sys->initialise();
    return sys;
  };
  auto a = make(0.01), b = make(1e-6);
  a->run(3000);
  b->run(3000);
  EXPECT_EQ(a->list().builds(), 1u);
  EXPECT_GT(b->list().builds(), 1000u);
  std::size_t sticking = 0;
  for (double v : b->history().pair_xi) sticking += v != 0.0;
  EXPECT_GE(sticking, 6u);  // the history really is in use (>= 2 sticking contacts)
  auto pos = [](DemSystem& s, int id) {
    auto& p = s.particles();
    for (std::size_t i = 0; i < p.size(); ++i)
      if (p.id[i] == id) return std::array<double, 4>{p.x[i], p.y[i], p.z[i], p.wz[i]};
    return std::array<double, 4>{0, 0, 0, 0};
  };
  for (int id = 0; id < 30; ++id) {
    const auto pa = pos(*a, id), pb = pos(*b, id);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(pa[c], pb[c], 1e-9) << "id " << id;
    EXPECT_NEAR(pa[3], pb[3], 1e-4 * (1 + std::fabs(pa[3]))) << "id " << id;
  }
}
