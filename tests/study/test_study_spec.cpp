// Study files: expansion into runs and beds, protocol hashes, the shared-initial-state rule, and
// the errors of a bad study file (study_spec.hpp).
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>

#include "gx/errors.hpp"
#include "gx/sim/config.hpp"
#include "gx/study/study_spec.hpp"

namespace fs = std::filesystem;
using gx::study::load_study;

namespace {
std::string write_study(const std::string& name, const std::string& text) {
  const fs::path p = fs::temp_directory_path() / ("gx_study_" + name + ".toml");
  std::ofstream(p) << text;
  return p.string();
}
const char* kPaper = R"(
[study]
name = "t"
[base]
vibration.periods = 10
[axes]
preset = ["D30", "D40", "D50", "D60"]
vibration.amplitude_d = [0.1, 0.2]
material.friction = [0.0, 0.2, 0.5]
)";
}  // namespace

TEST(StudySpec, PaperMatrixHas24RunsFromFourBeds) {
  const auto s = load_study(write_study("paper", kPaper));
  EXPECT_EQ(s.runs.size(), 24u);
  EXPECT_EQ(s.beds.size(), 4u);  // amplitude and friction are vibration-stage keys
  std::set<std::string> hashes;
  for (const auto& r : s.runs) hashes.insert(r.hash);
  EXPECT_EQ(hashes.size(), 24u);
  // Every run of one preset starts from the same bed, and that bed is settled with the base
  // friction and no vibration.
  for (const auto& r : s.runs)
    for (const auto& q : s.runs)
      EXPECT_EQ(r.axis_value("preset") == q.axis_value("preset"), r.bed_hash == q.bed_hash);
  for (const auto& b : s.beds) {
    EXPECT_EQ(b.config.at("vibration.periods"), "0");
    EXPECT_EQ(b.config.at("material.friction"), "0.0");
  }
  // The preset sets the container of each run.
  for (const auto& r : s.runs)
    if (r.axis_value("preset") == "D60") EXPECT_EQ(r.config.at("container.diameter"), "0.059999999999999998");
}

TEST(StudySpec, HashesDependOnlyOnTheProtocol) {
  const auto a = load_study(write_study("a", kPaper));
  // Another study file with one more friction value: the 24 old runs keep their hashes.
  std::string more = kPaper;
  more.replace(more.find("[0.0, 0.2, 0.5]"), 15, "[0.0, 0.2, 0.5, 0.8]");
  const auto b = load_study(write_study("b", more));
  ASSERT_EQ(b.runs.size(), 32u);
  std::set<std::string> old;
  for (const auto& r : a.runs) old.insert(r.hash);
  int kept = 0;
  for (const auto& r : b.runs) kept += old.count(r.hash);
  EXPECT_EQ(kept, 24);
  // A changed base key changes every hash (a different protocol).
  const auto c = load_study(write_study("c", kPaper), {"lid.pressure=4"});
  for (const auto& r : c.runs) EXPECT_EQ(old.count(r.hash), 0u);
  // 0.1 and 0.10 are one number: same hash.
  std::string spelled = kPaper;
  spelled.replace(spelled.find("[0.1, 0.2]"), 10, "[0.10, 0.20]");
  const auto d = load_study(write_study("d", spelled));
  for (std::size_t i = 0; i < d.runs.size(); ++i) EXPECT_EQ(d.runs[i].hash, a.runs[i].hash);
}

TEST(StudySpec, StiffnessAxisGetsItsOwnBedsUnlessDeclaredVibrationStage) {
  const char* text = R"(
[axes]
material.stiffness_scale = [1, 0.01]
seed = [1, 2]
)";
  EXPECT_EQ(load_study(write_study("e", text)).beds.size(), 4u);
  const std::string shared = std::string("[study]\nvibration_stage_keys = [\"material.stiffness_scale\"]\n") + text;
  const auto s = load_study(write_study("f", shared));
  EXPECT_EQ(s.beds.size(), 2u);
  for (const auto& b : s.beds) EXPECT_EQ(b.config.at("material.stiffness_scale"), "1");
  const std::string own = std::string("[study]\nshared_initial_state = false\n") + text;
  EXPECT_EQ(load_study(write_study("g", own)).beds.size(), 4u);
}

TEST(StudySpec, BadFilesAreRefusedNamingTheFile) {
  auto refused = [](const std::string& name, const std::string& text, const std::string& needle) {
    const std::string path = write_study(name, text);
    try {
      load_study(path);
      ADD_FAILURE() << name << ": accepted";
    } catch (const gx::InputError& e) {
      EXPECT_EQ(e.file(), path);
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  refused("unknown_axis", "[axes]\nmaterial.frction = [0, 1]\n", "unknown key");
  refused("scalar_axis", "[axes]\nseed = 3\n", "non-empty array");
  refused("empty_axis", "[axes]\nseed = []\n", "non-empty array");
  refused("duplicate", "[axes]\nvibration.amplitude_d = [0.1, 0.10]\n", "twice");
  refused("conflict", "[base]\ncontainer.diameter = 0.02\n[axes]\npreset = [\"D30\", \"D40\"]\n", "preset");
  refused("bad_value", "[axes]\nmaterial.friction = [\"lots\"]\n", "material.friction");
  refused("bad_base", "[base]\nparticles.cont = 3\n", "unknown key");
  refused("bad_section", "[axis]\nseed = [1]\n", "unknown key");
  refused("bad_report", "[axes]\nseed = [1]\n[report]\ngeometry_axis = \"preset\"\n", "is not an axis");
  refused("syntax", "[axes\n", "line 1");
}

TEST(StudySpec, ShortestNumberRoundTrips) {
  EXPECT_EQ(gx::study::shortest_number(0.1), "0.1");
  EXPECT_EQ(gx::study::shortest_number(0.00023), "0.00023");
  EXPECT_EQ(gx::study::shortest_number(63e9), "63000000000");  // integral: an integer
  EXPECT_EQ(gx::study::shortest_number(1000.0), "1000");
  EXPECT_EQ(gx::study::shortest_number(6.3e-7), "6.3e-07");
  for (double v : {1.0 / 3.0, 2.0 / 7.0, 1e-300, 123456789.123})
    EXPECT_EQ(std::strtod(gx::study::shortest_number(v).c_str(), nullptr), v);
}

TEST(StudySpec, ProtocolFileReadsBackAsTheSameConfiguration) {
  const auto s = load_study(write_study("h", kPaper));
  for (const auto& r : {s.runs.front(), s.runs[5], s.runs.back()}) {
    const std::string path = write_study("protocol", gx::study::protocol_toml(r.config, "test"));
    gx::sim::Config c;
    c.load_toml(path);  // as demsim run PROTOCOL.toml reads it
    EXPECT_EQ(gx::study::config_hash(c.values()), gx::study::config_hash(r.config));
    EXPECT_EQ(c.get_string("preset"), r.axis_value("preset"));
  }
}
