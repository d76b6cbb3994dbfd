// NeighbourList against the brute-force oracle: random, lattice (exact ties), periodic and mixed
// boxes, any k. Distances are computed by the same expression in both, so ids and squared
// distances must agree exactly (including the (distance, index) tie rule).
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "gx/ana/neighbours.hpp"
#include "gx/errors.hpp"
#include "lattices.hpp"

namespace {

using gx::Container;
using gx::Vec3;
using gx::Vec3List;
using gx::ana::knn_brute_force;
using gx::ana::NeighbourList;

void expect_same_as_oracle(const Vec3List& pos, const Container& c, int k) {
  NeighbourList nl(k);
  nl.compute(pos, c);
  std::vector<int32_t> ids;
  std::vector<double> d2;
  knn_brute_force(pos, c, k, ids, d2);
  ASSERT_EQ(nl.ids().size(), ids.size());
  std::size_t bad = 0;
  for (std::size_t i = 0; i < ids.size(); ++i)
    if (nl.ids()[i] != ids[i] || nl.dist2()[i] != d2[i]) {
      if (++bad <= 5)
        ADD_FAILURE() << "particle " << i / k << " slot " << i % k << ": got " << nl.ids()[i] << " (" << nl.dist2()[i]
                      << ") oracle " << ids[i] << " (" << d2[i] << ")";
    }
  EXPECT_EQ(bad, 0u);
  // Sorted by (d2, index), self excluded.
  for (std::size_t i = 0; i < pos.size(); ++i)
    for (int t = 0; t < k; ++t) {
      EXPECT_NE(nl.neighbours(i)[t], static_cast<int32_t>(i));
      if (t > 0) {
        const double a = nl.distances2(i)[t - 1], b = nl.distances2(i)[t];
        EXPECT_TRUE(a < b || (a == b && nl.neighbours(i)[t - 1] < nl.neighbours(i)[t]));
      }
    }
}

Vec3List random_points(std::size_t n, const Vec3& lo, const Vec3& hi, uint64_t seed) {
  std::mt19937_64 rng(seed);
  Vec3List p;
  for (std::size_t i = 0; i < n; ++i) {
    Vec3 r;
    for (int a = 0; a < 3; ++a) r[a] = std::uniform_real_distribution<double>(lo[a], hi[a])(rng);
    p.push_back(r);
  }
  return p;
}

TEST(Neighbours, RandomOpenMatchesOracle) {
  const auto p = random_points(3000, Vec3(-3, -2, 0), Vec3(9, 10, 14), 1);
  expect_same_as_oracle(p, Container{}, 12);
}

TEST(Neighbours, RandomAnyK) {
  const auto p = random_points(800, Vec3::Zero(), Vec3(5, 5, 5), 2);
  for (int k : {1, 4, 13, 30}) expect_same_as_oracle(p, Container{}, k);
}

TEST(Neighbours, RandomPeriodicAndMixedBoxes) {
  const Vec3 lo(-1, 0, 2), hi(7, 5, 8);
  const auto p = random_points(2000, lo, hi, 3);
  expect_same_as_oracle(p, Container::make_box(lo, hi, {true, true, true}), 12);
  expect_same_as_oracle(p, Container::make_box(lo, hi, {true, true, false}), 12);
  expect_same_as_oracle(p, Container::make_box(lo, hi, {false, true, false}), 12);
  // Open box: identical to no container.
  expect_same_as_oracle(p, Container::make_box(lo, hi, {false, false, false}), 12);
}

TEST(Neighbours, PeriodicPositionsOutsideTheBoxAreWrapped) {
  const Vec3 lo(0, 0, 0), hi(6, 6, 6);
  auto p = random_points(600, lo, hi, 4);
  for (std::size_t i = 0; i < p.size(); i += 3) p[i][0] += 6.0 * ((i % 2) ? 1 : -2);
  expect_same_as_oracle(p, Container::make_box(lo, hi, {true, true, true}), 12);
}

TEST(Neighbours, SmallPeriodicBoxFewCells) {
  // 2-3 cells per axis: shells wrap onto themselves; every cell must be visited once.
  const Vec3 lo(0, 0, 0), hi(3, 3, 3);
  const auto p = random_points(40, lo, hi, 5);
  expect_same_as_oracle(p, Container::make_box(lo, hi, {true, true, true}), 12);
  expect_same_as_oracle(p, Container::make_box(lo, hi, {true, true, true}), 39);
}

TEST(Neighbours, StressSmallBoxesAllPeriodicities) {
  // Grids of 1-5 cells per axis, full and partial wrap-around, k up to 40 (N - 1 for the smallest).
  uint64_t seed = 100;
  for (double L : {1.5, 2.5, 3.2, 4.7, 6.0})
    for (int mask = 0; mask < 8; ++mask) {
      const std::array<bool, 3> per{(mask & 1) != 0, (mask & 2) != 0, (mask & 4) != 0};
      const Vec3 lo(0.3, -1, 2), hi = lo + Vec3(L, 1.3 * L, 0.8 * L);
      const std::size_t n = 20 + static_cast<std::size_t>(8 * L * L);
      const auto p = random_points(n, lo, hi, ++seed);
      for (int k : {1, 12, std::min(static_cast<int>(n) - 1, 40)}) expect_same_as_oracle(p, Container::make_box(lo, hi, per), k);
    }
}

TEST(Neighbours, IntegerLatticeTiesBreakByIndex) {
  // Simple cubic integer lattice: exact equal distances everywhere (6 at 1, 12 at sqrt2, ...).
  Vec3List p;
  for (int i = 0; i < 7; ++i)
    for (int j = 0; j < 6; ++j)
      for (int k = 0; k < 5; ++k) p.emplace_back(i, j, k);
  expect_same_as_oracle(p, Container{}, 12);
  expect_same_as_oracle(p, Container::make_box(Vec3(-0.5, -0.5, -0.5), Vec3(6.5, 5.5, 4.5), {true, true, true}), 12);
  // Hand check: corner particle 0 at (0,0,0): 3 at distance 1 (ids of (0,0,1),(0,1,0),(1,0,0)),
  // then 3 at sqrt2, 1 at sqrt3, 3 at 2, then 6 at sqrt5 of which the lowest indices come first.
  NeighbourList nl(12);
  nl.compute(p, Container{});
  const auto id = [](int i, int j, int k) { return (i * 6 + j) * 5 + k; };
  const int32_t* nb = nl.neighbours(0);
  EXPECT_EQ(nb[0], id(0, 0, 1));
  EXPECT_EQ(nb[1], id(0, 1, 0));
  EXPECT_EQ(nb[2], id(1, 0, 0));
  EXPECT_EQ(nb[3], id(0, 1, 1));
  EXPECT_EQ(nb[6], id(1, 1, 1));
  EXPECT_EQ(nb[7], id(0, 0, 2));
  EXPECT_EQ(nb[10], id(0, 1, 2));  // first of the sqrt5 shell by index
  EXPECT_EQ(nb[11], id(0, 2, 1));
}

TEST(Neighbours, FccPeriodicHasTwelveAtUnitDistance) {
  auto c = gx::test::fcc(4);
  NeighbourList nl(12);
  nl.compute(c.pos, c.box);
  for (std::size_t i = 0; i < c.pos.size(); ++i)
    for (int t = 0; t < 12; ++t) ASSERT_NEAR(nl.distances2(i)[t], 1.0, 1e-12);
}

TEST(Neighbours, FarParticleStillGetsK) {
  auto p = random_points(500, Vec3::Zero(), Vec3(4, 4, 4), 6);
  p.emplace_back(100, 50, -30);  // far outside: no cutoff
  expect_same_as_oracle(p, Container{}, 12);
  NeighbourList nl(12);
  nl.compute(p, Container{});
  EXPECT_GT(nl.distances2(500)[0], 1000.0);
}

TEST(Neighbours, FlatLayerAndLine) {
  Vec3List layer, line;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0, 10);
  for (int i = 0; i < 400; ++i) layer.emplace_back(u(rng), u(rng), 2.0);
  for (int i = 0; i < 100; ++i) line.emplace_back(0.0, u(rng), 0.0);
  expect_same_as_oracle(layer, Container{}, 12);
  expect_same_as_oracle(line, Container{}, 12);
}

TEST(Neighbours, CoincidentDetected) {
  auto p = random_points(50, Vec3::Zero(), Vec3(3, 3, 3), 8);
  p.push_back(p[17]);
  NeighbourList nl(12);
  nl.compute(p, Container{});
  EXPECT_EQ(nl.first_coincident(), 17);
  EXPECT_EQ(nl.neighbours(17)[0], 50);
  EXPECT_EQ(nl.coincident_rows(), (std::vector<int32_t>{17, 50}));
  // Spatial layout without distances: the same rows, as row numbers.
  NeighbourList sp(12);
  sp.compute_spatial(p, Container{}, false);
  EXPECT_TRUE(sp.dist2().empty());
  ASSERT_EQ(sp.coincident_rows().size(), 2u);
  std::vector<int32_t> in{sp.order()[sp.coincident_rows()[0]], sp.order()[sp.coincident_rows()[1]]};
  std::sort(in.begin(), in.end());
  EXPECT_EQ(in, (std::vector<int32_t>{17, 50}));
  EXPECT_EQ(sp.first_coincident(), sp.coincident_rows()[0]);
  // No coincidence: none listed.
  NeighbourList ok(12);
  ok.compute_spatial(random_points(50, Vec3::Zero(), Vec3(3, 3, 3), 8), Container{}, false);
  EXPECT_TRUE(ok.coincident_rows().empty());
  EXPECT_EQ(ok.first_coincident(), -1);
}

// compute_spatial gives the same lists as compute (and so as the oracle), laid out in its spatial
// order: row a is particle order()[a] and ids are row numbers.
void expect_spatial_same(const Vec3List& pos, const Container& c, int k, bool random_input = false) {
  NeighbourList nl(k), sp(k);
  nl.compute(pos, c);
  sp.compute_spatial(pos, c);
  ASSERT_TRUE(sp.spatial());
  ASSERT_FALSE(nl.spatial());
  const auto& order = sp.order();
  ASSERT_EQ(order.size(), pos.size());
  std::vector<int> seen(pos.size(), 0);
  for (int32_t o : order) ++seen.at(o);
  for (int v : seen) ASSERT_EQ(v, 1);  // a permutation
  std::size_t bad = 0;
  for (std::size_t a = 0; a < pos.size(); ++a)
    for (int t = 0; t < k; ++t) {
      const std::size_t i = order[a];
      if (order[sp.neighbours(a)[t]] != nl.neighbours(i)[t] || sp.distances2(a)[t] != nl.distances2(i)[t]) ++bad;
    }
  EXPECT_EQ(bad, 0u);
  if (!random_input) return;
  // Spatial order is local: consecutive rows are mostly close (Morton order of cells), unlike
  // random input order.
  double mean_step = 0;
  for (std::size_t a = 1; a < pos.size(); ++a) mean_step += (pos[order[a]] - pos[order[a - 1]]).norm();
  mean_step /= static_cast<double>(pos.size() - 1);
  double mean_input = 0;
  for (std::size_t a = 1; a < pos.size(); ++a) mean_input += (pos[a] - pos[a - 1]).norm();
  mean_input /= static_cast<double>(pos.size() - 1);
  EXPECT_LT(mean_step, 0.5 * mean_input);
}

TEST(Neighbours, SpatialLayoutMatchesInputLayout) {
  const Vec3 lo(-1, 0, 2), hi(7, 5, 8);
  const auto p = random_points(2000, lo, hi, 11);
  expect_spatial_same(p, Container{}, 12, true);
  expect_spatial_same(p, Container::make_box(lo, hi, {true, true, true}), 12, true);
  expect_spatial_same(p, Container::make_box(lo, hi, {true, false, true}), 7);
  auto q = random_points(600, Vec3::Zero(), Vec3(6, 6, 6), 12);
  for (std::size_t i = 0; i < q.size(); i += 3) q[i][1] += 6.0 * ((i % 2) ? 1 : -2);  // outside the box
  expect_spatial_same(q, Container::make_box(Vec3::Zero(), Vec3(6, 6, 6), {true, true, true}), 12);
  // Exact ties (integer lattice): the tie order by input index is kept.
  Vec3List lat;
  for (int i = 0; i < 9; ++i)
    for (int j = 0; j < 8; ++j)
      for (int k = 0; k < 7; ++k) lat.emplace_back(i, j, k);
  expect_spatial_same(lat, Container{}, 12);
  expect_spatial_same(lat, Container::make_box(Vec3(-0.5, -0.5, -0.5), Vec3(8.5, 7.5, 6.5), {true, true, true}), 18);
}

TEST(Neighbours, DenseBoxBlockPathMatchesOracle) {
  // A large periodic box (>= 7 cells per axis: blocks without minimum-image work in the interior,
  // wrapped blocks at the faces), some raw coordinates outside the box, and an open box.
  const Vec3 lo(0, 0, 0), hi(14, 13, 12);
  auto p = random_points(4000, lo, hi, 13);
  expect_same_as_oracle(p, Container::make_box(lo, hi, {true, true, true}), 12);
  for (std::size_t i = 0; i < p.size(); i += 97) p[i][2] += 12.0;
  expect_same_as_oracle(p, Container::make_box(lo, hi, {true, true, true}), 12);
  expect_same_as_oracle(p, Container::make_box(lo, hi, {false, true, false}), 12);
}

TEST(Neighbours, BadInputThrows) {
  NeighbourList nl(12);
  Vec3List few(12, Vec3::Zero());
  EXPECT_THROW(nl.compute(few, Container{}), gx::InputError);
  auto p = random_points(50, Vec3::Zero(), Vec3(3, 3, 3), 9);
  p[3][1] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(nl.compute(p, Container{}), gx::InputError);
  EXPECT_THROW(NeighbourList(0), gx::UsageError);
  auto q = random_points(50, Vec3::Zero(), Vec3(3, 3, 3), 10);
  EXPECT_THROW(nl.compute(q, Container::make_box(Vec3::Zero(), Vec3(3, 0, 3), {true, true, true})), gx::InputError);
}

}  // namespace
