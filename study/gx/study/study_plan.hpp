// The study folder gx-study runs in (docs/study.md "Layout"):
//   STUDY/study.json            the plan: every bed and run with its axes and resources; also
//                               Snakemake's --configfile (workflow/Snakefile reads it)
//   STUDY/study.toml            the study file as given
//   STUDY/beds/HASH/protocol.toml   the settling run of one bed   -> bed.h5
//   STUDY/runs/HASH/protocol.toml   one condition's vibration run -> demsim.h5, frames/, sim.h5
//   STUDY/runs/HASH/run.json        its axis values, label, bed and hash
// Files are rewritten only when their content changes: Snakemake compares modification times, and
// a finished run must never look out of date.
#pragma once
#include <nlohmann/json.hpp>
#include <string>

#include "gx/study/study_spec.hpp"

namespace gx::study {

// Slurm resources of one job, from the run's size (docs/study.md "Resources").
struct Resources {
  int threads = 1;
  int runtime_min = 10;  // wall-time request: twice the estimate at a conservative rate, >= 10
  int mem_mb = 512;
  long long periods = 0, count = 0;  // of the run (not resources; the plan records them)
};
// The estimate: N x (steps to settle + P x steps per period + steps to relax) particle-steps at
// 1.5e7 per thread and second (mu = 0) or 0.8e7 (mu > 0), below the rates measured for the
// 5000-sphere D30 bed (docs/benchmarks.md: 2.5-3.0e7 and 1.6e7 per thread).
Resources estimate_resources(const KeyValues& config);

nlohmann::json plan_json(const StudySpec& spec, const std::string& bin_dir);
// Writes the plan into dir (created when missing) as plan_file (a dry run writes its own, so that
// status and report keep the plan that ran). Throws gx::Error when a file cannot be written.
void write_plan(const StudySpec& spec, const std::string& dir, const std::string& bin_dir,
                const std::string& plan_file = "study.json");

}  // namespace gx::study
