// Tests of the H5MD layer (src/gx/h5md.hpp, profile docs/formats.md): exact round trips, the
// stream writer (append, kill, resume), every bad-input case, atomic failed writes, and that
// h5py and MDAnalysis open the files (tests/io/check_h5md_python.py).
#include "gx/h5md.hpp"

#include <gtest/gtest.h>
#include <hdf5.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <random>
#include <string>

#include "gx/errors.hpp"

namespace fs = std::filesystem;

namespace {

const double kNaN = std::numeric_limits<double>::quiet_NaN();

// A fresh directory per test under the GoogleTest temp dir.
class H5mdTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::path(::testing::TempDir()) /
           ("gx_h5md_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }
  std::string file(const std::string& name) const { return (dir_ / name).string(); }
  // Names of every entry in the test dir (to prove that failed writes leave nothing).
  std::vector<std::string> entries() const {
    std::vector<std::string> v;
    for (const auto& e : fs::directory_iterator(dir_)) v.push_back(e.path().filename().string());
    return v;
  }
  fs::path dir_;
};

// A frame with every member set to non-trivial values (seeded, so frames differ).
gx::Packing make_frame(std::size_t n, int64_t step, unsigned seed, bool velocities,
                       gx::Container::Kind kind = gx::Container::Kind::cylinder) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  gx::Packing p;
  for (std::size_t i = 0; i < n; ++i) {
    // Irrational-looking doubles: any lossy conversion would show.
    p.position.emplace_back(0.01 * u(rng), 0.01 * u(rng), 0.02 + 0.01 * u(rng));
    p.radius.push_back(1e-3 * (1.0 + 0.1 * std::abs(u(rng))));
    p.id.push_back(1000 + 7 * static_cast<int64_t>(i));
    if (velocities) p.velocity.emplace_back(u(rng), u(rng), u(rng) + 1e-3);
    p.flags.push_back(static_cast<uint32_t>(i % 16));
    p.fields["q6"].push_back(0.5 + 0.1 * u(rng));
    p.fields["phi_voronoi"].push_back(0.6 + 0.01 * u(rng));
    p.int_fields["class"].push_back(static_cast<int32_t>(i % 4) - 1);
    p.int_fields["region"].push_back(static_cast<int32_t>(i % 3));
  }
  p.step = step;
  p.time = 1e-5 * static_cast<double>(step) + 1e-9 * u(rng);
  p.observables["F6"] = 0.3 + 0.1 * u(rng);
  p.observables["packing_fraction"] = 0.6 + 0.01 * u(rng);
  if (kind == gx::Container::Kind::cylinder) {
    p.container = gx::Container::make_cylinder(0.0125, 0.05);
    p.container.cylinder.lid_z = 0.04 + 1e-4 * u(rng);
    p.container.box.lo = gx::Vec3(-0.0125, -0.0125, 0.0);
    p.container.box.hi = gx::Vec3(0.0125, 0.0125, 0.03 + 1e-3 * u(rng));
  } else if (kind == gx::Container::Kind::box) {
    p.container = gx::Container::make_box(gx::Vec3(-0.01, -0.011, -0.0001 * std::abs(u(rng))),
                                          gx::Vec3(0.01, 0.012, 0.04 + 1e-3 * u(rng)), {true, true, false});
  }
  p.length_unit = "mm";
  p.provenance = {"demsim", "0.1.0", "demsim --config run.toml", "run.toml", "abc123", "2026-12-14T18:00:00Z"};
  return p;
}

gx::Trajectory make_trajectory(std::size_t n, std::size_t t, bool velocities,
                               gx::Container::Kind kind = gx::Container::Kind::cylinder) {
  gx::Trajectory tr;
  for (std::size_t k = 0; k < t; ++k) {
    gx::Packing f = make_frame(n, static_cast<int64_t>(100 * k), 17u + static_cast<unsigned>(k), velocities, kind);
    if (k > 0) {  // radius, id, length_unit and provenance are per file
      f.radius = tr.frames[0].radius;
      f.id = tr.frames[0].id;
    }
    tr.frames.push_back(f);
  }
  tr.parameters = {{"dem.dt", "1e-06"}, {"dem.friction", "0.3"}, {"run.name", "fill \"A\" / test"}};
  return tr;
}

bool same(double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); }

// Every member, bit-exact.
void expect_same_packing(const gx::Packing& a, const gx::Packing& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a.position[i], b.position[i]) << "particle " << i;
  }
  EXPECT_EQ(a.radius, b.radius);
  EXPECT_EQ(a.id, b.id);
  ASSERT_EQ(a.velocity.size(), b.velocity.size());
  for (std::size_t i = 0; i < a.velocity.size(); ++i) EXPECT_EQ(a.velocity[i], b.velocity[i]) << "particle " << i;
  EXPECT_EQ(a.flags, b.flags);
  EXPECT_EQ(a.step, b.step);
  EXPECT_EQ(a.time, b.time);
  EXPECT_EQ(a.container.kind, b.container.kind);
  EXPECT_TRUE(same(a.container.cylinder.radius, b.container.cylinder.radius));
  EXPECT_TRUE(same(a.container.cylinder.height, b.container.cylinder.height));
  EXPECT_TRUE(same(a.container.cylinder.lid_z, b.container.cylinder.lid_z));
  // The file records every frame's bounds: the box given, else the container and spheres' box.
  const gx::Box bounds = gx::frame_bounds(a);
  EXPECT_EQ(bounds.lo, b.container.box.lo);
  EXPECT_EQ(bounds.hi, b.container.box.hi);
  EXPECT_TRUE((b.container.box.hi.array() > b.container.box.lo.array()).all()) << "box bounds are never zeros";
  EXPECT_EQ(a.container.box.periodic, b.container.box.periodic);
  EXPECT_EQ(a.length_unit, b.length_unit);
  EXPECT_EQ(a.units, b.units);
  EXPECT_EQ(a.provenance.tool, b.provenance.tool);
  EXPECT_EQ(a.provenance.version, b.provenance.version);
  EXPECT_EQ(a.provenance.command_line, b.provenance.command_line);
  EXPECT_EQ(a.provenance.input_path, b.provenance.input_path);
  EXPECT_EQ(a.provenance.input_sha256, b.provenance.input_sha256);
  EXPECT_EQ(a.provenance.created, b.provenance.created);
  EXPECT_EQ(a.fields, b.fields);
  EXPECT_EQ(a.int_fields, b.int_fields);
  EXPECT_EQ(a.observables, b.observables);
}

void expect_same_trajectory(const gx::Trajectory& a, const gx::Trajectory& b) {
  ASSERT_EQ(a.frames.size(), b.frames.size());
  for (std::size_t k = 0; k < a.frames.size(); ++k) {
    SCOPED_TRACE("frame " + std::to_string(k));
    expect_same_packing(a.frames[k], b.frames[k]);
  }
  EXPECT_EQ(a.parameters, b.parameters);
}

// Opens a file read-write with the HDF5 C API and lets a test damage it.
void mutate(const std::string& path, const std::function<void(hid_t)>& edit) {
  hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  edit(f);
  ASSERT_GE(H5Fclose(f), 0);
}
void replace_dataset_d(hid_t f, const std::string& name, const std::vector<hsize_t>& dims,
                       const std::vector<double>& data) {
  if (H5Lexists(f, name.c_str(), H5P_DEFAULT) > 0) H5Ldelete(f, name.c_str(), H5P_DEFAULT);
  hid_t s = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
  hid_t d = H5Dcreate2(f, name.c_str(), H5T_IEEE_F64LE, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(d, 0) << name;
  if (!data.empty()) H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data());
  H5Dclose(d);
  H5Sclose(s);
}
void replace_dataset_i64(hid_t f, const std::string& name, const std::vector<int64_t>& data) {
  if (H5Lexists(f, name.c_str(), H5P_DEFAULT) > 0) H5Ldelete(f, name.c_str(), H5P_DEFAULT);
  hsize_t n = data.size();
  hid_t s = H5Screate_simple(1, &n, nullptr);
  hid_t d = H5Dcreate2(f, name.c_str(), H5T_STD_I64LE, s, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(d, 0) << name;
  H5Dwrite(d, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, data.data());
  H5Dclose(d);
  H5Sclose(s);
}
// Overwrites one element of an existing double dataset (keeps its shape).
void poke_double(hid_t f, const std::string& name, const std::vector<hsize_t>& at, double v) {
  hid_t d = H5Dopen2(f, name.c_str(), H5P_DEFAULT);
  ASSERT_GE(d, 0) << name;
  hid_t s = H5Dget_space(d);
  std::vector<hsize_t> one(at.size(), 1);
  H5Sselect_hyperslab(s, H5S_SELECT_SET, at.data(), nullptr, one.data(), nullptr);
  hsize_t n1 = 1;
  hid_t m = H5Screate_simple(1, &n1, nullptr);
  H5Dwrite(d, H5T_NATIVE_DOUBLE, m, s, H5P_DEFAULT, &v);
  H5Sclose(m);
  H5Sclose(s);
  H5Dclose(d);
}
void resize_rows(hid_t f, const std::string& name, hsize_t rows) {
  hid_t d = H5Dopen2(f, name.c_str(), H5P_DEFAULT);
  ASSERT_GE(d, 0) << name;
  hid_t s = H5Dget_space(d);
  int r = H5Sget_simple_extent_ndims(s);
  std::vector<hsize_t> dims(static_cast<std::size_t>(r));
  H5Sget_simple_extent_dims(s, dims.data(), nullptr);
  dims[0] = rows;
  ASSERT_GE(H5Dset_extent(d, dims.data()), 0);
  H5Sclose(s);
  H5Dclose(d);
}

// Expects read_h5md to throw InputError naming the file and containing `what`.
void expect_bad(const std::string& path, const std::string& what) {
  try {
    gx::read_h5md(path);
    ADD_FAILURE() << "no InputError for " << what;
  } catch (const gx::InputError& e) {
    EXPECT_EQ(e.file(), path);
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(e.problem().find(what), std::string::npos) << "problem: " << e.problem() << "\nexpected: " << what;
    EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << "message must be one line";
  }
}

}  // namespace

TEST_F(H5mdTest, RoundTripOneFrameWithoutVelocities) {
  gx::Trajectory tr = make_trajectory(7, 1, false);
  tr.frames[0].container.cylinder.lid_z = kNaN;  // no lid
  const std::string p = file("exp.h5");
  gx::write_h5md(p, tr);
  gx::Trajectory back = gx::read_h5md(p);
  expect_same_trajectory(tr, back);
  EXPECT_EQ(gx::count_h5md_frames(p), 1u);
  EXPECT_FALSE(back.frames[0].has_velocity());
  EXPECT_EQ(entries(), std::vector<std::string>{"exp.h5"});  // no temporary left behind
}

TEST_F(H5mdTest, RoundTripMultiFrameCylinderMovingLid) {
  gx::Trajectory tr = make_trajectory(11, 5, true);
  // The lid moves and the data bounding box changes: both must survive per frame.
  ASSERT_NE(tr.frames[1].container.cylinder.lid_z, tr.frames[2].container.cylinder.lid_z);
  const std::string p = file("sim.h5");
  gx::write_h5md(p, tr);
  expect_same_trajectory(tr, gx::read_h5md(p));
  EXPECT_EQ(gx::count_h5md_frames(p), 5u);
  for (std::size_t k : {0u, 3u, 4u}) {
    SCOPED_TRACE(k);
    expect_same_packing(tr.frames[k], gx::read_h5md_frame(p, k));
  }
  EXPECT_THROW(gx::read_h5md_frame(p, 5), gx::UsageError);
}

TEST_F(H5mdTest, RoundTripPeriodicBoxAndEmptyMaps) {
  gx::Trajectory tr = make_trajectory(5, 3, true, gx::Container::Kind::box);
  const std::string p = file("box.h5");
  gx::write_h5md(p, tr);
  expect_same_trajectory(tr, gx::read_h5md(p));

  // No fields, flags, observables, parameters; container none.
  gx::Trajectory bare = make_trajectory(3, 2, false, gx::Container::Kind::none);
  for (auto& f : bare.frames) {
    f.fields.clear();
    f.int_fields.clear();
    f.observables.clear();
    f.flags.clear();
  }
  bare.parameters.clear();
  gx::write_h5md(file("bare.h5"), bare);
  expect_same_trajectory(bare, gx::read_h5md(file("bare.h5")));
}

TEST_F(H5mdTest, ManyLongParametersRoundTrip) {
  // Thousands of run parameters (more attribute data than one 64 KiB object-header chunk),
  // long UTF-8 values and an empty one.
  gx::Trajectory tr = make_trajectory(3, 1, false);
  for (int i = 0; i < 3000; ++i)
    tr.parameters["section" + std::to_string(i % 7) + ".key_" + std::to_string(i)] =
        std::string(i % 10 ? 5 : 300, static_cast<char>('a' + i % 26)) + " \xC3\xA9\xE2\x84\xAB";  // UTF-8 text
  tr.parameters["empty.value"] = "";
  const std::string p = file("params.h5");
  gx::write_h5md(p, tr);
  EXPECT_EQ(gx::read_h5md(p).parameters, tr.parameters);
}

TEST_F(H5mdTest, WriterRejectsInconsistentFramesAndLeavesNothing) {
  const std::string p = file("bad.h5");
  gx::Trajectory tr = make_trajectory(4, 3, true);
  tr.frames[2].id[1] = 99;  // ids change between frames
  EXPECT_THROW(gx::write_h5md(p, tr), gx::Error);
  tr = make_trajectory(4, 3, true);
  tr.frames[1].position[2].y() = kNaN;
  EXPECT_THROW(gx::write_h5md(p, tr), gx::Error);
  tr = make_trajectory(4, 3, true);
  tr.frames[2].observables.erase("F6");
  EXPECT_THROW(gx::write_h5md(p, tr), gx::Error);
  tr = make_trajectory(4, 1, true);
  tr.frames[0].observables["lid_z"] = 1.0;  // reserved for the container
  EXPECT_THROW(gx::write_h5md(p, tr), gx::Error);
  tr = make_trajectory(4, 1, true);
  tr.frames[0].fields["position"] = std::vector<double>(4, 0.0);
  EXPECT_THROW(gx::write_h5md(p, tr), gx::Error);
  EXPECT_TRUE(entries().empty());
}

TEST_F(H5mdTest, WriteIntoMissingDirectoryThrowsAndLeavesNothing) {
  const std::string p = file("no/such/dir/out.h5");
  EXPECT_THROW(gx::write_h5md(p, make_trajectory(3, 1, false)), gx::Error);
  EXPECT_FALSE(fs::exists(p));
  EXPECT_TRUE(entries().empty());
  gx::Trajectory tr = make_trajectory(3, 1, false);
  EXPECT_THROW(gx::H5mdStreamWriter(p, tr.frames[0], tr.parameters), gx::Error);
  EXPECT_TRUE(entries().empty());
}

TEST_F(H5mdTest, StreamWriterAppendReopenKeepFrames) {
  const std::string p = file("sim.h5");
  gx::Trajectory tr = make_trajectory(6, 5, true);
  {
    gx::H5mdStreamWriter w(p, tr.frames[0], tr.parameters);
    EXPECT_EQ(gx::count_h5md_frames(p), 0u);  // the layout exists before the first frame
    for (std::size_t k = 0; k < 3; ++k) {
      w.append(tr.frames[k]);
      // Flushed after each append: readable while the writer is still open.
      EXPECT_EQ(gx::count_h5md_frames(p), k + 1);
    }
    EXPECT_EQ(w.frames_written(), 3u);
    w.close();
  }
  // Resume after frame 1 (frames 2.. are dropped and rewritten), with changed parameters.
  gx::Trajectory want;
  want.frames = {tr.frames[0], tr.frames[1], tr.frames[3], tr.frames[4]};
  want.parameters = tr.parameters;
  want.parameters["run.resumed"] = "yes";
  {
    gx::H5mdStreamWriter w(p, tr.frames[0], want.parameters, /*truncate=*/false, /*keep_frames=*/2);
    EXPECT_EQ(w.frames_written(), 2u);
    EXPECT_EQ(gx::count_h5md_frames(p), 2u);
    w.append(tr.frames[3]);
    w.append(tr.frames[4]);
  }  // the destructor closes
  expect_same_trajectory(want, gx::read_h5md(p));

  // Resume asking for more frames than exist, or with another layout: InputError, file intact.
  EXPECT_THROW(gx::H5mdStreamWriter(p, tr.frames[0], want.parameters, false, 5), gx::InputError);
  gx::Packing other = tr.frames[0];
  other.velocity.clear();
  EXPECT_THROW(gx::H5mdStreamWriter(p, other, want.parameters, false, 1), gx::InputError);
  expect_same_trajectory(want, gx::read_h5md(p));
  // Appending a frame that does not fit the layout is refused.
  gx::H5mdStreamWriter w(p, tr.frames[0], want.parameters, false, 4);
  gx::Packing wrong = tr.frames[0];
  wrong.position.pop_back();
  EXPECT_THROW(w.append(wrong), gx::Error);
  w.close();
  EXPECT_EQ(gx::count_h5md_frames(p), 4u);
}

TEST_F(H5mdTest, KilledStreamWriterLeavesReadableFile) {
  const std::string p = file("killed.h5");
  gx::Trajectory tr = make_trajectory(8, 3, true);
  pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    // Child: append three frames and die without closing (as a killed demsim would).
    try {
      gx::H5mdStreamWriter w(p, tr.frames[0], tr.parameters);
      for (const auto& f : tr.frames) w.append(f);
      ::raise(SIGKILL);
    } catch (...) {
    }
    ::_exit(3);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << "child did not die by SIGKILL";
  expect_same_trajectory(tr, gx::read_h5md(p));
}

TEST_F(H5mdTest, FileOpenInAnotherWriterProcessIsReadable) {
  const std::string p = file("running.h5");
  gx::Trajectory tr = make_trajectory(8, 2, true);
  int to_parent[2], to_child[2];
  ASSERT_EQ(::pipe(to_parent), 0);
  ASSERT_EQ(::pipe(to_child), 0);
  pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    // Child: a running simulation holding the file open between appends.
    ::close(to_parent[0]);
    ::close(to_child[1]);
    int rc = 3;
    try {
      gx::H5mdStreamWriter w(p, tr.frames[0], tr.parameters);
      for (const auto& f : tr.frames) w.append(f);
      char c = 'r';
      if (::write(to_parent[1], &c, 1) == 1 && ::read(to_child[0], &c, 1) == 1) rc = 0;
      w.append(tr.frames[1]);
    } catch (...) {
    }
    ::_exit(rc);
  }
  // Only the child keeps these ends: a child that dies early gives EOF instead of a hang.
  ::close(to_parent[1]);
  ::close(to_child[0]);
  char c = 0;
  if (::read(to_parent[0], &c, 1) != 1) {
    ::waitpid(pid, nullptr, 0);
    FAIL() << "the writer child failed before its appends";
  }
  gx::Trajectory back;
  std::string error;
  try {
    back = gx::read_h5md(p);
  } catch (const std::exception& e) {
    error = e.what();
  }
  auto old_pipe = std::signal(SIGPIPE, SIG_IGN);  // a dead child must fail the test, not kill it
  const bool told = ::write(to_child[1], &c, 1) == 1;
  std::signal(SIGPIPE, old_pipe);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ::close(to_parent[0]);
  ::close(to_child[1]);
  EXPECT_TRUE(told);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  ASSERT_EQ(error, "");
  expect_same_trajectory(tr, back);
  EXPECT_EQ(gx::count_h5md_frames(p), 3u);  // the child appended one more and closed
}

TEST_F(H5mdTest, PartialLastFrameIsDroppedWithWarning) {
  const std::string p = file("partial.h5");
  gx::Trajectory tr = make_trajectory(4, 3, true);
  gx::write_h5md(p, tr);
  // What a kill between the value writes and the step/time writes leaves: values one frame longer.
  mutate(p, [](hid_t f) {
    resize_rows(f, "/particles/all/position/value", 4);
    resize_rows(f, "/particles/all/q6/value", 4);
  });
  ::testing::internal::CaptureStderr();
  gx::Trajectory back = gx::read_h5md(p);
  std::string err = ::testing::internal::GetCapturedStderr();
  expect_same_trajectory(tr, back);
  EXPECT_NE(err.find("warning"), std::string::npos) << err;
  EXPECT_NE(err.find("3 complete frames"), std::string::npos) << err;
  // Two frames of difference is not an interrupted append: bad input.
  mutate(p, [](hid_t f) { resize_rows(f, "/particles/all/position/value", 5); });
  expect_bad(p, "/particles/all/position/value has 5");
}

TEST_F(H5mdTest, BadInputNotHdf5MissingAndTruncated) {
  const std::string text = file("text.h5");
  std::ofstream(text) << "this is not HDF5\n";
  expect_bad(text, "not an HDF5 file");
  expect_bad(file("absent.h5"), "cannot open");

  const std::string good = file("good.h5");
  gx::write_h5md(good, make_trajectory(50, 4, true));
  // Cut at several places (superblock, metadata, raw data, last byte): always InputError.
  const auto size = fs::file_size(good);
  for (auto keep : {std::uintmax_t{100}, size / 10, size / 2, size * 9 / 10, size - 1}) {
    SCOPED_TRACE(keep);
    const std::string cut = file("cut.h5");
    fs::remove(cut);
    fs::copy_file(good, cut);
    fs::resize_file(cut, keep);
    try {
      gx::read_h5md(cut);
      ADD_FAILURE() << "truncated file accepted";
    } catch (const gx::InputError& e) {
        EXPECT_EQ(e.file(), cut);
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
    }
    EXPECT_THROW(gx::count_h5md_frames(cut), gx::InputError);
    EXPECT_THROW(gx::read_h5md_frame(cut, 0), gx::InputError);
  }
}

TEST_F(H5mdTest, BadInputMissingDatasets) {
  gx::Trajectory tr = make_trajectory(5, 2, true);
  struct Case {
    const char* link;
    const char* problem;
  } cases[] = {
      {"/h5md", "missing group /h5md"},
      {"/particles/all/position", "missing group /particles/all/position"},
      {"/particles/all/position/value", "missing dataset /particles/all/position/value"},
      {"/particles/all/velocity/step", "missing dataset /particles/all/velocity/step"},
      {"/particles/all/radius", "missing dataset /particles/all/radius"},
      {"/particles/all/box", "missing group /particles/all/box"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.link);
    const std::string p = file("missing.h5");
    gx::write_h5md(p, tr);
    mutate(p, [&](hid_t f) { ASSERT_GE(H5Ldelete(f, c.link, H5P_DEFAULT), 0); });
    expect_bad(p, c.problem);
  }
}

TEST_F(H5mdTest, BadInputShapesAndSizes) {
  const std::size_t n = 5, t = 2;
  gx::Trajectory tr = make_trajectory(n, t, true);
  const std::string p = file("shape.h5");
  auto fresh = [&] {
    gx::write_h5md(p, tr);
  };
  fresh();  // rank 2 position value
  mutate(p, [&](hid_t f) { replace_dataset_d(f, "/particles/all/position/value", {t, n}, std::vector<double>(t * n, 0.0)); });
  expect_bad(p, "/particles/all/position/value: shape [2,5], expected [T,N,3]");
  fresh();  // velocity with another N
  mutate(p, [&](hid_t f) {
    replace_dataset_d(f, "/particles/all/velocity/value", {t, n + 1, 3}, std::vector<double>(t * (n + 1) * 3, 0.0));
  });
  expect_bad(p, "/particles/all/velocity/value: shape [2,6,3], expected [T,5,3]");
  fresh();  // radius length mismatch
  mutate(p, [&](hid_t f) { replace_dataset_d(f, "/particles/all/radius", {n - 1}, std::vector<double>(n - 1, 1e-3)); });
  expect_bad(p, "/particles/all/radius: shape [4], expected [5]");
  fresh();  // id length mismatch
  mutate(p, [&](hid_t f) { replace_dataset_i64(f, "/particles/all/id", {1, 2, 3, 4, 5, 6}); });
  expect_bad(p, "/particles/all/id: shape [6], expected [5]");
  fresh();  // a field with another N
  mutate(p, [&](hid_t f) { replace_dataset_d(f, "/particles/all/q6/value", {t, n + 2}, std::vector<double>(t * (n + 2), 0.0)); });
  expect_bad(p, "/particles/all/q6/value: 7 particles per frame, but position has 5");
  fresh();  // step length differs from T by more than one frame
  mutate(p, [&](hid_t f) { replace_dataset_i64(f, "/particles/all/position/step", {0, 100, 200, 300}); });
  expect_bad(p, "/particles/all/position/step has 4");
  fresh();  // time length
  mutate(p, [&](hid_t f) { replace_dataset_d(f, "/particles/all/velocity/time", {4}, {0, 1, 2, 3}); });
  expect_bad(p, "/particles/all/velocity/time has 4");
  fresh();  // elements sampled at other steps
  mutate(p, [&](hid_t f) { replace_dataset_i64(f, "/observables/F6/step", {0, 7}); });
  expect_bad(p, "/observables/F6/step differs from /particles/all/position/step");
  fresh();  // box dimension
  mutate(p, [&](hid_t f) {
    hid_t b = H5Gopen2(f, "/particles/all/box", H5P_DEFAULT);
    int two = 2;
    hid_t a = H5Aopen(b, "dimension", H5P_DEFAULT);
    H5Awrite(a, H5T_NATIVE_INT, &two);
    H5Aclose(a);
    H5Gclose(b);
  });
  expect_bad(p, "/particles/all/box: dimension is not 3");
}

TEST_F(H5mdTest, BadInputValues) {
  const std::size_t n = 5, t = 3;
  gx::Trajectory tr = make_trajectory(n, t, true);
  const std::string p = file("values.h5");
  auto fresh = [&] { gx::write_h5md(p, tr); };
  const double inf = std::numeric_limits<double>::infinity();

  fresh();
  mutate(p, [&](hid_t f) { poke_double(f, "/particles/all/position/value", {2, 3, 1}, kNaN); });
  expect_bad(p, "/particles/all/position/value: non-finite position at frame 2, particle 3 (id 1021)");
  EXPECT_NO_THROW(gx::read_h5md_frame(p, 1));  // the other frames are fine
  fresh();
  mutate(p, [&](hid_t f) { poke_double(f, "/particles/all/velocity/value", {0, 0, 2}, inf); });
  expect_bad(p, "/particles/all/velocity/value: non-finite velocity at frame 0, particle 0 (id 1000)");
  fresh();
  mutate(p, [&](hid_t f) { poke_double(f, "/particles/all/radius", {4}, 0.0); });
  expect_bad(p, "/particles/all/radius: radius 0 is not positive and finite at frame 0, particle 4 (id 1028)");
  fresh();
  mutate(p, [&](hid_t f) { poke_double(f, "/particles/all/radius", {1}, -1e-3); });
  expect_bad(p, "particle 1 (id 1007)");
  fresh();  // particle 2 duplicated onto particle 4 in frame 1
  mutate(p, [&](hid_t f) {
    for (hsize_t c = 0; c < 3; ++c) poke_double(f, "/particles/all/position/value", {1, 4, c}, tr.frames[1].position[2][c]);
  });
  expect_bad(p, "/particles/all/position/value: particles 1014 and 1028 have the same centre at frame 1");
  fresh();  // no particles
  mutate(p, [&](hid_t f) { replace_dataset_d(f, "/particles/all/position/value", {t, 0, 3}, {}); });
  expect_bad(p, "holds no particles");
  fresh();
  mutate(p, [&](hid_t f) { replace_dataset_i64(f, "/particles/all/id", {1, 2, 3, 2, 5}); });
  expect_bad(p, "/particles/all/id: duplicate particle id 2");
}

TEST_F(H5mdTest, ReadsForeignMinimalH5md) {
  // A minimal H5MD file as another program might write it: separate step/time per element, lengths
  // in nm, a time-independent cuboid edges vector, no /parameters. Hand-written with the C API.
  const std::string p = file("foreign.h5");
  hid_t f = H5Fcreate(p.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  ASSERT_GE(f, 0);
  auto group = [&](const char* name) {
    hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
    H5Pset_create_intermediate_group(lcpl, 1);
    hid_t g = H5Gcreate2(f, name, lcpl, H5P_DEFAULT, H5P_DEFAULT);
    H5Pclose(lcpl);
    return g;
  };
  auto str_attr = [](hid_t obj, const char* name, const char* value) {
    hid_t t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, std::strlen(value));
    hid_t s = H5Screate(H5S_SCALAR);
    hid_t a = H5Acreate2(obj, name, t, s, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, t, value);
    H5Aclose(a);
    H5Sclose(s);
    H5Tclose(t);
  };
  hid_t h = group("/h5md");
  int version[2] = {1, 0};
  hsize_t two = 2;
  hid_t s2 = H5Screate_simple(1, &two, nullptr);
  hid_t a = H5Acreate2(h, "version", H5T_STD_I32LE, s2, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, H5T_NATIVE_INT, version);
  H5Aclose(a);
  H5Sclose(s2);
  H5Gclose(h);
  hid_t box = group("/particles/trajectory/box");
  int three = 3;
  hid_t sc = H5Screate(H5S_SCALAR);
  a = H5Acreate2(box, "dimension", H5T_STD_I32LE, sc, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, H5T_NATIVE_INT, &three);
  H5Aclose(a);
  H5Sclose(sc);
  {  // fixed-length, null-padded string array (as h5py writes numpy "S8")
    hid_t t = H5Tcopy(H5T_C_S1);
    H5Tset_size(t, 8);
    H5Tset_strpad(t, H5T_STR_NULLPAD);
    hsize_t n3 = 3;
    hid_t s = H5Screate_simple(1, &n3, nullptr);
    char buf[24] = {};
    std::memcpy(buf, "periodic", 8);
    std::memcpy(buf + 8, "none", 4);
    std::memcpy(buf + 16, "none", 4);
    a = H5Acreate2(box, "boundary", t, s, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(a, t, buf);
    H5Aclose(a);
    H5Sclose(s);
    H5Tclose(t);
  }
  H5Gclose(box);
  H5Gclose(group("/particles/trajectory/position"));
  replace_dataset_d(f, "/particles/trajectory/box/edges", {3}, {10, 20, 30});
  replace_dataset_d(f, "/particles/trajectory/position/value", {2, 2, 3}, {1, 2, 3, 4, 5, 6, 1.5, 2, 3, 4, 5, 6.5});
  replace_dataset_i64(f, "/particles/trajectory/position/step", {0, 10});
  replace_dataset_d(f, "/particles/trajectory/position/time", {2}, {0.0, 2.0});
  replace_dataset_d(f, "/particles/trajectory/radius", {2}, {0.5, 0.5});
  for (const char* d : {"/particles/trajectory/position/value", "/particles/trajectory/radius",
                        "/particles/trajectory/box/edges"}) {
    hid_t ds = H5Dopen2(f, d, H5P_DEFAULT);
    str_attr(ds, "unit", "nm");
    H5Dclose(ds);
  }
  {
    hid_t ds = H5Dopen2(f, "/particles/trajectory/position/time", H5P_DEFAULT);
    str_attr(ds, "unit", "ps");
    H5Dclose(ds);
  }
  H5Gclose(group("/observables/T"));
  replace_dataset_d(f, "/observables/T/value", {2}, {300.0, 301.0});
  replace_dataset_i64(f, "/observables/T/step", {0, 10});
  H5Fclose(f);

  gx::Trajectory tr = gx::read_h5md(p);
  ASSERT_EQ(tr.frames.size(), 2u);
  const gx::Packing& q = tr.frames[1];
  ASSERT_EQ(q.size(), 2u);
  // Converted to metres; tolerance: one rounding of the product (relative 2^-52).
  EXPECT_NEAR(q.position[0].x(), 1.5e-9, 1e-24);
  EXPECT_NEAR(q.position[1].z(), 6.5e-9, 1e-24);
  EXPECT_NEAR(q.radius[0], 0.5e-9, 1e-24);
  EXPECT_NEAR(q.time, 2e-12, 1e-27);
  EXPECT_EQ(q.step, 10);
  EXPECT_EQ(q.id, (std::vector<int64_t>{0, 1}));  // no id dataset: indices
  EXPECT_EQ(q.container.kind, gx::Container::Kind::box);
  EXPECT_NEAR(q.container.box.hi.y(), 20e-9, 1e-23);
  EXPECT_EQ(q.container.box.periodic, (std::array<bool, 3>{true, false, false}));
  EXPECT_EQ(q.observables.at("T"), 301.0);
  EXPECT_EQ(q.length_unit, "nm");
  EXPECT_FALSE(q.has_velocity());
}

// Writes `tr` and the expected values, runs tests/io/check_h5md_python.py on them.
void check_with_python(const std::string& p, const std::string& expected, const gx::Trajectory& tr) {
  gx::write_h5md(p, tr);
  const std::size_t n = tr.frames[0].size(), t = tr.frames.size();
  {
    std::ofstream out(expected);
    out.precision(17);
    for (std::size_t k = 0; k < t; ++k) {
      const gx::Packing& f = tr.frames[k];
      for (std::size_t i = 0; i < n; ++i) {
        out << k << ' ' << f.id[i] << ' ' << f.position[i].x() << ' ' << f.position[i].y() << ' '
            << f.position[i].z();
        if (f.has_velocity()) out << ' ' << f.velocity[i].x() << ' ' << f.velocity[i].y() << ' ' << f.velocity[i].z();
        out << '\n';
      }
      if (f.container.kind == gx::Container::Kind::box) {
        gx::Vec3 e = f.container.box.edges();
        out << "box " << k << ' ' << e.x() << ' ' << e.y() << ' ' << e.z() << '\n';
      }
    }
  }
  const std::string cmd = std::string("/usr/bin/python3 ") + GX_SOURCE_DIR + "/tests/io/check_h5md_python.py '" + p +
                          "' " + std::to_string(n) + " " + std::to_string(t) + " '" + expected + "' 2>&1";
  std::string output;
  FILE* pipe = ::popen(cmd.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  char buf[512];
  while (std::fgets(buf, sizeof buf, pipe)) output += buf;
  int rc = ::pclose(pipe);
  EXPECT_EQ(rc, 0) << output;
  EXPECT_NE(output.find("check_h5md_python: OK"), std::string::npos) << output;
}

TEST_F(H5mdTest, OpensInH5pyAndMDAnalysis) {
  if (::access("/usr/bin/python3", X_OK) != 0) GTEST_SKIP() << "/usr/bin/python3 not available";
  // sim.h5-like: periodic box, velocities, several frames.
  check_with_python(file("sim.h5"), file("sim.txt"), make_trajectory(9, 4, true, gx::Container::Kind::box));
  // exp.h5-like: one frame, cylinder (no box edges), no velocities.
  check_with_python(file("exp.h5"), file("exp.txt"), make_trajectory(6, 1, false));
}
