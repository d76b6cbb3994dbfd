// validate_packing / validate_trajectory: each invariant, and the hash-grid coincidence search
// against a brute-force O(N^2) oracle (open and periodic boxes).
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "format_test_util.hpp"
#include "gx/formats.hpp"

namespace {

using gx::test::expect_input_error;

gx::Packing lattice(int n_side, double spacing) {
  gx::Packing p;
  int64_t id = 0;
  for (int i = 0; i < n_side; ++i)
    for (int j = 0; j < n_side; ++j)
      for (int k = 0; k < n_side; ++k) {
        p.position.push_back(gx::Vec3(i, j, k) * spacing);
        p.radius.push_back(0.5 * spacing);
        p.id.push_back(id++);
      }
  return p;
}

TEST(Validate, GoodPackingPasses) {
  gx::Packing p = lattice(10, 1.0);  // many equal x: the search must not degrade to O(N^2) scans
  EXPECT_NO_THROW(gx::validate_packing(p, "src"));
  p.container = gx::Container::make_box(gx::Vec3(-0.5, -0.5, -0.5), gx::Vec3(9.5, 9.5, 9.5), {true, true, true});
  EXPECT_NO_THROW(gx::validate_packing(p, "src"));
}

TEST(Validate, EachInvariant) {
  const gx::Packing good = lattice(3, 1.0);
  auto expect = [&](auto mutate, const std::string& problem) {
    gx::Packing p = good;
    mutate(p);
    expect_input_error([&] { gx::validate_packing(p, "the_source.xyz"); }, "the_source.xyz", problem);
  };
  expect([](gx::Packing& p) { p.radius.pop_back(); }, "radius has 26 values for 27 particles");
  expect([](gx::Packing& p) { p.id.push_back(99); }, "id has 28 values");
  expect([](gx::Packing& p) { p.velocity.resize(3); }, "velocity has 3 values");
  expect([](gx::Packing& p) { p.flags.resize(1); }, "flags has 1 values");
  expect([](gx::Packing& p) { p.fields["q6"].resize(2); }, "field 'q6' has 2 values");
  expect([](gx::Packing& p) { p.int_fields["c"].resize(30); }, "field 'c' has 30 values");
  expect([](gx::Packing& p) { p.position[4].y() = NAN; }, "position of particle id 4 is not finite");
  expect([](gx::Packing& p) { p.position[4].z() = INFINITY; }, "not finite");
  expect([](gx::Packing& p) {
    p.velocity.assign(p.size(), gx::Vec3::Zero());
    p.velocity[2].x() = NAN;
  }, "velocity of particle id 2 is not finite");
  expect([](gx::Packing& p) { p.radius[5] = 0; }, "radius of particle id 5 is 0.0 (must be > 0)");
  expect([](gx::Packing& p) { p.radius[5] = -1; }, "must be > 0");
  expect([](gx::Packing& p) { p.radius[5] = NAN; }, "must be > 0");
  expect([](gx::Packing& p) { p.id[7] = p.id[3]; }, "duplicate id 3 (rows 3 and 7)");
  expect([](gx::Packing& p) { p.position[8] = p.position[20]; }, "coincident particles id 8 and id 20");
  expect([](gx::Packing& p) {
    p.container = gx::Container::make_box(gx::Vec3(0, 0, 0), gx::Vec3(1, 0, 1), {false, false, false});
  }, "box bounds on axis y");
  expect([](gx::Packing& p) { p.container = gx::Container::make_cylinder(0.0); }, "cylinder radius");
}

// Near coincidences around the tolerance (1e-9 of the smallest radius) agree with brute force.
TEST(Validate, CoincidenceMatchesBruteForce) {
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> u(0, 1);
  int found = 0, clean = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const bool periodic = trial % 2 == 1;
    const double L = 4.0;
    gx::Packing p;
    const int n = 40;
    for (int i = 0; i < n; ++i) {
      p.position.push_back(gx::Vec3(u(rng), u(rng), u(rng)) * L);
      p.radius.push_back(0.1);
      p.id.push_back(i);
    }
    if (periodic) p.container = gx::Container::make_box(gx::Vec3::Zero(), gx::Vec3::Constant(L), {true, true, true});
    // A copy of one particle shifted by a distance around eps = 1e-10, possibly across the boundary.
    const int src = static_cast<int>(u(rng) * n);
    double scale = std::pow(10.0, -12 + 4 * u(rng));  // 1e-12 .. 1e-8
    gx::Vec3 dir(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5);
    gx::Vec3 copy = p.position[src] + dir.normalized() * scale;
    if (periodic && trial % 4 == 1) {
      p.position[src].x() = 1e-11 * u(rng);  // near the lower face
      copy = p.position[src] + gx::Vec3(L - 2e-11 * u(rng), 0, 0);  // its image near the upper face
    }
    p.position.push_back(copy);
    p.radius.push_back(0.1);
    p.id.push_back(n);
    // Oracle.
    const double eps = 1e-9 * 0.1;
    bool expect = false;
    for (std::size_t i = 0; i < p.size(); ++i)
      for (std::size_t j = i + 1; j < p.size(); ++j) {
        gx::Vec3 d = p.position[i] - p.position[j];
        if (periodic)
          for (int a = 0; a < 3; ++a) d[a] -= L * std::round(d[a] / L);
        if (d.norm() <= eps) expect = true;
      }
    bool got = false;
    try {
      gx::validate_packing(p, "s");
    } catch (const gx::InputError& e) {
      got = std::string(e.what()).find("coincident") != std::string::npos;
    }
    EXPECT_EQ(got, expect) << "trial " << trial << " scale " << scale;
    (expect ? found : clean)++;
  }
  EXPECT_GT(found, 50);  // both outcomes exercised
  EXPECT_GT(clean, 50);
}

TEST(Validate, Trajectory) {
  gx::Trajectory t;
  expect_input_error([&] { gx::validate_trajectory(t, "traj.h5"); }, "traj.h5", "no frames");
  t.frames = {lattice(2, 1.0), lattice(2, 1.0)};
  EXPECT_NO_THROW(gx::validate_trajectory(t, "traj.h5"));
  t.frames[1].step = 5;
  t.frames[1].id[3] = 100;
  expect_input_error([&] { gx::validate_trajectory(t, "traj.h5"); }, "traj.h5",
                     "frame 1 (step 5): ids differ from frame 0 (row 3: id 100");
  t.frames[1] = lattice(3, 1.0);
  expect_input_error([&] { gx::validate_trajectory(t, "traj.h5"); }, "traj.h5", "N must not change");
  t.frames[1] = lattice(2, 1.0);
  t.frames[1].radius[0] = 0;
  expect_input_error([&] { gx::validate_trajectory(t, "traj.h5"); }, "traj.h5", "frame 1 (step 0): radius");
}

}  // namespace
