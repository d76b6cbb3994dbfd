// read_any: dispatch by extension, by content when the extension says nothing (LIGGGHTS dumps are
// often called dump.1000), patterns, and the unknown-format error.
#include <gtest/gtest.h>

#include <string>

#include "format_test_util.hpp"
#include "gx/formats.hpp"
#include "gx/h5md.hpp"

namespace {

using gx::test::expect_input_error;
using gx::test::ScratchDir;

const char* kDump =
    "ITEM: TIMESTEP\n1000\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS ff ff ff\n0 1\n0 1\n0 1\n"
    "ITEM: ATOMS id type x y z radius\n1 1 0.25 0.5 0.5 0.1\n2 1 0.75 0.5 0.5 0.1\n";

TEST(ReadAny, ByContent) {
  ScratchDir dir;
  auto dump = dir.write("dump.1000", kDump);
  gx::Trajectory t = gx::read_any(dump);
  ASSERT_EQ(t.frames.size(), 1u);
  EXPECT_EQ(t.frames[0].step, 1000);
  auto xyz = dir.write("frame.txt", "2\ndiameter=1\nP 0 0 0\nP 1 0 0\n");
  EXPECT_EQ(gx::read_any(xyz).frames[0].radius[0], 0.5);
  auto csv = dir.write("centres.dat", "# measured\nx,y,z,r\n0,0,0,1\n3,0,0,1\n");
  EXPECT_EQ(gx::read_any(csv).frames[0].position[1].x(), 3.0);
  // An HDF5 file under another name: recognised by its signature.
  auto h5 = dir.file("packing.bin");
  gx::write_h5md(h5, gx::read_any(csv));
  EXPECT_EQ(gx::read_any(h5).frames[0].position[1].x(), 3.0);
  auto junk = dir.write("junk.bin", "hello world\n");
  expect_input_error([&] { gx::read_any(junk); }, junk, "unknown format");
  expect_input_error([&] { gx::read_any(dir.file("missing.bin")); }, dir.file("missing.bin"), "cannot open");
}

TEST(ReadAny, ExtensionWinsAndPatterns) {
  ScratchDir dir;
  // A .csv holding a dump is read as CSV, and fails as one (the extension is the user's word).
  auto wrong = dir.write("dump.csv", kDump);
  expect_input_error([&] { gx::read_any(wrong); }, wrong, "missing column");
  dir.write("run_0.lammpstrj", kDump);
  std::string second = kDump;
  second.replace(second.find("1000"), 4, "2000");
  dir.write("run_1.lammpstrj", second);
  gx::Trajectory t = gx::read_any(dir.file("run_*.lammpstrj"));
  ASSERT_EQ(t.frames.size(), 2u);
  EXPECT_EQ(t.frames[1].step, 2000);
  // Unit, default radius and cylinder options reach every reader.
  gx::ReadOptions o;
  o.length_unit = "cm";
  o.cylinder_radius = 100;
  gx::Packing p = gx::read_any(dir.file("run_0.lammpstrj"), o).frames[0];
  EXPECT_DOUBLE_EQ(p.position[0].x(), 0.0025);
  EXPECT_EQ(p.container.kind, gx::Container::Kind::cylinder);
  EXPECT_DOUBLE_EQ(p.container.cylinder.radius, 1.0);
  EXPECT_THROW(gx::read_any(dir.file("run_0.lammpstrj"), gx::ReadOptions{"parsec"}), gx::UsageError);
}

}  // namespace
