// The Snakemake command line gx-study runs (snakemake.hpp): local and Slurm forms, the options
// that always go with it, and the refusal of Slurm values that would break its shell command.
#include <gtest/gtest.h>

#include <algorithm>

#include "gx/errors.hpp"
#include "gx/study/snakemake.hpp"

using gx::study::EngineOptions;
using gx::study::snakemake_command;

namespace {
bool has(const std::vector<std::string>& a, const std::string& x) { return std::find(a.begin(), a.end(), x) != a.end(); }
std::string after(const std::vector<std::string>& a, const std::string& x) {
  const auto it = std::find(a.begin(), a.end(), x);
  return it == a.end() || it + 1 == a.end() ? "" : *(it + 1);
}
}  // namespace

TEST(Snakemake, LocalRunUsesCoresAndTheHashSafeTriggers) {
  EngineOptions o;
  o.jobs = 3;
  const auto a = snakemake_command("/s", "/wf", o);
  EXPECT_EQ(a.front(), "snakemake");
  EXPECT_EQ(after(a, "--snakefile"), "/wf/Snakefile");
  EXPECT_EQ(after(a, "--directory"), "/s");
  EXPECT_EQ(after(a, "--configfile"), "/s/study.json");
  EXPECT_EQ(after(a, "--cores"), "3");
  EXPECT_EQ(after(a, "--rerun-triggers"), "mtime");
  EXPECT_TRUE(has(a, "input"));
  EXPECT_TRUE(has(a, "--rerun-incomplete"));
  EXPECT_TRUE(has(a, "--keep-going"));
  EXPECT_FALSE(has(a, "--cluster"));
}

TEST(Snakemake, SlurmRunSubmitsThroughSbatchWithTheJobsResources) {
  EngineOptions o;
  o.slurm = true;
  o.jobs = 24;
  o.job_cores = 2;
  o.partition = "compute";
  o.account = "gran_01";
  const auto a = snakemake_command("/s", "/w f", o);
  const std::string sbatch = after(a, "--cluster");
  EXPECT_NE(sbatch.find("sbatch --parsable"), std::string::npos);
  EXPECT_NE(sbatch.find("--cpus-per-task={threads}"), std::string::npos);
  EXPECT_NE(sbatch.find("--mem={resources.mem_mb}"), std::string::npos);
  EXPECT_NE(sbatch.find("--time={resources.runtime}"), std::string::npos);
  EXPECT_NE(sbatch.find("--partition=compute"), std::string::npos);
  EXPECT_NE(sbatch.find("--account=gran_01"), std::string::npos);
  EXPECT_EQ(after(a, "--cluster-status"), "'/w f/slurm_status.sh'");  // run through a shell: quoted
  EXPECT_EQ(after(a, "--cluster-cancel"), "scancel");
  EXPECT_EQ(after(a, "--cores"), "2");  // a group job (a run's frames) runs 2 frames at a time
  EXPECT_EQ(after(a, "--jobs"), "24");
  o.time = "02:00:00";
  EXPECT_NE(after(snakemake_command("/s", "/w", o), "--cluster").find("--time=02:00:00"), std::string::npos);
  for (const char* bad : {"a;rm -rf /", "p q", "{x}", "$(id)"}) {
    o.partition = bad;
    EXPECT_THROW(snakemake_command("/s", "/w", o), gx::UsageError) << bad;
  }
}

TEST(Snakemake, MissingExecutableIs127) {
  EXPECT_EQ(gx::study::run_command({"/nonexistent/snakemake"}), 127);
  EXPECT_EQ(gx::study::run_command({"/bin/sh", "-c", "exit 5"}), 5);
}
