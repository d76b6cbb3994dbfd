// CSV of centres: the Finney packing, units, optional columns, bad cases, the writer round trip.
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

const std::string kFinney = std::string(GX_TEST_DATA_DIR) + "/finney_pack/finney_pack_4021.csv";

TEST(CentresCsv, FinneyPackingInMillimetres) {
  gx::ReadOptions o;
  o.length_unit = "mm";
  gx::Trajectory t = gx::read_centres_csv(kFinney, o);
  ASSERT_EQ(t.frames.size(), 1u);
  const gx::Packing& p = t.frames[0];
  ASSERT_EQ(p.size(), 4021u);  // SOURCE.md
  // Independent parse of the first and last rows.
  std::ifstream in(kFinney);
  std::string line, last, first;
  std::getline(in, line);
  std::getline(in, first);
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  auto row = [](const std::string& s) {
    std::vector<double> v;
    std::stringstream ss(s);
    std::string cell;
    while (std::getline(ss, cell, ',')) v.push_back(std::stod(cell));
    return v;
  };
  auto f = row(first), l = row(last);
  EXPECT_EQ(p.id.front(), static_cast<int64_t>(f[0]));
  EXPECT_EQ(p.id.back(), static_cast<int64_t>(l[0]));
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(p.position.front()[a], f[1 + a] * 1e-3, 1e-15 * std::abs(f[1 + a] * 1e-3));
    EXPECT_NEAR(p.position.back()[a], l[1 + a] * 1e-3, 1e-15 * std::abs(l[1 + a] * 1e-3));
  }
  for (double r : p.radius) EXPECT_DOUBLE_EQ(r, 1e-3);  // r = 1 (mm)
  EXPECT_EQ(p.length_unit, "mm");
  EXPECT_EQ(p.container.kind, gx::Container::Kind::none);
  EXPECT_LT(p.container.box.lo.x(), -0.015);  // bounding box, domain about [-18, 18] mm
  EXPECT_GT(p.container.box.hi.x(), 0.015);
  EXPECT_EQ(p.provenance.input_sha256, gx::sha256_file(kFinney));
  EXPECT_EQ(gx::read_any(kFinney, o).frames[0].position, p.position);
}

TEST(CentresCsv, OptionalColumnsAndFields) {
  ScratchDir dir;
  auto path = dir.write("c.csv",
                        "# comment before the header\n"
                        "X, Y, Z, Diameter, vx, vy, vz, q6, class\n"
                        "0, 0, 0, 1, 1, 2, 3, 0.5, 1\n"
                        "2, 0, 0, 1, 0, 0, 0, 0.25, 2\n\n");
  gx::Packing p = gx::read_centres_csv(path).frames[0];
  EXPECT_EQ(p.id, (std::vector<int64_t>{0, 1}));  // no id column: 0-based row index
  EXPECT_EQ(p.radius, (std::vector<double>{0.5, 0.5}));
  EXPECT_EQ(p.velocity[0], gx::Vec3(1, 2, 3));
  EXPECT_EQ(p.fields.at("q6"), (std::vector<double>{0.5, 0.25}));
  EXPECT_EQ(p.int_fields.at("class"), (std::vector<int32_t>{1, 2}));
  // No radius column: the default radius, in the length unit.
  auto nr = dir.write("nr.csv", "id,x,y,z\n5,0,0,0\n6,1,1,1\n");
  expect_input_error([&] { gx::read_centres_csv(nr); }, nr, "missing column r");
  gx::ReadOptions o;
  o.default_radius = 2;
  o.length_unit = "um";
  gx::Packing q = gx::read_centres_csv(nr, o).frames[0];
  EXPECT_DOUBLE_EQ(q.radius[0], 2e-6);
  EXPECT_DOUBLE_EQ(q.position[1].z(), 1e-6);
  EXPECT_EQ(q.id, (std::vector<int64_t>{5, 6}));
}

struct BadCsv {
  const char* name;
  const char* content;
  const char* problem;
};
class BadCsvs : public ::testing::TestWithParam<BadCsv> {};

TEST_P(BadCsvs, ThrowsInputErrorNamingFile) {
  ScratchDir dir;
  auto path = dir.write(std::string(GetParam().name) + ".csv", GetParam().content);
  expect_input_error([&] { gx::read_centres_csv(path); }, path, GetParam().problem);
}

INSTANTIATE_TEST_SUITE_P(
    Cases, BadCsvs,
    ::testing::Values(BadCsv{"no_header", "1,2,3,4\n", "no header"},
                      BadCsv{"missing_z", "x,y,r\n1,2,3\n", "missing column z"},
                      BadCsv{"short_row", "x,y,z,r\n1,2,3\n", "expected 4 values"},
                      BadCsv{"bad_number", "x,y,z,r\n1,2,a,1\n", "column z is not a number"},
                      BadCsv{"nan", "x,y,z,r\n1,2,nan,1\n", "not finite"},
                      BadCsv{"zero_radius", "id,x,y,z,r\n1,0,0,0,1\n2,3,0,0,0\n", "radius of particle id 2"},
                      BadCsv{"coincident", "id,x,y,z,r\n1,0,0,0,1\n2,3,0,0,1\n9,0,0,0,1\n", "coincident particles id 1 and id 9"},
                      BadCsv{"duplicate_id", "id,x,y,z,r\n1,0,0,0,1\n1,3,0,0,1\n", "duplicate id 1"},
                      BadCsv{"no_rows", "x,y,z,r\n", "no particles"},
                      BadCsv{"empty", "", "empty file"},
                      BadCsv{"duplicate_column", "x,y,z,r,x\n1,2,3,1,1\n", "appears twice"}),
    [](const auto& info) { return std::string(info.param.name); });

TEST(CentresCsv, WriteReadRoundTripWithUnit) {
  ScratchDir dir;
  gx::Packing p;
  for (int i = 0; i < 4; ++i) {
    p.position.push_back(gx::Vec3(1e-3 * std::sqrt(i + 2.0), -2e-3 / (i + 1), 5e-3 * i));
    p.radius.push_back(1e-3 * (1 + 0.1 * i));
    p.id.push_back(10 + i);
  }
  p.fields["s6"] = {0.1, 0.2, 0.3, 2.0};
  p.int_fields["region"] = {0, 1, 2, 0};
  p.flags = {0, 1, 2, 3};
  // Metres: exact.
  auto m = dir.file("m.csv");
  gx::write_centres_csv(m, p);
  gx::Packing a = gx::read_centres_csv(m).frames[0];
  EXPECT_EQ(a.position, p.position);
  EXPECT_EQ(a.radius, p.radius);
  EXPECT_EQ(a.id, p.id);
  EXPECT_EQ(a.flags, p.flags);
  EXPECT_EQ(a.fields, p.fields);
  EXPECT_EQ(a.int_fields, p.int_fields);
  // Millimetres: written / 1e-3, read * 1e-3: within 1e-15 relative (two roundings).
  auto mm = dir.file("mm.csv");
  gx::write_centres_csv(mm, p, 1e-3);
  gx::ReadOptions o;
  o.length_unit = "mm";
  gx::Packing b = gx::read_centres_csv(mm, o).frames[0];
  for (int i = 0; i < 4; ++i) {
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(b.position[i][k], p.position[i][k], 1e-15 * std::abs(p.position[i][k]));
    EXPECT_NEAR(b.radius[i], p.radius[i], 1e-15 * p.radius[i]);
  }
  EXPECT_EQ(dir.entries(), 2u);
}

}  // namespace
