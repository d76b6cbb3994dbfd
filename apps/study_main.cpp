// gx-study: the seed paper's study as one command, on Snakemake (docs/study.md).
//   gx-study run STUDY.toml -o DIR [--jobs N] [--slurm [--partition P --account A --time T]]
//   gx-study status DIR [--json]
//   gx-study report DIR -o REPORT [--exp exp.h5]
//   gx-study attach demsim.h5 FRAME.h5... -o sim.h5     (a workflow step)
#include <CLI/CLI.hpp>

#include <filesystem>
#include <iostream>
#include <unistd.h>

#include "gx/ana/order_analysis.hpp"
#include "gx/atomic_file.hpp"
#include "gx/cli_main.hpp"
#include "gx/errors.hpp"
#include "gx/h5md.hpp"
#include "gx/output_policy.hpp"
#include "gx/study/frame_merge.hpp"
#include "gx/study/run_status.hpp"
#include "gx/study/snakemake.hpp"
#include "gx/study/study_plan.hpp"
#include "gx/study/study_report.hpp"
#include "gx/study/study_spec.hpp"

namespace {

std::string exe_dir() {
  std::error_code ec;
  const auto p = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::string(".") : p.parent_path().string();
}

int run_study(const std::string& file, const std::string& dir, const std::vector<std::string>& sets,
              gx::study::EngineOptions eng) {
  const gx::study::StudySpec spec = gx::study::load_study(file, sets);
  for (const auto& r : spec.runs) eng.job_cores = std::max(eng.job_cores, gx::study::estimate_resources(r.config).threads);
  for (const auto& b : spec.beds) eng.job_cores = std::max(eng.job_cores, gx::study::estimate_resources(b.config).threads);
  // Locally Snakemake would run a T-thread demsim on fewer cores than T, oversubscribing them.
  if (!eng.slurm && eng.jobs < eng.job_cores)
    throw gx::UsageError("--jobs " + std::to_string(eng.jobs) + " is below the study's " + std::to_string(eng.job_cores) +
                         " threads per run: give --jobs " + std::to_string(eng.job_cores) + " or more");
  // Another gx-study (Snakemake) working in this folder: its plan must not change under it.
  std::error_code ec;
  const auto locks = std::filesystem::path(dir) / ".snakemake" / "locks";
  if (!eng.dry_run && std::filesystem::exists(locks, ec) && !std::filesystem::is_empty(locks, ec))
    throw gx::UsageError(dir + " is in use by another gx-study run (Snakemake lock in " + locks.string() +
                         "; if no run is active: snakemake --unlock --directory " + dir + ")");
  eng.configfile = eng.dry_run ? "study.dry-run.json" : "study.json";
  gx::study::write_plan(spec, dir, exe_dir(), eng.configfile);
  if (eng.slurm) {
    std::filesystem::create_directories(std::filesystem::path(dir) / "slurm", ec);
    if (ec) throw gx::Error("cannot create " + dir + "/slurm: " + ec.message());
  }
  if (!eng.quiet)
    std::cerr << "gx-study: " << spec.name << ": " << spec.runs.size() << " runs from " << spec.beds.size()
              << " settled beds; plan in " << dir << "/study.json; " << (eng.slurm ? "Slurm" : "local") << ", "
              << eng.jobs << (eng.slurm ? " jobs at once" : " cores") << "\n";
  const auto cmd = gx::study::snakemake_command(dir, gx::study::workflow_dir(exe_dir()), eng);
  const int rc = gx::study::run_command(cmd);
  if (rc == 127) throw gx::Error("cannot start " + eng.snakemake + " (Debian package snakemake)");
  if (rc != 0)
    throw gx::Error("snakemake stopped with exit " + std::to_string(rc) + "; see `gx-study status " + dir +
                    "`; running the same command again resumes");
  if (!eng.quiet && !eng.dry_run) std::cerr << "gx-study: done; report: " << dir << "/report/index.html\n";
  return 0;
}

gx::study::ExperimentLine experiment_line(const std::string& path) {
  gx::study::ExperimentLine e;
  if (path.empty()) return e;
  gx::Packing p = gx::read_h5md_frame(path, 0);
  if (!p.observables.count("F6")) {
    gx::ana::OrderAnalysis oa;
    oa.compute(p);
    oa.attach_to(p);
  }
  e.present = true;
  e.F6 = p.observables.at("F6");
  char b[64];
  std::snprintf(b, sizeof b, " (F_6 = %.4f)", e.F6);
  e.label = "experiment " + std::filesystem::path(path).filename().string() + b;
  return e;
}

}  // namespace

int main(int argc, char** argv) {
  return gx::run_main("gx-study", [&]() -> int {
    CLI::App app{"gx-study: the seed paper's study (a matrix of demsim runs) on Snakemake, locally or on Slurm"};
    app.require_subcommand(1);
    gx::CommonOptions common;
    gx::add_common_options(app, "gx-study", common, false,
                           "gx-study run studies/mini.toml -o study/ --jobs 2 && gx-study report study/ -o report/");
    app.fallthrough();
    std::string file, dir, out, exp;
    std::vector<std::string> sets, frames;
    gx::study::EngineOptions eng;  // run's engine options, filled by the parser
    bool json = false, no_figures = false;
    auto* run = app.add_subcommand("run", "expand the study, then run it with Snakemake (resumes what was interrupted)");
    run->add_option("study", file, "study file (TOML, docs/study.md)")->required()->check(CLI::ExistingFile);
    run->add_option("-o,--output", dir, "study folder (created; reused by later runs)")->required();
    run->add_option("--set", sets, "override a [base] key: key=value (repeatable)");
    run->add_option("--jobs", eng.jobs, "local: cores in use at once; Slurm: jobs queued at once")->check(CLI::Range(1, 100000));
    run->add_flag("--slurm", eng.slurm, "submit every job to Slurm (sbatch)");
    run->add_option("--partition", eng.partition, "Slurm partition");
    run->add_option("--account", eng.account, "Slurm account");
    run->add_option("--time", eng.time, "Slurm time limit of every job (default: each job's estimate)");
    run->add_flag("--dry-run", eng.dry_run, "show what would run, run nothing");
    run->add_option("--snakemake", eng.snakemake, "the Snakemake executable")->capture_default_str();
    run->add_option("--snakemake-arg", eng.extra, "one more argument for Snakemake (repeatable)");
    auto* st = app.add_subcommand("status", "done / running / failed / to-do per run, with periods done");
    st->add_option("study_dir", dir, "study folder")->required();
    st->add_flag("--json", json, "print JSON instead of the table");
    auto* rep = app.add_subcommand("report", "the trajectory figures (paper Figs. 1-8) and index.html");
    rep->add_option("study_dir", dir, "study folder")->required();
    rep->add_option("-o,--output", out, "report folder (created)")->required();
    rep->add_option("--exp", exp, "an experiment (exp.h5): its F6 as a line in Fig. 8")->check(CLI::ExistingFile);
    rep->add_flag("--no-figures", no_figures, "write the data and scripts, do not run gnuplot");
    auto* att = app.add_subcommand("attach", "workflow step: sim.h5 from demsim.h5 and its analysed frames");
    att->add_option("demsim_h5", file, "the run's demsim output")->required()->check(CLI::ExistingFile);
    att->add_option("frames", frames, "analyze -o output of every frame, in frame order")->required();
    att->add_option("-o,--output", out, "sim.h5")->required();
    if (!gx::parse_or_help(app, argc, argv)) return gx::kExitOk;

    if (*run) {
      if (!eng.slurm && (!eng.partition.empty() || !eng.account.empty() || !eng.time.empty()))
        throw gx::UsageError("--partition, --account and --time need --slurm");
      eng.quiet = common.quiet;
      return run_study(file, dir, sets, eng);
    }
    if (*st) {
      gx::study::StudyStatus s;
      s.compute(dir);
      std::cout << (json ? s.to_json().dump(2) + "\n" : s.table());
      return 0;
    }
    if (*rep) {
      gx::check_outputs({{exp}, {}, {out}});
      gx::study::ReportOptions o;
      o.figures.render = !no_figures;
      o.figures.tool = "gx-study report";
      o.exp = experiment_line(exp);
      gx::study::StudyReport r(o);
      r.compute(dir, out);
      if (!common.quiet)
        std::cerr << "gx-study: report of " << r.runs_done() << "/" << r.runs_total() << " finished runs, "
                  << r.figures_rendered() << "/" << r.figures_total() << " figures rendered: " << out << "/index.html\n";
      return 0;
    }
    if (*att) {
      std::vector<std::string> ins = frames;
      ins.push_back(file);
      gx::check_outputs({ins, {out}, {}});
      gx::study::attach_frames(file, frames, out);
      return 0;
    }
    return 0;
  });
}
