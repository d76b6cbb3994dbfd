// Protocol, configuration, checkpoint/resume (bit-identical on one thread), determinism.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "gx/errors.hpp"
#include "gx/h5md.hpp"
#include "gx/sim/config.hpp"
#include "gx/sim/protocol.hpp"

using namespace gx::sim;
namespace fs = std::filesystem;

namespace {
Config tiny_config(int threads = 1) {
  Config c;
  c.set("particles.count=60");
  c.set("container.diameter=0.010");
  c.set("material.stiffness_scale=0.001");
  c.set("material.friction=0.5");
  c.set("vibration.periods=4");
  c.set("output.every_periods=2");
  c.set("checkpoint.every_periods=1");
  c.set("relax.max_time=0.05");
  c.set("threads=" + std::to_string(threads));
  return c;
}
fs::path scratch(const std::string& name) {
  fs::path p = fs::temp_directory_path() / ("gx_sim_test_" + std::to_string(::getpid())) / name;
  fs::create_directories(p.parent_path());
  return p;
}
void expect_same_state(DemSystem& a, DemSystem& b) {
  auto& pa = a.particles();
  auto& pb = b.particles();
  ASSERT_EQ(pa.size(), pb.size());
  auto va = pa.double_arrays(), vb = pb.double_arrays();
  for (std::size_t k = 0; k < va.size(); ++k)
    for (std::size_t i = 0; i < pa.size(); ++i) ASSERT_EQ((*va[k])[i], (*vb[k])[i]) << "array " << k << " particle " << i;
  EXPECT_EQ(pa.id, pb.id);
  EXPECT_EQ(a.walls().lid.z, b.walls().lid.z);
  EXPECT_EQ(a.time(), b.time());
  EXPECT_EQ(a.history().pair_xi, b.history().pair_xi);
}
}  // namespace

TEST(Config, PresetsAndBadKeys) {
  Config c;
  c.apply_preset("D50");
  EXPECT_DOUBLE_EQ(c.get_double("container.diameter"), 0.050);
  EXPECT_DOUBLE_EQ(c.get_double("container.height"), 0.025);
  EXPECT_THROW(c.set("no.such.key=1"), gx::UsageError);
  EXPECT_THROW(c.set("particles.count=abc"), gx::UsageError);
  EXPECT_THROW(c.apply_preset("D70"), gx::UsageError);
  const fs::path toml = scratch("bad.toml");
  std::ofstream(toml) << "[material]\nfrictio = 0.2\n";
  EXPECT_THROW(c.load_toml(toml.string()), gx::InputError);
  std::ofstream(toml) << "preset = \"D40\"\n[material]\nfriction = 0.2\n[vibration]\namplitude = 0.00046\n";
  c.load_toml(toml.string());
  EXPECT_DOUBLE_EQ(c.get_double("material.friction"), 0.2);
  EXPECT_DOUBLE_EQ(c.get_double("container.diameter"), 0.040);
}

TEST(Config, TimeStepAndOverlapGuard) {
  Config c;
  RunSettings s = derive_settings(c);  // Table 1, E = 63 GPa
  // dt <= 0.2 T_R and a whole number of steps per period.
  EXPECT_LE(s.system.dt, 0.2 * s.rayleigh_time * (1 + 1e-12));
  EXPECT_NEAR(s.system.dt * s.steps_per_period, 0.02, 1e-15);
  EXPECT_NEAR(s.rayleigh_time, kPi * 1.15e-3 * std::sqrt(2230.0 / (63e9 / 2.4)) / (0.1631 * 0.2 + 0.8766), 1e-18);
  // Stiffness scaling 1e-3: T_R x sqrt(1000), overlap x 1000^(2/5).
  Config soft;
  soft.set("material.stiffness_scale=0.001");
  RunSettings ss = derive_settings(soft);
  EXPECT_NEAR(ss.rayleigh_time / s.rayleigh_time, std::sqrt(1000.0), 1e-9);
  EXPECT_NEAR(ss.max_overlap_estimate / s.max_overlap_estimate, std::pow(1000.0, 0.4), 1e-9);
  Config bad;
  bad.set("material.stiffness_scale=1e-5");  // overlap > 1 % d: rejected
  EXPECT_THROW(derive_settings(bad), gx::UsageError);
}

TEST(Protocol, ResumeIsBitIdenticalOnOneThread) {
  const fs::path out_a = scratch("a.h5"), out_b = scratch("b.h5");
  Protocol a(tiny_config(), out_a.string(), out_a.string() + ".ckpt");
  a.insert_random();
  ASSERT_TRUE(a.run([] { return false; }, nullptr));

  int calls = 0;
  {
    Protocol b(tiny_config(), out_b.string(), out_b.string() + ".ckpt");
    b.insert_random();
    // Interrupt in the middle of the vibration (not at a period boundary).
    ASSERT_FALSE(b.run([&] { return b.state().stage == Protocol::kVibrate && ++calls == 3; }, nullptr));
  }
  Protocol c(tiny_config(), out_b.string(), out_b.string() + ".ckpt");
  c.resume();
  EXPECT_EQ(c.state().stage, Protocol::kVibrate);
  ASSERT_TRUE(c.run([] { return false; }, nullptr));
  expect_same_state(a.system(), c.system());
  const gx::Trajectory ta = gx::read_h5md(out_a.string()), tb = gx::read_h5md(out_b.string());
  ASSERT_EQ(ta.frames.size(), tb.frames.size());
  ASSERT_EQ(ta.frames.size(), 1u + 2u + 1u);  // initial, periods 2 and 4, final
  for (std::size_t f = 0; f < ta.frames.size(); ++f)
    for (std::size_t i = 0; i < ta.frames[f].size(); ++i) ASSERT_EQ(ta.frames[f].position[i], tb.frames[f].position[i]);
  EXPECT_EQ(ta.frames.front().observables.at("stage"), 0.0);
  EXPECT_EQ(ta.frames.back().observables.at("stage"), 2.0);
  EXPECT_TRUE(ta.frames.back().observables.count("F6"));
}

TEST(Protocol, SameSeedSameThreadsSameTrajectory) {
  // Insertion and 1000 steps of settling, twice, on 1 and on 2 threads: identical bits.
  for (int threads : {1, 2}) {
    Config cfg = tiny_config(threads);
    cfg.set("particles.count=200");
    cfg.set("container.diameter=0.015");
    const fs::path o = scratch("s.h5");
    Protocol a(cfg, o.string(), o.string() + ".ckpt"), b(cfg, o.string(), o.string() + ".ckpt");
    a.insert_random();
    b.insert_random();
    a.system().run(1000);
    b.system().run(1000);
    expect_same_state(a.system(), b.system());
  }
}

TEST(Protocol, InitialPackingOverlappingBeyondTheLimitIsRejected) {
  // A bed made for a slightly wider container overlaps this one's wall: at full stiffness that
  // blows it apart, so the start is refused (InputError, exit 3) like a setting over the limit.
  Config c = tiny_config();
  c.set("material.stiffness_scale=1");
  const double d = 0.0023, R = 0.005;
  auto packing = [&](double wall_overlap) {
    gx::Packing p;
    p.provenance.input_path = "bed.h5";
    int id = 0;
    for (double x : {-0.0025, 0.0}) {
      p.id.push_back(id++);
      p.position.push_back(gx::Vec3(x == 0.0 ? R - 0.5 * d + wall_overlap : x, 0.0, 0.5 * d));
      p.radius.push_back(0.5 * d);
    }
    return p;
  };
  {
    Protocol ok(c, scratch("overlap_ok.h5").string(), scratch("overlap_ok.ckpt").string());
    EXPECT_NO_THROW(ok.start_from_packing(packing(0.002 * d)));  // 0.2 % d: within the 1 % limit
  }
  Protocol bad(c, scratch("overlap_bad.h5").string(), scratch("overlap_bad.ckpt").string());
  try {
    bad.start_from_packing(packing(0.02 * d));  // 2 % d into the cylinder wall
    FAIL() << "no error";
  } catch (const gx::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("overlaps by 2"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("bed.h5"), std::string::npos) << e.what();
  }
}
