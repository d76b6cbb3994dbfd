// Structure classes (structure_class.hpp): reference points, noisy lattices (5 % noise per
// component, where HCP's W4 falls to about 0.05 +- 0.06), icosahedral centre and vertices,
// Fig. 6 windows. Fractions asserted with margin below the measured values (seeded noise;
// measured: FCC 94.5 % fcc, HCP 84.4 % hcp, BCC 92.2 % bcc at sigma 0.05).
#include <gtest/gtest.h>

#include <map>

#include "fixture_reader.hpp"
#include "gx/ana/neighbours.hpp"
#include "gx/ana/order_analysis.hpp"
#include "gx/ana/steinhardt.hpp"
#include "gx/ana/structure_class.hpp"
#include "lattices.hpp"

namespace {

using namespace gx::ana;

std::map<int32_t, double> class_fractions(gx::test::Config c, double sigma, uint64_t seed) {
  gx::test::add_noise(c.pos, sigma, seed);
  NeighbourList nl(12);
  nl.compute(c.pos, c.box);
  Steinhardt st({4, 6});
  st.compute(nl, c.pos, c.box);
  std::map<int32_t, double> f;
  for (std::size_t i = 0; i < c.pos.size(); ++i)
    f[classify_structure(st.Ql(6)[i], st.Wl_hat(4)[i], st.Wl_hat(6)[i])] += 1.0 / c.pos.size();
  return f;
}

TEST(StructureClass, ReferencePoints) {
  EXPECT_EQ(classify_structure(0.574524259714, -0.159317373133, -0.013160600731), kClassFCC);
  EXPECT_EQ(classify_structure(0.484761685224, 0.134097046880, -0.012441959465), kClassHCP);
  EXPECT_EQ(classify_structure(0.361913588184, -0.158623255729, -0.029553197597), kClassSurfaceHexagon);
  EXPECT_EQ(classify_structure(0.53, -0.08, 0.01), kClassBCC);
  EXPECT_EQ(classify_structure(0.53, -0.08, -0.01), kClassFCC);  // W6 < 0: not BCC; FCC's window
  EXPECT_EQ(classify_structure(0.2, 0.3, -0.01), kClassOther);
  EXPECT_EQ(classify_structure(std::nan(""), 0.1, 0.0), kClassOther);
  EXPECT_STREQ(structure_class_name(kClassHCP), "hcp");
  EXPECT_STREQ(structure_class_name(kClassRupture), "rupture");
}

TEST(StructureClass, PerfectLattices) {
  EXPECT_NEAR(class_fractions(gx::test::fcc(4), 0.0, 1)[kClassFCC], 1.0, 1e-12);
  EXPECT_NEAR(class_fractions(gx::test::hcp(6, 4, 4), 0.0, 1)[kClassHCP], 1.0, 1e-12);
  // Perfect BCC with 12 neighbours (tie-broken second shell) is still BCC.
  EXPECT_NEAR(class_fractions(gx::test::bcc(6), 0.0, 1)[kClassBCC], 1.0, 1e-12);
}

TEST(StructureClass, NoisyLattices) {
  const auto f = class_fractions(gx::test::fcc(8), 0.05, 42);
  EXPECT_GT(f.at(kClassFCC), 0.90);
  EXPECT_LT(f.count(kClassHCP) ? f.at(kClassHCP) : 0.0, 0.02);
  const auto h = class_fractions(gx::test::hcp(10, 6, 6), 0.05, 42);
  EXPECT_GT(h.at(kClassHCP), 0.78);
  EXPECT_LT(h.count(kClassFCC) ? h.at(kClassFCC) : 0.0, 0.02);
  EXPECT_LT(h.count(kClassBCC) ? h.at(kClassBCC) : 0.0, 0.05);
  const auto b = class_fractions(gx::test::bcc(10), 0.05, 42);
  EXPECT_GT(b.at(kClassBCC), 0.85);
  // 3 % noise: all but a few particles keep their class.
  EXPECT_GT(class_fractions(gx::test::hcp(10, 6, 6), 0.03, 7).at(kClassHCP), 0.97);
  EXPECT_GT(class_fractions(gx::test::fcc(8), 0.03, 7).at(kClassFCC), 0.99);
}

TEST(StructureClass, NoisyBccFixtureMostlyBcc) {
  const auto p = gx::test::read_fixture_xyz("bcc_noise01_open.xyz");
  OrderAnalysis oa;
  oa.compute(p);
  std::size_t bcc = 0, bulk = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (oa.result().region[i] != kRegionCore) continue;  // free surfaces of the open block
    ++bulk;
    bcc += oa.result().structure_class[i] == kClassBCC;
  }
  ASSERT_GT(bulk, 500u);
  EXPECT_GT(double(bcc) / bulk, 0.8);
}

TEST(StructureClass, IcosahedronIsNotCrystal) {
  const auto c = gx::test::icosahedron();
  NeighbourList nl(12);
  nl.compute(c.pos, gx::Container{});
  Steinhardt st({4, 6});
  st.compute(nl, c.pos, gx::Container{});
  // Centre: Q6 0.663, W4 0 (Q4 = 0), W6 -0.170 -> other (not FCC/HCP).
  EXPECT_EQ(classify_structure(st.Ql(6)[0], st.Wl_hat(4)[0], st.Wl_hat(6)[0]), kClassOther);
  // Even with a centre Q6 right at FCC's, the icosahedral W6 keeps it out.
  EXPECT_EQ(classify_structure(0.574, 0.0, -0.17), kClassOther);
  // Vertices: HCP's W4 exactly, but Q6 0.231 -> other (and not the Fig. 6 windows).
  for (std::size_t i = 1; i < 13; ++i) {
    EXPECT_NEAR(st.Wl_hat(4)[i], 0.134097046880, 1e-12);
    EXPECT_EQ(classify_structure(st.Ql(6)[i], st.Wl_hat(4)[i], st.Wl_hat(6)[i]), kClassOther) << i;
    EXPECT_EQ(fig6_class(st.Ql(6)[i], st.Wl_hat(4)[i]), kClassOther);
  }
}

TEST(StructureClass, Fig6Windows) {
  EXPECT_EQ(fig6_class(0.465, 0.08), kClassDistortedHCP);
  EXPECT_EQ(fig6_class(0.505, 0.3), kClassDistortedHCP);
  EXPECT_EQ(fig6_class(0.4649, 0.1), kClassOther);
  EXPECT_EQ(fig6_class(0.5051, 0.1), kClassOther);
  EXPECT_EQ(fig6_class(0.48, 0.0799), kClassOther);
  EXPECT_EQ(fig6_class(0.48, 0.02), kClassRupture);
  EXPECT_EQ(fig6_class(0.48, -0.02), kClassRupture);
  EXPECT_EQ(fig6_class(0.48, -0.0201), kClassOther);
  EXPECT_EQ(fig6_class(0.48, 0.05), kClassOther);
  EXPECT_EQ(fig6_class(0.484761685224, 0.134097046880), kClassDistortedHCP);  // perfect HCP lies inside
}

}  // namespace
