// gx-study status from the files a study folder holds (run_status.hpp).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "gx/errors.hpp"
#include "gx/study/run_status.hpp"
#include "gx/study/study_plan.hpp"
#include "gx/study/study_spec.hpp"

namespace fs = std::filesystem;

TEST(RunStatus, StatesFromTheFilesOfEachRun) {
  const fs::path dir = fs::temp_directory_path() / "gx_status_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path toml = dir / "s.toml";
  std::ofstream(toml) << "[base]\nparticles.count = 50\ncontainer.diameter = 0.012\nvibration.periods = 40\n"
                         "[axes]\nmaterial.friction = [0, 0.1, 0.2, 0.3, 0.4]\n";
  const auto spec = gx::study::load_study(toml.string());
  gx::study::write_plan(spec, (dir / "study").string(), "/nowhere");
  auto run = [&](int i) { return dir / "study" / "runs" / spec.runs[i].hash; };
  std::ofstream(run(0) / "sim.h5") << "x";                                   // done
  std::ofstream(run(1) / "demsim.h5") << "x";                                // analysing
  std::ofstream(run(2) / "vibrate.log") << "demsim: vibrate periods 12/40  t=1\r"
                                           "demsim: vibrate periods 17/40  t=1\r";  // running
  std::ofstream(run(3) / "vibrate.log") << "demsim: vibrate periods 20/40\ndemsim: interrupted; x holds 3 frames\n";
  std::ofstream(run(3) / "demsim.h5.ckpt") << "x";                           // failed, resumable
  gx::study::StudyStatus st;
  st.compute((dir / "study").string());
  ASSERT_EQ(st.jobs().size(), 6u);  // one bed, five runs
  EXPECT_EQ(st.jobs()[0].kind, "bed");
  EXPECT_EQ(st.jobs()[1].state, "done");
  EXPECT_EQ(st.jobs()[2].state, "analysing");
  EXPECT_EQ(st.jobs()[3].state, "running");
  EXPECT_EQ(st.jobs()[3].periods_done, 17);
  EXPECT_EQ(st.jobs()[4].state, "failed");
  EXPECT_TRUE(st.jobs()[4].checkpoint);
  EXPECT_EQ(st.jobs()[4].periods_done, 20);
  EXPECT_EQ(st.jobs()[5].state, "to-do");
  EXPECT_EQ(st.count("run", "done"), 1u);
  EXPECT_NE(st.table().find("5 runs: 1 done, 1 analysing, 1 running, 1 failed, 1 to do"), std::string::npos) << st.table();
  // A log silent for longer than the stale time is a failure.
  gx::study::StudyStatus strict(-1);
  strict.compute((dir / "study").string());
  EXPECT_EQ(strict.jobs()[3].state, "failed");
  // The plan rewrites nothing that did not change (Snakemake compares modification times).
  const auto before = fs::last_write_time(run(0) / "protocol.toml");
  gx::study::write_plan(spec, (dir / "study").string(), "/nowhere");
  EXPECT_EQ(fs::last_write_time(run(0) / "protocol.toml"), before);
  EXPECT_THROW(st.compute(dir.string()), gx::InputError);  // no study.json
}
