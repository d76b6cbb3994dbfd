// VTP/PVD writers (parsed back with a tiny reader and checked by python3's XML parser), and the
// format round trips XYZ -> h5 -> dump -> read back and CSV -> h5 -> VTP with nothing lost.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "format_test_util.hpp"
#include "gx/formats.hpp"
#include "gx/h5md.hpp"

namespace {

using gx::test::read_text;
using gx::test::ScratchDir;

// The text of <DataArray ... Name="name" ...>TEXT</DataArray> as numbers.
std::vector<double> vtk_array(const std::string& xml, const std::string& name) {
  const std::string key = "Name=\"" + name + "\"";
  auto pos = xml.find(key);
  if (pos == std::string::npos) {
    ADD_FAILURE() << "no DataArray " << name;
    return {};
  }
  auto start = xml.find('>', pos) + 1;
  auto end = xml.find("</DataArray>", start);
  std::istringstream is(xml.substr(start, end - start));
  std::vector<double> v;
  std::string tok;
  while (is >> tok) v.push_back(std::strtod(tok.c_str(), nullptr));
  return v;
}

bool have_python() { return std::filesystem::exists("/usr/bin/python3"); }

// Structure check with a real XML parser: every point array has NumberOfPoints x components values.
const char* kPyCheckVtp = R"PY(
import sys, xml.etree.ElementTree as ET
root = ET.parse(sys.argv[1]).getroot()
assert root.tag == 'VTKFile' and root.get('type') == 'PolyData', root.tag
piece = root.find('PolyData/Piece')
n = int(piece.get('NumberOfPoints'))
assert int(piece.get('NumberOfVerts')) == n
for arr in piece.find('PointData'):
    comps = int(arr.get('NumberOfComponents', '1'))
    assert len(arr.text.split()) == n * comps, arr.get('Name')
pts = piece.find('Points/DataArray')
assert int(pts.get('NumberOfComponents')) == 3 and len(pts.text.split()) == 3 * n
conn = piece.find("Verts/DataArray[@Name='connectivity']")
offs = piece.find("Verts/DataArray[@Name='offsets']")
assert [int(x) for x in conn.text.split()] == list(range(n))
assert [int(x) for x in offs.text.split()] == list(range(1, n + 1))
names = sorted(a.get('Name') for a in piece.find('PointData'))
print(' '.join(names))
)PY";

std::string run_python_check(const ScratchDir& dir, const std::string& script, const std::string& arg) {
  auto py = dir.write("check.py", script);
  auto out = dir.file("check.out");
  std::string cmd = "/usr/bin/python3 " + py + " " + arg + " > " + out + " 2>&1";
  int rc = std::system(cmd.c_str());
  std::string text = read_text(out);
  EXPECT_EQ(rc, 0) << text;
  std::filesystem::remove(py);
  std::filesystem::remove(out);
  return text;
}

gx::Packing sample_packing() {
  gx::Packing p;
  for (int i = 0; i < 7; ++i) {
    p.position.push_back(gx::Vec3(0.01 * i + 1.0 / 3, std::sin(i) * 1e-3, std::exp(-i)));
    p.radius.push_back(1e-3 * (1 + i % 3));
    p.id.push_back(i * 3 + 1);
    p.velocity.push_back(gx::Vec3(i, -i * 0.5, 1e-20));
    p.flags.push_back(i % 2 ? gx::kFlagWall : gx::kFlagCut);
  }
  p.fields["q6"] = {0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 1.0 / 7};
  p.fields["w4 hat<&>"] = {-0.1, 0, 0.1, 0, 0, 0, 0};  // needs XML escaping
  p.int_fields["class"] = {0, 1, 2, 3, 0, 1, -1};
  p.observables["F6"] = 0.875;
  p.step = 42;
  p.time = 1.25;
  return p;
}

TEST(Vtp, ArraysAndStructure) {
  ScratchDir dir;
  gx::Packing p = sample_packing();
  auto path = dir.file("p.vtp");
  gx::write_vtp(path, p);
  EXPECT_EQ(dir.entries(), 1u);
  std::string xml = read_text(path);
  auto pts = vtk_array(xml, "Points");
  auto rad = vtk_array(xml, "radius");
  auto ids = vtk_array(xml, "id");
  auto vel = vtk_array(xml, "velocity");
  auto flags = vtk_array(xml, "flags");
  auto q6 = vtk_array(xml, "q6");
  auto cls = vtk_array(xml, "class");
  ASSERT_EQ(pts.size(), 21u);
  for (std::size_t i = 0; i < 7; ++i) {
    for (int a = 0; a < 3; ++a) {
      EXPECT_EQ(pts[3 * i + a], p.position[i][a]);
      EXPECT_EQ(vel[3 * i + a], p.velocity[i][a]);
    }
    EXPECT_EQ(rad[i], p.radius[i]);
    EXPECT_EQ(ids[i], static_cast<double>(p.id[i]));
    EXPECT_EQ(flags[i], static_cast<double>(p.flags[i]));
    EXPECT_EQ(q6[i], p.fields["q6"][i]);
    EXPECT_EQ(cls[i], p.int_fields["class"][i]);
  }
  EXPECT_EQ(vtk_array(xml, "F6"), std::vector<double>{0.875});
  EXPECT_EQ(vtk_array(xml, "TimeValue"), std::vector<double>{1.25});
  EXPECT_NE(xml.find("Name=\"w4 hat&lt;&amp;&gt;\""), std::string::npos);
  if (!have_python()) GTEST_SKIP() << "no /usr/bin/python3 for the XML structure check";
  std::string names = run_python_check(dir, kPyCheckVtp, path);
  EXPECT_EQ(names, "class flags id q6 radius velocity w4 hat<&>\n");
}

TEST(Vtp, SizeMismatchThrowsAndLeavesNothing) {
  ScratchDir dir;
  gx::Packing p = sample_packing();
  p.fields["q6"].pop_back();
  EXPECT_THROW(gx::write_vtp(dir.file("bad.vtp"), p), gx::Error);
  EXPECT_EQ(dir.entries(), 0u);
}

TEST(Pvd, CollectionAndOneVtpPerFrame) {
  ScratchDir dir;
  gx::Trajectory t;
  for (int f = 0; f < 3; ++f) {
    gx::Packing p = sample_packing();
    p.step = 100 * f;
    p.time = 0.5 * f;
    p.position[0].x() += f;
    t.frames.push_back(p);
  }
  auto path = dir.file("run.pvd");
  gx::write_pvd(path, t);
  EXPECT_EQ(dir.entries(), 4u);  // run.pvd + 3 VTP, no temporaries
  for (int f = 0; f < 3; ++f) {
    auto vtp = dir.file("run_000" + std::to_string(f) + ".vtp");
    ASSERT_TRUE(std::filesystem::exists(vtp)) << vtp;
    EXPECT_EQ(vtk_array(read_text(vtp), "Points")[0], t.frames[f].position[0].x());
  }
  std::string pvd = read_text(path);
  EXPECT_NE(pvd.find("timestep=\"1.0\" group=\"\" part=\"0\" file=\"run_0002.vtp\""), std::string::npos) << pvd;
  if (!have_python()) GTEST_SKIP();
  run_python_check(dir,
                   "import sys, xml.etree.ElementTree as ET\n"
                   "r = ET.parse(sys.argv[1]).getroot()\n"
                   "assert r.get('type') == 'Collection'\n"
                   "ds = r.findall('Collection/DataSet')\n"
                   "assert [d.get('file') for d in ds] == ['run_0000.vtp', 'run_0001.vtp', 'run_0002.vtp']\n"
                   "assert [float(d.get('timestep')) for d in ds] == [0.0, 0.5, 1.0]\n",
                   path);
}

TEST(Pvd, FailureLeavesNoFile) {
  ScratchDir dir;
  gx::Trajectory t;
  t.frames = {sample_packing(), sample_packing()};
  t.frames[1].radius.pop_back();  // the second frame is broken: the first VTP must not remain
  EXPECT_THROW(gx::write_pvd(dir.file("run.pvd"), t), gx::Error);
  EXPECT_EQ(dir.entries(), 0u);
}

// Fixture XYZ -> H5MD -> LAMMPS dump -> read back: positions, velocities, ids, radii, box exact.
TEST(RoundTrip, XyzToH5ToDump) {
  ScratchDir dir;
  const std::string xyz = std::string(GX_TEST_DATA_DIR) + "/orientorder/fcc111_slab_periodic_xy.xyz";
  gx::Trajectory a = gx::read_any(xyz);
  auto h5 = dir.file("slab.h5");
  gx::write_h5md(h5, a);
  gx::Trajectory b = gx::read_any(h5);
  auto dump = dir.file("slab.dump");
  gx::write_lammps_dump(dump, b);
  gx::Trajectory c = gx::read_any(dump);
  ASSERT_EQ(c.frames.size(), 1u);
  const gx::Packing& p = a.frames[0];
  // The xyz ids are 0-based line indices; LAMMPS needs ids >= 1, so the dump holds id + 1.
  ASSERT_EQ(gx::lammps_id_offset(p), 1);
  for (const gx::Packing* q : {&b.frames[0], &c.frames[0]}) {
    ASSERT_EQ(q->size(), p.size());
    const int64_t offset = q == &c.frames[0] ? 1 : 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      EXPECT_EQ(q->id[i], p.id[i] + offset);
      EXPECT_EQ(q->radius[i], p.radius[i]);
      for (int k = 0; k < 3; ++k) {
        EXPECT_NEAR(q->position[i][k], p.position[i][k], 1e-15 * std::abs(p.position[i][k]));
        EXPECT_NEAR(q->velocity[i][k], p.velocity[i][k], 1e-15 * std::abs(p.velocity[i][k]));
      }
    }
    EXPECT_EQ(q->container.kind, gx::Container::Kind::box);
    EXPECT_EQ(q->container.box.periodic, p.container.box.periodic);
    EXPECT_EQ(q->container.box.lo, p.container.box.lo);
    EXPECT_EQ(q->container.box.hi, p.container.box.hi);
  }
}

// CSV with fields -> H5MD -> VTP: ids, positions, radii and every field survive.
TEST(RoundTrip, CsvToH5ToVtp) {
  ScratchDir dir;
  auto csv = dir.write("c.csv",
                       "id,x,y,z,r,q6,class\n"
                       "4,0.125,1.5,2.75,0.5,0.3333333333333333,2\n"
                       "2,3.1,0.2,0.9,0.5,0.1,1\n"
                       "9,-1,-2,-3,0.75,0.7071067811865476,0\n");
  gx::ReadOptions o;
  o.length_unit = "mm";
  gx::Trajectory a = gx::read_any(csv, o);
  auto h5 = dir.file("c.h5");
  gx::write_h5md(h5, a);
  gx::Trajectory b = gx::read_any(h5);
  ASSERT_EQ(b.frames.size(), 1u);
  const gx::Packing& p = a.frames[0];
  const gx::Packing& q = b.frames[0];
  EXPECT_EQ(q.id, p.id);
  EXPECT_EQ(q.radius, p.radius);
  EXPECT_EQ(q.position, p.position);
  EXPECT_EQ(q.fields, p.fields);
  EXPECT_EQ(q.int_fields, p.int_fields);
  auto vtp = dir.file("c.vtp");
  gx::write_vtp(vtp, q);
  std::string xml = read_text(vtp);
  auto pts = vtk_array(xml, "Points");
  auto q6 = vtk_array(xml, "q6");
  auto cls = vtk_array(xml, "class");
  auto ids = vtk_array(xml, "id");
  auto rad = vtk_array(xml, "radius");
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(ids[i], static_cast<double>(p.id[i]));
    EXPECT_EQ(rad[i], p.radius[i]);
    EXPECT_EQ(q6[i], p.fields.at("q6")[i]);
    EXPECT_EQ(cls[i], p.int_fields.at("class")[i]);
    for (int k = 0; k < 3; ++k) EXPECT_EQ(pts[3 * i + k], p.position[i][k]);
  }
  EXPECT_DOUBLE_EQ(p.position[0].x(), 0.125e-3);
}

}  // namespace
