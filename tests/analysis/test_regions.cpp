// Regions (regions.hpp): cylinder CW / BW / top (lid and free surface), box faces, periodic
// axes, no container; and the facade's per-region F6.
#include <gtest/gtest.h>

#include <cmath>

#include "gx/ana/order_analysis.hpp"
#include "gx/ana/regions.hpp"
#include "gx/errors.hpp"
#include "lattices.hpp"

namespace {

using namespace gx::ana;
using gx::Vec3;

gx::Packing cylinder_packing(double R) {
  gx::Packing p;
  const auto add = [&](double x, double y, double z) {
    p.position.emplace_back(x, y, z);
    p.radius.push_back(0.5);
    p.id.push_back(static_cast<int64_t>(p.id.size()));
  };
  add(0, 0, 3);              // 0 core
  add(R - 0.5 - 0.49, 0, 3); // 1 CW (gap 0.49 < 0.5)
  add(0, R - 0.5 - 0.51, 3); // 2 core (gap 0.51)
  add(0, 0, 0.5 + 0.2);      // 3 BW
  add(R - 0.6, 0, 0.6);      // 4 CW and BW
  add(1, 1, 0.5 + 0.51);     // 5 core
  p.container = gx::Container::make_cylinder(R, 10);
  return p;
}

TEST(Regions, CylinderWallAndBottom) {
  auto p = cylinder_packing(5.0);
  p.container.cylinder.lid_z = 3.5 + 0.45;  // particle tops at 3.5: gap 0.45 -> top for z = 3 ones
  Regions r;
  r.compute(p);
  const auto& m = r.mask();
  EXPECT_EQ(m[0], kRegionTop);
  EXPECT_EQ(m[1], kRegionCW | kRegionTop);
  EXPECT_EQ(m[2], kRegionTop);
  EXPECT_EQ(m[3], kRegionBW);
  EXPECT_EQ(m[4], kRegionCW | kRegionBW);
  EXPECT_EQ(m[5], kRegionCore);
  EXPECT_EQ(r.count_cw_and_bw(), 1u);
  EXPECT_DOUBLE_EQ(r.diameter(), 1.0);
  p.container.cylinder.lid_z = 3.5 + 0.55;
  r.compute(p);
  EXPECT_EQ(r.mask()[0], kRegionCore);
}

TEST(Regions, FreeTopSurfaceOfASlab) {
  // FCC block in a cylinder without lid: the top layer is flagged, the layer below is not.
  auto c = gx::test::fcc(4);
  gx::Packing p;
  double zmax = -1e9;
  for (auto r : c.pos) {
    r += Vec3(-2.5, -2.5, 0.5);
    p.position.push_back(r);
    p.radius.push_back(0.5);
    zmax = std::max(zmax, r[2]);
  }
  p.container = gx::Container::make_cylinder(20.0);
  Regions reg;
  reg.compute(p);
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double z = p.position[i][2];
    const bool top = (reg.mask()[i] & kRegionTop) != 0;
    // FCC (001) layers are sqrt2/2 = 0.707 apart: only the top layer is within 0.5 d.
    if (z > zmax - 0.1) EXPECT_TRUE(top) << i;
    if (z < zmax - 0.6) EXPECT_FALSE(top) << i;
    EXPECT_EQ((reg.mask()[i] & kRegionBW) != 0, z < 1.0) << i;
    EXPECT_EQ(reg.mask()[i] & kRegionCW, 0);
  }
}

TEST(Regions, BoxFacesAndPeriodicAxes) {
  gx::Packing p;
  for (double x : {0.6, 5.0, 9.4})
    for (double z : {0.6, 5.0}) {
      p.position.emplace_back(x, 5.0, z);
      p.radius.push_back(0.5);
    }
  p.position.emplace_back(5.0, 5.0, 5.0 + 0.6);  // a particle above: the bed top
  p.radius.push_back(0.5);
  p.container = gx::Container::make_box(Vec3::Zero(), Vec3(10, 10, 10), {false, true, false});
  Regions r;
  r.compute(p);
  EXPECT_EQ(r.mask()[0], kRegionCW | kRegionBW);  // x = 0.6, z = 0.6
  EXPECT_EQ(r.mask()[2], kRegionBW);               // x = 5, z = 0.6
  EXPECT_EQ(r.mask()[3] & kRegionCW, 0);
  EXPECT_EQ(r.mask()[5] & kRegionCW, kRegionCW);   // x = 9.4 (hi face)
  EXPECT_EQ(r.mask()[6], kRegionTop);
  p.container.box.periodic = {true, true, true};
  r.compute(p);
  for (auto m : r.mask()) EXPECT_EQ(m, kRegionCore);
  p.container = gx::Container{};
  r.compute(p);
  for (auto m : r.mask()) EXPECT_EQ(m, kRegionCore);
}

TEST(Regions, BadInput) {
  auto p = cylinder_packing(5.0);
  p.radius[2] = 0;
  Regions r;
  EXPECT_THROW(r.compute(p), gx::InputError);
  auto q = cylinder_packing(5.0);
  q.container.cylinder.radius = 0;
  EXPECT_THROW(r.compute(q), gx::InputError);
}

TEST(Regions, FacadeRegionF6AndCut) {
  // Perfect FCC block in a cylinder: F6 per region is a mean over the region's particles.
  auto c = gx::test::fcc(5);
  gx::Packing p;
  for (auto r : c.pos) {
    p.position.push_back(r + Vec3(-3.5, -3.5, 0.5));
    p.radius.push_back(0.5);
    p.id.push_back(static_cast<int64_t>(p.id.size()));
  }
  p.container = gx::Container::make_cylinder(5.0);
  p.flags.assign(p.size(), 0);
  p.flags[0] = gx::kFlagCut;
  OrderAnalysis oa;
  oa.compute(p);
  const auto& res = oa.result();
  double sum = 0, sum_bw = 0;
  std::size_t n = 0, nbw = 0;
  for (std::size_t i = 1; i < p.size(); ++i) {
    sum += res.f6[i];
    ++n;
    if (res.region[i] & kRegionBW) {
      sum_bw += res.f6[i];
      ++nbw;
    }
  }
  EXPECT_EQ(res.n_included, p.size() - 1);
  EXPECT_NEAR(res.F6, sum / n, 1e-15);
  EXPECT_EQ(res.n_bw, nbw);
  EXPECT_NEAR(res.F6_bw, sum_bw / nbw, 1e-15);
  EXPECT_GT(res.n_core, 0u);
  EXPECT_GT(res.n_interior, 0u);
  EXPECT_LE(res.n_interior, res.n_core);
  EXPECT_DOUBLE_EQ(res.F6_interior, 1.0);  // deep inside a perfect crystal every bond connects
  gx::Packing q = p;
  oa.attach_to(q);
  for (const char* f : {"q4", "q6", "w4", "w6", "s6", "f6"}) EXPECT_EQ(q.fields.at(f).size(), p.size()) << f;
  EXPECT_EQ(q.fields.count("gt"), 0u);  // no velocities
  for (const char* f : {"class", "fig6_class", "region"}) EXPECT_EQ(q.int_fields.at(f).size(), p.size()) << f;
  for (const char* f : {"F6", "F6_cw", "F6_bw", "F6_core", "F6_top", "F6_interior"}) EXPECT_TRUE(q.observables.count(f)) << f;
}

}  // namespace
