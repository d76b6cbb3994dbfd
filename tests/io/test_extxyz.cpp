// Extended XYZ reader: every fixture of tests/data/orientorder (N, periodic flags, box, ids,
// velocities, radii, provenance) and generated files for every option and every bad case.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "format_test_util.hpp"
#include "gx/formats.hpp"

namespace {

using gx::test::expect_input_error;
using gx::test::ScratchDir;

const std::string kFixtures = std::string(GX_TEST_DATA_DIR) + "/orientorder/";

struct FixtureCase {
  const char* name;
  std::size_t n;  // README table
  std::array<bool, 3> periodic;
};

// Positions and velocities parsed independently (iostream) from the atom lines.
void parse_reference(const std::string& path, std::vector<std::array<double, 6>>& rows, std::string& comment) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  std::getline(in, comment);
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::istringstream is(line);
    std::string species;
    std::array<double, 6> r{};
    is >> species >> r[0] >> r[1] >> r[2] >> r[3] >> r[4] >> r[5];
    rows.push_back(r);
  }
}

// "key=\"a b c\"" -> numbers
std::vector<double> quoted_numbers(const std::string& comment, const std::string& key) {
  auto pos = comment.find(key + "=\"");
  EXPECT_NE(pos, std::string::npos) << key;
  auto start = pos + key.size() + 2;
  auto end = comment.find('"', start);
  std::istringstream is(comment.substr(start, end - start));
  std::vector<double> v;
  double x;
  while (is >> x) v.push_back(x);
  return v;
}

class FixtureXyz : public ::testing::TestWithParam<FixtureCase> {};

TEST_P(FixtureXyz, ReadsEverything) {
  const FixtureCase c = GetParam();
  const std::string path = kFixtures + c.name + ".xyz";
  gx::Trajectory t = gx::read_extxyz(path);
  ASSERT_EQ(t.frames.size(), 1u);
  const gx::Packing& p = t.frames[0];
  ASSERT_EQ(p.size(), c.n);
  std::vector<std::array<double, 6>> rows;
  std::string comment;
  parse_reference(path, rows, comment);
  ASSERT_EQ(rows.size(), c.n);
  // Box: lo = Origin, hi = Origin + diag(Lattice), periodic per pbc (also pbc F F F: a box).
  auto L = quoted_numbers(comment, "Lattice");
  auto O = quoted_numbers(comment, "Origin");
  ASSERT_EQ(L.size(), 9u);
  ASSERT_EQ(p.container.kind, gx::Container::Kind::box);
  for (int a = 0; a < 3; ++a) {
    EXPECT_EQ(p.container.box.lo[a], O[a]);
    EXPECT_EQ(p.container.box.hi[a], O[a] + L[4 * a]);
    EXPECT_EQ(p.container.box.periodic[a], c.periodic[a]) << "axis " << a;
  }
  ASSERT_TRUE(p.has_velocity());
  for (std::size_t i = 0; i < c.n; ++i) {
    EXPECT_EQ(p.id[i], static_cast<int64_t>(i));  // 0-based line index
    EXPECT_EQ(p.radius[i], 0.5);                  // diameter=1
    for (int a = 0; a < 3; ++a) {
      ASSERT_EQ(p.position[i][a], rows[i][a]) << "row " << i;  // both parsers round correctly
      ASSERT_EQ(p.velocity[i][a], rows[i][3 + a]) << "row " << i;
    }
  }
  EXPECT_EQ(p.provenance.input_path, path);
  EXPECT_EQ(p.provenance.input_sha256, gx::sha256_file(path));
  EXPECT_EQ(p.provenance.input_sha256.size(), 64u);
  // read_any dispatches on the extension.
  gx::Trajectory t2 = gx::read_any(path);
  ASSERT_EQ(t2.frames.size(), 1u);
  EXPECT_EQ(t2.frames[0].position, p.position);
}

INSTANTIATE_TEST_SUITE_P(
    Fixtures, FixtureXyz,
    ::testing::Values(FixtureCase{"fcc_perfect_periodic", 864, {true, true, true}},
                      FixtureCase{"hcp_perfect_periodic", 800, {true, true, true}},
                      FixtureCase{"fcc_noise01_open", 2048, {false, false, false}},
                      FixtureCase{"hcp_noise01_open", 2016, {false, false, false}},
                      FixtureCase{"bcc_noise01_open", 2000, {false, false, false}},
                      FixtureCase{"fcc111_slab_periodic_xy", 1440, {true, true, false}},
                      FixtureCase{"ico13_open", 13, {false, false, false}},
                      FixtureCase{"random_dense_open", 4000, {false, false, false}}),
    [](const auto& info) { return std::string(info.param.name); });

const char* kTwoFrames =
    "3\n"
    "Properties=species:S:1:id:I:1:pos:R:3:vel:R:3:radius:R:1:q6:R:1:class:I:1 time=0.5 step=10\n"
    "A 7 0 0 0 1 2 3 0.5 0.25 1\n"
    "B 3 1 0 0 0 0 0 0.6 0.5 2\n"
    "C 5 0 1 0 0 0 0 0.7 0.75 3\n"
    "3\n"
    "Properties=species:S:1:id:I:1:pos:R:3:vel:R:3:radius:R:1:q6:R:1:class:I:1 time=1.5 step=20\n"
    "A 7 0 0 1 1 2 3 0.5 0.25 1\n"
    "B 3 1 0 1 0 0 0 0.6 0.5 2\n"
    "C 5 0 1 1 0 0 0 0.7 0.75 3\n";

TEST(ExtXyz, MultiFramePropertiesNoLattice) {
  ScratchDir dir;
  auto path = dir.write("two.xyz", kTwoFrames);
  gx::Trajectory t = gx::read_extxyz(path);
  ASSERT_EQ(t.frames.size(), 2u);
  for (int f = 0; f < 2; ++f) {
    const gx::Packing& p = t.frames[f];
    EXPECT_EQ(p.container.kind, gx::Container::Kind::none);  // no Lattice, no pbc
    EXPECT_EQ(p.step, f == 0 ? 10 : 20);
    EXPECT_EQ(p.time, f == 0 ? 0.5 : 1.5);
    EXPECT_EQ(p.id, (std::vector<int64_t>{7, 3, 5}));  // the id property, not the line index
    EXPECT_EQ(p.radius, (std::vector<double>{0.5, 0.6, 0.7}));
    EXPECT_EQ(p.velocity[0], gx::Vec3(1, 2, 3));
    EXPECT_EQ(p.position[2], gx::Vec3(0, 1, f));
    EXPECT_EQ(p.fields.at("q6"), (std::vector<double>{0.25, 0.5, 0.75}));
    EXPECT_EQ(p.int_fields.at("class"), (std::vector<int32_t>{1, 2, 3}));
    // Bounding box of the data (centres +- r) in Container::box for a none container.
    EXPECT_DOUBLE_EQ(p.container.box.lo.x(), -0.7);  // particle C: x 0, r 0.7
    EXPECT_DOUBLE_EQ(p.container.box.hi.x(), 1.6);
  }
}

TEST(ExtXyz, LengthUnitScalesEverything) {
  ScratchDir dir;
  auto path = dir.write("mm.xyz",
                        "2\nLattice=\"10 0 0 0 10 0 0 0 10\" Origin=\"-5 -5 0\" pbc=\"T T F\" "
                        "Properties=species:S:1:pos:R:3:velo:R:3 diameter=2\n"
                        "P 1 2 3 4 5 6\nP -1 -2 3 0 0 0\n");
  gx::ReadOptions o;
  o.length_unit = "mm";
  gx::Packing p = gx::read_extxyz(path, o).frames[0];
  EXPECT_EQ(p.length_unit, "mm");
  EXPECT_DOUBLE_EQ(p.position[0].x(), 1e-3);
  EXPECT_DOUBLE_EQ(p.velocity[0].z(), 6e-3);
  EXPECT_DOUBLE_EQ(p.radius[0], 1e-3);
  EXPECT_DOUBLE_EQ(p.container.box.lo.x(), -5e-3);
  EXPECT_DOUBLE_EQ(p.container.box.hi.y(), 5e-3);
  EXPECT_TRUE(p.container.box.periodic[0]);
  EXPECT_FALSE(p.container.box.periodic[2]);
}

TEST(ExtXyz, RadiusSources) {
  ScratchDir dir;
  // Global radius=, a diameter property, and the default radius when the file has none.
  auto a = dir.write("a.xyz", "1\nradius=0.25\nP 0 0 0\n");
  EXPECT_EQ(gx::read_extxyz(a).frames[0].radius[0], 0.25);
  auto b = dir.write("b.xyz", "1\nProperties=species:S:1:pos:R:3:diameter:R:1\nP 0 0 0 3\n");
  EXPECT_EQ(gx::read_extxyz(b).frames[0].radius[0], 1.5);
  auto c = dir.write("c.xyz", "1\n\nP 0 0 0\n");
  gx::ReadOptions o;
  o.default_radius = 2;
  o.length_unit = "cm";
  EXPECT_DOUBLE_EQ(gx::read_extxyz(c, o).frames[0].radius[0], 0.02);
  expect_input_error([&] { gx::read_extxyz(c); }, c, "no radius");
}

TEST(ExtXyz, CylinderOption) {
  ScratchDir dir;
  auto path = dir.write("cyl.xyz", "2\ndiameter=1\nP 0 0 0.5\nP 2 0 0.5\n");
  gx::ReadOptions o;
  o.cylinder_radius = 3;
  gx::Packing p = gx::read_extxyz(path, o).frames[0];
  EXPECT_EQ(p.container.kind, gx::Container::Kind::cylinder);
  EXPECT_EQ(p.container.cylinder.radius, 3.0);
  o.cylinder_radius = 1.5;  // the particle at x = 2 lies outside
  expect_input_error([&] { gx::read_extxyz(path, o); }, path, "outside the cylinder");
}

struct BadCase {
  const char* name;
  const char* content;
  const char* problem;
};

class BadXyz : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadXyz, ThrowsInputErrorNamingFile) {
  ScratchDir dir;
  auto path = dir.write(std::string(GetParam().name) + ".xyz", GetParam().content);
  expect_input_error([&] { gx::read_extxyz(path); }, path, GetParam().problem);
  expect_input_error([&] { gx::read_any(path); }, path, GetParam().problem);
}

INSTANTIATE_TEST_SUITE_P(
    Cases, BadXyz,
    ::testing::Values(
        BadCase{"triclinic", "1\nLattice=\"10 0 0 1 10 0 0 0 10\" diameter=1\nP 0 0 0\n", "triclinic"},
        BadCase{"truncated", "3\ndiameter=1\nP 0 0 0\nP 1 0 0\n", "truncated"},
        BadCase{"truncated_comment", "3\n", "truncated"},
        BadCase{"nan", "2\ndiameter=1\nP 0 0 0\nP nan 0 0\n", "not finite"},
        BadCase{"zero_radius", "2\nProperties=species:S:1:pos:R:3:radius:R:1\nP 0 0 0 1\nP 3 0 0 0\n", "radius of particle id 1 is 0"},
        BadCase{"negative_radius", "1\nradius=-1\nP 0 0 0\n", "must be > 0"},
        BadCase{"coincident", "3\ndiameter=1\nP 0 0 0\nP 1 1 1\nP 0 0 0\n", "coincident particles id 0 and id 2"},
        BadCase{"duplicate_id", "2\nProperties=species:S:1:id:I:1:pos:R:3 diameter=1\nP 4 0 0 0\nP 4 1 0 0\n", "duplicate id 4"},
        BadCase{"not_a_count", "abc\n", "number of atoms"},
        BadCase{"bad_number", "1\ndiameter=1\nP 0 0 x1\n", "not a number"},
        BadCase{"wrong_columns", "1\ndiameter=1\nP 0 0\n", "expected 4 columns"},
        BadCase{"pbc_without_lattice", "1\npbc=\"T T T\" diameter=1\nP 0 0 0\n", "no Lattice"},
        BadCase{"bad_lattice", "1\nLattice=\"10 0 0 0 10 0 0 0\" diameter=1\nP 0 0 0\n", "9 numbers"},
        BadCase{"zero_edge", "1\nLattice=\"10 0 0 0 0 0 0 0 10\" diameter=1\nP 0 0 0\n", "not > 0"},
        BadCase{"no_pos", "1\nProperties=species:S:1:x:R:3 diameter=1\nP 0 0 0\n", "pos:R:3"},
        BadCase{"bad_properties", "1\nProperties=species:S diameter=1\nP 0 0 0\n", "triplets"},
        BadCase{"empty", "", "empty file"},
        BadCase{"zero_atoms", "0\n\n", "no atoms"},
        BadCase{"huge_count", "999999999999999\ndiameter=1\nP 0 0 0\n", "more than the file holds"}),
    [](const auto& info) { return std::string(info.param.name); });

TEST(ExtXyz, NChangingBetweenFrames) {
  ScratchDir dir;
  auto path = dir.write("n.xyz", "2\ndiameter=1\nP 0 0 0\nP 1 0 0\n1\ndiameter=1\nP 0 0 0\n");
  expect_input_error([&] { gx::read_extxyz(path); }, path, "N must not change");
}

TEST(ExtXyz, PropertiesChangingBetweenFrames) {
  ScratchDir dir;
  auto path = dir.write("p.xyz", "1\ndiameter=1\nP 0 0 0\n1\nProperties=species:S:1:pos:R:3:q6:R:1 diameter=1\nP 0 0 0 0.5\n");
  expect_input_error([&] { gx::read_extxyz(path); }, path, "frame 1 (line 4): the Properties columns differ");
}

TEST(ExtXyz, MissingFile) {
  ScratchDir dir;
  expect_input_error([&] { gx::read_extxyz(dir.file("none.xyz")); }, dir.file("none.xyz"), "cannot open");
}

}  // namespace
