// LAMMPS / LIGGGHTS text dumps: position variants (x, xu, xs), radius/diameter, ids sorted,
// periodic flags, multi-frame files, file patterns, extra columns, every bad case; the writer
// round trip.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "format_test_util.hpp"
#include "gx/formats.hpp"

namespace {

using gx::test::expect_input_error;
using gx::test::read_text;
using gx::test::ScratchDir;

std::string frame(long step, const std::string& bounds_flags, const std::string& columns,
                  const std::vector<std::string>& rows, const std::string& box = "0 10\n-5 5\n0 20\n") {
  std::string s = "ITEM: TIMESTEP\n" + std::to_string(step) + "\nITEM: NUMBER OF ATOMS\n" +
                  std::to_string(rows.size()) + "\nITEM: BOX BOUNDS " + bounds_flags + "\n" + box +
                  "ITEM: ATOMS " + columns + "\n";
  for (const auto& r : rows) s += r + "\n";
  return s;
}

TEST(LammpsDump, PlainPositionsSortedByIdPeriodicFlags) {
  ScratchDir dir;
  auto path = dir.write("a.dump", frame(100, "pp pp fm", "id type x y z radius",
                                        {"3 1 3 0 1 0.5", "1 2 1 0 1 0.25", "2 1 2 0 1 0.5"}));
  gx::Trajectory t = gx::read_lammps_dump(path);
  ASSERT_EQ(t.frames.size(), 1u);
  const gx::Packing& p = t.frames[0];
  EXPECT_EQ(p.step, 100);
  EXPECT_EQ(p.id, (std::vector<int64_t>{1, 2, 3}));
  EXPECT_EQ(p.position[0], gx::Vec3(1, 0, 1));
  EXPECT_EQ(p.position[2], gx::Vec3(3, 0, 1));
  EXPECT_EQ(p.radius, (std::vector<double>{0.25, 0.5, 0.5}));
  EXPECT_FALSE(p.has_velocity());
  ASSERT_EQ(p.container.kind, gx::Container::Kind::box);
  EXPECT_EQ(p.container.box.lo, gx::Vec3(0, -5, 0));
  EXPECT_EQ(p.container.box.hi, gx::Vec3(10, 5, 20));
  EXPECT_TRUE(p.container.box.periodic[0]);
  EXPECT_TRUE(p.container.box.periodic[1]);
  EXPECT_FALSE(p.container.box.periodic[2]);
  EXPECT_EQ(p.int_fields.at("type"), (std::vector<int32_t>{2, 1, 1}));  // permuted with the rows
  EXPECT_EQ(p.provenance.input_sha256, gx::sha256_file(path));
}

TEST(LammpsDump, ScaledAndUnwrappedPositions) {
  ScratchDir dir;
  // xs ys zs: x = lo + s (hi - lo) with the bounds 0 10, -5 5, 0 20.
  auto xs = dir.write("xs.dump", frame(0, "ff ff ff", "id xs ys zs diameter", {"1 0.5 0.5 0.25 1", "2 0.1 0 1 2"}));
  gx::Packing p = gx::read_lammps_dump(xs).frames[0];
  EXPECT_DOUBLE_EQ(p.position[0].x(), 5.0);
  EXPECT_DOUBLE_EQ(p.position[0].y(), 0.0);
  EXPECT_DOUBLE_EQ(p.position[0].z(), 5.0);
  EXPECT_DOUBLE_EQ(p.position[1].x(), 1.0);
  EXPECT_DOUBLE_EQ(p.position[1].y(), -5.0);
  EXPECT_DOUBLE_EQ(p.position[1].z(), 20.0);
  EXPECT_EQ(p.radius, (std::vector<double>{0.5, 1.0}));  // diameter / 2
  // xu yu zu alone are used; with x y z present x wins (x > xu > xs), the others are not fields.
  auto xu = dir.write("xu.dump", frame(0, "pp pp pp", "id xu yu zu radius", {"1 12 0 0 0.5", "2 1 1 1 0.5"}));
  EXPECT_EQ(gx::read_lammps_dump(xu).frames[0].position[0], gx::Vec3(12, 0, 0));
  auto both = dir.write("both.dump", frame(0, "pp pp pp", "id xs ys zs xu yu zu x y z radius",
                                           {"1 0.9 0.9 0.9 12 0 0 2 0 0 0.5", "2 0.1 0.1 0.1 1 1 1 1 1 1 0.5"}));
  gx::Packing q = gx::read_lammps_dump(both).frames[0];
  EXPECT_EQ(q.position[0], gx::Vec3(2, 0, 0));
  EXPECT_TRUE(q.fields.empty());
  auto xu_xs = dir.write("xuxs.dump", frame(0, "pp pp pp", "id xs ys zs xu yu zu radius",
                                            {"1 0.9 0.9 0.9 12 0 0 0.5", "2 0.1 0.1 0.1 1 1 1 0.5"}));
  EXPECT_EQ(gx::read_lammps_dump(xu_xs).frames[0].position[0], gx::Vec3(12, 0, 0));
}

TEST(LammpsDump, LiggghtsMultiFrameWithVelocitiesAndFields) {
  ScratchDir dir;
  // LIGGGHTS "dump custom ... id type x y z vx vy vz radius" plus a compute column, 3 frames.
  std::string s;
  for (int f = 0; f < 3; ++f)
    s += frame(1000 * f, "ff ff ff", "id type x y z vx vy vz radius c_q6",
               {"2 1 0.001 0.002 " + std::to_string(0.003 + 0.001 * f) + " 0.1 0.2 0.3 0.0005 0.5",
                "1 1 0.004 0.005 0.006 -0.1 -0.2 -0.3 0.0005 0.25"},
               "-0.01 0.01\n-0.01 0.01\n0 0.05\n");
  auto path = dir.write("dump.liggghts", s);
  gx::Trajectory t = gx::read_any(path);  // .liggghts -> dump
  ASSERT_EQ(t.frames.size(), 3u);
  for (int f = 0; f < 3; ++f) {
    const gx::Packing& p = t.frames[f];
    EXPECT_EQ(p.step, 1000 * f);
    EXPECT_EQ(p.id, (std::vector<int64_t>{1, 2}));
    EXPECT_EQ(p.velocity[1], gx::Vec3(0.1, 0.2, 0.3));
    EXPECT_DOUBLE_EQ(p.position[1].z(), 0.003 + 0.001 * f);
    EXPECT_EQ(p.radius[0], 0.0005);
    EXPECT_EQ(p.fields.at("c_q6"), (std::vector<double>{0.25, 0.5}));
    EXPECT_FALSE(p.container.periodic());
  }
}

TEST(LammpsDump, NoIdGivesOneToN_TimeItem_DefaultRadius_Units) {
  ScratchDir dir;
  std::string s = "ITEM: TIME\n0.25\n" + frame(7, "pp pp pp", "x y z", {"1 2 3", "4 5 6"});
  auto path = dir.write("noid.dump", s);
  expect_input_error([&] { gx::read_lammps_dump(path); }, path, "missing column radius");
  gx::ReadOptions o;
  o.default_radius = 0.5;
  o.length_unit = "mm";
  gx::Packing p = gx::read_lammps_dump(path, o).frames[0];
  EXPECT_EQ(p.id, (std::vector<int64_t>{1, 2}));
  EXPECT_EQ(p.time, 0.25);
  EXPECT_DOUBLE_EQ(p.radius[1], 0.5e-3);
  EXPECT_DOUBLE_EQ(p.position[1].y(), 5e-3);
  EXPECT_DOUBLE_EQ(p.container.box.hi.z(), 20e-3);
}

class DumpPattern : public ::testing::TestWithParam<std::string> {};

TEST_P(DumpPattern, OneFilePerStepOrderedByStep) {
  ScratchDir dir;
  for (long step : {0L, 100L, 20L})
    dir.write("dump." + std::to_string(step),
              frame(step, "pp pp pp", "id x y z radius", {"1 " + std::to_string(step / 100.0) + " 0 0 0.5", "2 3 3 3 0.5"}));
  dir.write("other.txt", "not a dump\n");
  gx::Trajectory t = gx::read_lammps_dump(dir.file(GetParam()));
  ASSERT_EQ(t.frames.size(), 3u);
  EXPECT_EQ(t.frames[0].step, 0);
  EXPECT_EQ(t.frames[1].step, 20);
  EXPECT_EQ(t.frames[2].step, 100);
  EXPECT_DOUBLE_EQ(t.frames[1].position[0].x(), 0.2);
  EXPECT_EQ(t.frames[2].provenance.input_path, dir.file("dump.100"));
  // read_any recognises the pattern too.
  EXPECT_EQ(gx::read_any(dir.file(GetParam())).frames.size(), 3u);
}

INSTANTIATE_TEST_SUITE_P(Patterns, DumpPattern, ::testing::Values("dump.%d", "dump.*", "dump.%05d"));

TEST(LammpsDump, PatternErrors) {
  ScratchDir dir;
  expect_input_error([&] { gx::read_lammps_dump(dir.file("dump.*")); }, dir.file("dump.*"), "no file matches");
  dir.write("dump.1", frame(5, "pp pp pp", "id x y z radius", {"1 0 0 0 0.5"}));
  dir.write("dump.2", frame(5, "pp pp pp", "id x y z radius", {"1 0 0 0 0.5"}));
  expect_input_error([&] { gx::read_lammps_dump(dir.file("dump.*")); }, dir.file("dump.2"), "step 5 is also in");
  // N changing between files names the file at fault.
  ScratchDir dir2;
  dir2.write("d.1", frame(1, "pp pp pp", "id x y z radius", {"1 0 0 0 0.5", "2 1 1 1 0.5"}));
  dir2.write("d.2", frame(2, "pp pp pp", "id x y z radius", {"1 0 0 0 0.5"}));
  expect_input_error([&] { gx::read_lammps_dump(dir2.file("d.%d")); }, dir2.file("d.2"), "N changed");
}

struct BadDump {
  const char* name;
  std::string content;
  const char* problem;
};

class BadDumps : public ::testing::TestWithParam<BadDump> {};

TEST_P(BadDumps, ThrowsInputErrorNamingFile) {
  ScratchDir dir;
  auto path = dir.write(std::string(GetParam().name) + ".dump", GetParam().content);
  expect_input_error([&] { gx::read_lammps_dump(path); }, path, GetParam().problem);
}

const std::string kGood = frame(0, "pp pp pp", "id x y z radius", {"1 0 0 0 0.5", "2 1 1 1 0.5"});

INSTANTIATE_TEST_SUITE_P(
    Cases, BadDumps,
    ::testing::Values(
        BadDump{"no_radius", frame(0, "pp pp pp", "id x y z", {"1 0 0 0"}), "missing column radius"},
        BadDump{"no_position", frame(0, "pp pp pp", "id x y radius", {"1 0 0 0.5"}), "missing position columns"},
        BadDump{"n_changes", kGood + frame(1, "pp pp pp", "id x y z radius", {"1 0 0 0 0.5"}), "N changed"},
        BadDump{"ids_change", kGood + frame(1, "pp pp pp", "id x y z radius", {"1 0 0 0 0.5", "3 1 1 1 0.5"}),
                "ids changed"},
        BadDump{"truncated_atoms", kGood.substr(0, kGood.size() - 12), "truncated"},
        BadDump{"truncated_header", kGood + "ITEM: TIMESTEP\n5\n", "truncated"},
        BadDump{"truncated_box", "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS pp pp pp\n0 1\n", "truncated"},
        BadDump{"nan", frame(0, "pp pp pp", "id x y z radius", {"1 0 0 0 0.5", "2 nan 1 1 0.5"}), "not finite"},
        BadDump{"zero_radius", frame(0, "pp pp pp", "id x y z radius", {"1 0 0 0 0.5", "2 1 1 1 0"}), "radius of particle id 2"},
        BadDump{"coincident", frame(0, "pp pp pp", "id x y z radius", {"7 1 1 1 0.5", "1 0 0 0 0.5", "3 1 1 1 0.5"}),
                "coincident particles id 3 and id 7"},
        BadDump{"coincident_periodic", frame(0, "pp pp pp", "id x y z radius", {"1 0 0 0 0.5", "2 10 0 0 0.5"}),
                "coincident particles id 1 and id 2"},
        BadDump{"duplicate_id", frame(0, "pp pp pp", "id x y z radius", {"1 0 0 0 0.5", "1 1 1 1 0.5"}), "duplicate id 1"},
        BadDump{"triclinic", "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n1\nITEM: BOX BOUNDS xy xz yz pp pp pp\n0 1 0.5\n0 1 0\n0 1 0\nITEM: ATOMS id x y z radius\n1 0 0 0 0.5\n",
                "triclinic"},
        BadDump{"wrong_columns", frame(0, "pp pp pp", "id x y z radius", {"1 0 0 0"}), "expected 5 columns"},
        BadDump{"bad_number", frame(0, "pp pp pp", "id x y z radius", {"1 0 0 abc 0.5"}), "column z is not a number"},
        BadDump{"not_dump", "hello\n", "expected 'ITEM:'"},
        BadDump{"unsupported_item", "ITEM: TIMESTEP\n0\nITEM: ENTRIES c_1\n", "unsupported item"},
        BadDump{"no_timestep", "ITEM: NUMBER OF ATOMS\n1\nITEM: ATOMS id x y z radius\n1 0 0 0 1\n", "TIMESTEP"},
        BadDump{"empty", "", "empty file"},
        BadDump{"huge_count", "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n99999999999999\nITEM: ATOMS id x y z radius\n1 0 0 0 1\n",
                "more than the file holds"},
        BadDump{"short_frame",  // 2 atoms declared, 1 given, then the next frame
                "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS pp pp pp\n0 1\n0 1\n0 1\n"
                "ITEM: ATOMS id x y z radius\n1 0 0 0 0.1\n" + kGood,
                "only 1 atom lines before line 11"},
        BadDump{"columns_change", kGood + frame(1, "pp pp pp", "id x y z radius vx vy vz", {"1 0 0 0 0.5 0 0 0", "2 1 1 1 0.5 0 0 0"}),
                "columns differ"}),
    [](const auto& info) { return std::string(info.param.name); });

// Writer -> reader: every value comes back bit for bit (shortest round-trip formatting).
TEST(LammpsDump, WriteReadRoundTrip) {
  ScratchDir dir;
  gx::Trajectory t;
  for (int f = 0; f < 2; ++f) {
    gx::Packing p;
    p.step = 10 * f;
    p.time = 0.1 * f + 0.1;
    p.container = gx::Container::make_box(gx::Vec3(-1, -2, -3), gx::Vec3(1, 2, 3.5), {true, false, true});
    for (int i = 0; i < 5; ++i) {
      p.position.push_back(gx::Vec3(0.1 * i + 1e-17 * f, std::sqrt(2.0) / (i + 1), -M_PI / (i + 2)));
      p.radius.push_back(0.05 + 0.01 * i);
      p.id.push_back(100 - i);  // not sorted: the reader sorts, so sort here for the comparison
      p.velocity.push_back(gx::Vec3(1.0 / 3, -2.0 / 7, 1e-300));
      p.flags.push_back(static_cast<uint32_t>(i % 4));
    }
    p.fields["q6"] = {0.1, 0.2, 1.0, std::nextafter(0.5, 1.0), 1e-12};
    p.int_fields["type"] = {1, 2, 1, 2, 1};
    p.int_fields["class"] = {-1, 0, 1, 2, 3};
    t.frames.push_back(p);
  }
  // By default no ITEM: TIME (LAMMPS' default; MDAnalysis 2.4 cannot read it); asked for, it is there.
  auto plain = dir.file("plain.dump");
  gx::write_lammps_dump(plain, t);
  EXPECT_EQ(read_text(plain).find("ITEM: TIME\n"), std::string::npos);
  EXPECT_EQ(read_text(plain).rfind("ITEM: TIMESTEP\n", 0), 0u) << "a frame starts with ITEM: TIMESTEP";
  EXPECT_EQ(gx::read_any(plain).frames[1].time, 0.0);
  std::filesystem::remove(plain);
  auto path = dir.file("out.lammpstrj");
  gx::write_lammps_dump(path, t, gx::DumpWriteOptions{true});
  EXPECT_EQ(dir.entries(), 1u);  // no temporary left
  gx::Trajectory r = gx::read_any(path);
  ASSERT_EQ(r.frames.size(), 2u);
  for (int f = 0; f < 2; ++f) {
    const gx::Packing& a = t.frames[f];
    const gx::Packing& b = r.frames[f];
    EXPECT_EQ(b.step, a.step);
    EXPECT_EQ(b.time, a.time);
    EXPECT_EQ(b.container.box.lo, a.container.box.lo);
    EXPECT_EQ(b.container.box.hi, a.container.box.hi);
    EXPECT_EQ(b.container.box.periodic, a.container.box.periodic);
    for (int i = 0; i < 5; ++i) {
      int j = 4 - i;  // b is sorted by id ascending
      EXPECT_EQ(b.id[j], a.id[i]);
      EXPECT_EQ(b.position[j], a.position[i]);
      EXPECT_EQ(b.radius[j], a.radius[i]);
      EXPECT_EQ(b.velocity[j], a.velocity[i]);
      EXPECT_EQ(b.flags[j], a.flags[i]);
      EXPECT_EQ(b.fields.at("q6")[j], a.fields.at("q6")[i]);
      EXPECT_EQ(b.int_fields.at("type")[j], a.int_fields.at("type")[i]);
      EXPECT_EQ(b.int_fields.at("class")[j], a.int_fields.at("class")[i]);
    }
    EXPECT_EQ(b.fields.size(), 1u);       // q6 stays real although 1.0 is integral
    EXPECT_EQ(b.int_fields.size(), 2u);
  }
}

TEST(LammpsDump, WriterFailureLeavesNothing) {
  ScratchDir dir;
  gx::Trajectory t;
  gx::Packing p;
  p.position = {gx::Vec3(0, 0, 0)};
  p.radius = {1};
  p.id = {1};
  p.velocity = {gx::Vec3(1, 0, 0)};
  t.frames = {p, p};
  t.frames[1].velocity.clear();  // frame 1 lacks what frame 0 has
  EXPECT_THROW(gx::write_lammps_dump(dir.file("bad.dump"), t), gx::Error);
  EXPECT_EQ(dir.entries(), 0u);
  EXPECT_THROW(gx::write_lammps_dump(dir.file("no/such/folder/x.dump"), t), gx::Error);
}

// Cylinder and none containers get a box around the container / data in the dump.
TEST(LammpsDump, WriterBoxForCylinder) {
  ScratchDir dir;
  gx::Packing p;
  p.position = {gx::Vec3(0, 0, 0.5), gx::Vec3(1, 0, 2)};
  p.radius = {0.5, 0.5};
  p.id = {0, 1};
  p.container = gx::Container::make_cylinder(3.0, 10.0);
  gx::Trajectory t;
  t.frames = {p};
  auto path = dir.file("c.dump");
  gx::write_lammps_dump(path, t);
  gx::Packing b = gx::read_lammps_dump(path).frames[0];
  EXPECT_EQ(b.container.box.lo, gx::Vec3(-3, -3, 0));
  EXPECT_EQ(b.container.box.hi, gx::Vec3(3, 3, 10));
  EXPECT_FALSE(b.container.periodic());
}

}  // namespace
