// gx-study run's engine: Snakemake (Debian's snakemake 7) over the shipped workflow/Snakefile; no
// scheduler of our own. Locally Snakemake runs up to `cores` cores of jobs at once (a run of T
// threads takes T). With Slurm every job is an `sbatch` job through Snakemake's generic cluster
// executor, which needs no Slurm accounting (its built-in --slurm executor needs sacct/slurmdbd):
//   sbatch --parsable --job-name=gx-study --cpus-per-task={threads} --mem={resources.mem_mb}
//          --time={resources.runtime} (or --time T) [--partition P] [--account A]
//          --output=slurm/%j.log
// with workflow/slurm_status.sh as --cluster-status (squeue, then scontrol) and scancel as
// --cluster-cancel; the per-frame analysis and the attach step of one run share one Slurm job
// (Snakemake group "frames"), given --cores = the study's largest thread count so that its frames
// run that many at a time instead of asking Slurm for one core per frame. Always:
// --rerun-triggers mtime input (outputs are keyed by protocol hashes, so a changed workflow
// script or parameter never redoes finished runs; "input": a new run changes the report's input
// set, which Snakemake 7.21 does not see through the vibrate checkpoint with mtime alone) and
// --rerun-incomplete.
#pragma once
#include <string>
#include <vector>

namespace gx::study {

struct EngineOptions {
  int jobs = 1;           // local: cores; Slurm: jobs queued at once
  int job_cores = 1;      // Slurm: the cores of the largest job (the study's most threads); a group
                          // job (a run's frames) runs that many frames at once, the rest in series
  bool slurm = false;
  std::string partition, account, time;  // time: sbatch --time for every job, else each job's estimate
  bool dry_run = false;
  bool keep_going = true;  // one failed run does not stop the others
  bool quiet = false;
  std::string snakemake = "snakemake";  // executable
  std::string configfile = "study.json";  // the plan, in the study folder
  std::vector<std::string> extra;       // passed through to Snakemake
};

// The directory of the shipped workflow: $GX_WORKFLOW_DIR, else ../share/granxtal/workflow beside
// the running executable, else the source tree's workflow/. Error when none holds a Snakefile.
std::string workflow_dir(const std::string& exe_dir);

std::vector<std::string> snakemake_command(const std::string& study_dir, const std::string& workflow,
                                           const EngineOptions& o);
// Runs the command and returns its exit status (127 when it cannot be started). SIGINT and
// SIGTERM reach Snakemake (same process group), which stops its jobs; demsim jobs then write
// their checkpoints.
int run_command(const std::vector<std::string>& argv);

}  // namespace gx::study
