// Every reference fixture of tests/data/orientorder reproduced per particle.
// Tolerance 1e-12 absolute: the fixtures' README states the independent implementation and LAMMPS
// agree to about 1e-15 (S6 to 2e-14), and the CSVs carry 17 significant digits.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "fixture_reader.hpp"
#include "gx/ana/granular_temperature.hpp"
#include "gx/ana/neighbours.hpp"
#include "gx/ana/order_analysis.hpp"
#include "gx/ana/order_index.hpp"
#include "gx/ana/steinhardt.hpp"
#include "gx/errors.hpp"

namespace {

using gx::test::read_csv;
using gx::test::read_fixture_xyz;

const char* const kFixtures[] = {"fcc_perfect_periodic", "hcp_perfect_periodic", "fcc_noise01_open",
                                 "hcp_noise01_open",     "bcc_noise01_open",     "fcc111_slab_periodic_xy",
                                 "ico13_open",           "random_dense_open"};

constexpr double kTol = 1e-12;

class OrderFixture : public ::testing::TestWithParam<const char*> {};

TEST_P(OrderFixture, PerParticleValuesMatchReference) {
  const std::string name = GetParam();
  const gx::Packing p = read_fixture_xyz(name + ".xyz");
  const auto ref = read_csv(name + ".ref.csv");
  ASSERT_EQ(ref.rows.size(), p.size());

  gx::ana::NeighbourList nl(12);
  nl.compute(p.position, p.container);
  gx::ana::Steinhardt st({4, 6}, {6});
  st.compute(nl, p.position, p.container);
  gx::ana::OrderIndex oi(0.7);
  oi.compute(nl, st);
  gx::ana::GranularTemperature gt13(true), gt12(false);
  gt13.compute(nl, p.velocity);
  gt12.compute(nl, p.velocity);

  std::size_t checked_nb = 0, bad = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    ASSERT_EQ(std::stoul(ref.rows[i][ref.col("id")]), i);
    const double q4 = ref.num(i, "Q4"), q6 = ref.num(i, "Q6"), w4 = ref.num(i, "W4hat"), w6 = ref.num(i, "W6hat");
    const double s6 = ref.num(i, "S6"), f6 = ref.num(i, "f6");
    bool ok = true;
    ok &= std::abs(st.Ql(4)[i] - q4) <= kTol;
    ok &= std::abs(st.Ql(6)[i] - q6) <= kTol;
    ok &= std::abs(st.Wl_hat(4)[i] - w4) <= kTol;
    ok &= std::abs(st.Wl_hat(6)[i] - w6) <= kTol;
    ok &= std::abs(oi.s6()[i] - s6) <= kTol;
    ok &= oi.f6()[i] == f6;  // k/12 fractions: identical as doubles
    ok &= std::abs(gt12.gt()[i] - ref.num(i, "GT_nb12")) <= kTol;
    ok &= std::abs(gt13.gt()[i] - ref.num(i, "GT_self_nb13")) <= kTol;
    ok &= std::abs(std::sqrt(nl.distances2(i)[11]) - ref.num(i, "d12")) <= kTol;
    if (ref.num(i, "gap12") >= 1e-9) {
      // Reference ids are sorted by distance; equal distances (perfect lattices) may be listed in
      // any order, so compare the sets.
      auto want = gx::test::parse_ids(ref.rows[i][ref.col("nb12")]);
      std::vector<int> got(nl.neighbours(i), nl.neighbours(i) + 12);
      std::sort(want.begin(), want.end());
      std::sort(got.begin(), got.end());
      ok &= want == got;
      ++checked_nb;
    }
    if (!ok && ++bad <= 5) {
      ADD_FAILURE() << name << " particle " << i << ": Q4 " << st.Ql(4)[i] - q4 << " Q6 " << st.Ql(6)[i] - q6
                    << " W4 " << st.Wl_hat(4)[i] - w4 << " W6 " << st.Wl_hat(6)[i] - w6 << " S6 "
                    << oi.s6()[i] - s6 << " f6 " << oi.f6()[i] << " vs " << f6 << " GT12 "
                    << gt12.gt()[i] - ref.num(i, "GT_nb12") << " GT13 " << gt13.gt()[i] - ref.num(i, "GT_self_nb13");
    }
  }
  EXPECT_EQ(bad, 0u) << name;
  EXPECT_GT(checked_nb, p.size() / 2) << name << ": too few tie-free rows to check neighbours";

  // Per-fixture summary: F6 and means (summary.csv prints 12 significant digits).
  const auto sum = read_csv("summary.csv");
  bool found = false;
  for (std::size_t r = 0; r < sum.rows.size(); ++r) {
    if (sum.rows[r][sum.col("fixture")] != name) continue;
    found = true;
    EXPECT_NEAR(oi.F6(), sum.num(r, "F6"), 1e-12) << name;
    double mq6 = 0, ms6 = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      mq6 += st.Ql(6)[i];
      ms6 += oi.s6()[i];
    }
    EXPECT_NEAR(mq6 / p.size(), sum.num(r, "mean_Q6"), 1e-11) << name;
    EXPECT_NEAR(ms6 / p.size(), sum.num(r, "mean_S6"), 1e-10) << name;
  }
  EXPECT_TRUE(found) << name << " missing from summary.csv";

  // The facade gives the same numbers.
  gx::ana::OrderAnalysis oa;
  oa.compute(p);
  const auto& res = oa.result();
  for (std::size_t i = 0; i < p.size(); ++i) {
    ASSERT_EQ(res.q6[i], st.Ql(6)[i]);
    ASSERT_EQ(res.w4[i], st.Wl_hat(4)[i]);
    ASSERT_EQ(res.s6[i], oi.s6()[i]);
    ASSERT_EQ(res.gt[i], gt13.gt()[i]);
  }
  EXPECT_NEAR(res.F6, oi.F6(), 1e-15);
  EXPECT_TRUE(res.neighbours.empty());  // not stored unless asked for

  // store_neighbours: the facade's neighbour ids (input numbering) are the NeighbourList's.
  gx::ana::OrderOptions with_ids;
  with_ids.store_neighbours = true;
  gx::ana::OrderAnalysis ob(with_ids);
  ob.compute(p);
  ASSERT_EQ(ob.result().neighbours.size(), 12 * p.size());
  for (std::size_t i = 0; i < p.size(); ++i)
    for (int t = 0; t < 12; ++t) ASSERT_EQ(ob.result().neighbours[12 * i + t], nl.neighbours(i)[t]) << name << " " << i;
  EXPECT_EQ(ob.result().q6, res.q6);
}

INSTANTIATE_TEST_SUITE_P(AllFixtures, OrderFixture, ::testing::ValuesIn(kFixtures));

void check_q6m(const std::string& name) {
  const gx::Packing p = read_fixture_xyz(name + ".xyz");
  const auto ref = read_csv(name + ".q6m.csv");
  ASSERT_EQ(ref.rows.size(), p.size());
  gx::ana::NeighbourList nl(12);
  nl.compute(p.position, p.container);
  gx::ana::Steinhardt st({6});
  st.compute(nl, p.position, p.container);
  double worst = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (int m = -6; m <= 6; ++m) {
      const auto q = st.qlm(6, i, m);
      const double re = ref.num(i, "re_q6_" + std::to_string(m)), im = ref.num(i, "im_q6_" + std::to_string(m));
      worst = std::max({worst, std::abs(q.real() - re), std::abs(q.imag() - im)});
    }
  EXPECT_LE(worst, kTol) << name;
}

TEST(OrderFixtureQ6m, FccPerfectPeriodic) { check_q6m("fcc_perfect_periodic"); }
TEST(OrderFixtureQ6m, Icosahedron) { check_q6m("ico13_open"); }

TEST(OrderFixtureErrors, CoincidentParticlesNameTheIds) {
  gx::Packing p = read_fixture_xyz("ico13_open.xyz");
  for (std::size_t i = 0; i < p.size(); ++i) p.id[i] = 100 + static_cast<int64_t>(i);
  p.position.push_back(p.position[3]);
  p.velocity.push_back(p.velocity[3]);
  p.radius.push_back(0.5);
  p.id.push_back(777);
  gx::ana::OrderAnalysis oa;
  try {
    oa.compute(p);
    FAIL() << "coincident particles accepted";
  } catch (const gx::InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("103"), std::string::npos) << msg;
    EXPECT_NE(msg.find("777"), std::string::npos) << msg;
  }
}

}  // namespace
