// compare: an XCT packing and a DEM trajectory side by side at the same overall order F6.
//   compare --exp EXP --sim SIM -o OUT [--pick first|nearest|all] [--match-region none|cw|bw|core]
//           [--stage vibrating|relaxed|any] [--vibration-start STEP|TIMEs] [--allow-outside] [--bootstrap B] [--palette default|paper|cb] [--no-figures]
//           [--threads N] [--seed S] [--units-d] [--frequency HZ] [--length-unit U]
// Exit codes: 0 ok, 2 usage, 3 bad input, 4 no match (F6_exp not crossed in the chosen stage).
// OUT is written atomically as a whole: everything goes into a temporary folder beside OUT, which
// is renamed onto OUT at the end (an existing OUT is replaced only then); a failed run leaves OUT
// untouched and removes the temporary folder.
// Hidden: --make-synthetic PATH [--frames T] [--particles N] [--seed S] writes a synthetic
// jittered-FCC trajectory (gx/cmp/synthetic.hpp) for tests and bench/compare_perf.sh; with
// --synthetic-exp K one frame at frame K's noise level, independent noise (a known answer).
#include <omp.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <iostream>

#include "gx/atomic_file.hpp"
#include "gx/cli_main.hpp"
#include "gx/cmp/compare_run.hpp"
#include "gx/cmp/figures.hpp"
#include "gx/cmp/inputs.hpp"
#include "gx/cmp/multi_report.hpp"
#include "gx/cmp/report.hpp"
#include "gx/cmp/side_metrics.hpp"
#include "gx/cmp/synthetic.hpp"
#include "gx/errors.hpp"
#include "gx/formats.hpp"
#include "gx/output_policy.hpp"
#include "gx/h5md.hpp"

namespace fs = std::filesystem;

namespace {

double elapsed_s() {
  static const auto t0 = std::chrono::steady_clock::now();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

std::string at() {
  char buf[64];
  // Wall time and the process's CPU time (all threads): on a loaded machine the two differ.
  std::snprintf(buf, sizeof buf, "[%.1f s wall, %.1f s cpu] ", elapsed_s(),
                static_cast<double>(std::clock()) / CLOCKS_PER_SEC);
  return buf;
}

// Temporary output folder that removes itself unless committed.
class TempDir {
 public:
  explicit TempDir(const fs::path& final_dir) : final_(final_dir) {
    // "out/" names the folder out: without the trailing separators its name is not empty.
    while (!final_.has_filename() && final_.has_parent_path() && final_ != final_.root_path())
      final_ = final_.parent_path();
    fs::path parent = final_.parent_path();
    if (parent.empty()) parent = ".";
    if (!fs::is_directory(parent)) throw gx::UsageError("output folder's parent does not exist: " + parent.string());
    temp_ = parent / (final_.filename().string() + ".tmp." + std::to_string(::getpid()));
    fs::remove_all(temp_);
    fs::create_directory(temp_);
  }
  ~TempDir() {
    std::error_code ec;
    if (!committed_) fs::remove_all(temp_, ec);
  }
  const fs::path& path() const { return temp_; }
  void commit() {
    std::error_code ec;
    fs::path old;
    if (fs::exists(final_)) {
      if (!fs::is_directory(final_)) throw gx::UsageError("output exists and is not a folder: " + final_.string());
      old = final_.parent_path() / (final_.filename().string() + ".old." + std::to_string(::getpid()));
      fs::rename(final_, old);
    }
    fs::rename(temp_, final_);
    committed_ = true;
    if (!old.empty()) fs::remove_all(old, ec);
  }

 private:
  fs::path final_, temp_;
  bool committed_ = false;
};


// Everything a comparison run needs besides its inputs.
struct Run {
  gx::cmp::CompareOptions co;
  gx::cmp::FigureOptions fo;
  gx::cmp::SideOptions so;
  bool quiet = false;
  std::string command_line, out_dir, json;
};

gx::cmp::ReportContext report_context(const Run& run) {
  gx::cmp::ReportContext ctx;
  ctx.command_line = run.command_line;
  ctx.created = gx::utc_now_iso8601();
  ctx.palette = run.fo.palette;
  return ctx;
}

// The committed folder's report.json, also to --json (- for stdout).
void copy_json(const Run& run) {
  if (run.json.empty()) return;
  std::ifstream in(fs::path(run.out_dir) / "report.json", std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  gx::write_whole_file(run.json, text.str());
}

std::string joined(const std::vector<std::string>& paths) {
  return paths.size() == 1 ? paths.front() : paths.front() + " (and " + std::to_string(paths.size() - 1) + " more)";
}

// One experiment, one simulation: the matched figure pairs and the report.
int run_single(const Run& run, const std::string& exp_path, const std::vector<std::string>& sim_paths) {
  if (!run.quiet) std::cerr << "compare: " << at() << "reading the experiment " << exp_path << "\n";
  gx::cmp::SideLoader exp(run.so);
  exp.load(exp_path);
  if (!run.quiet) std::cerr << "compare: " << at() << "reading the simulation " << joined(sim_paths) << "\n";
  gx::cmp::SideLoader sim(run.so);
  sim.load(sim_paths);
  if (!run.quiet) std::cerr << "compare: " << at() << "matching and distances (" << sim.frames().size() << " frames)\n";
  gx::cmp::CompareRun cr(run.co);
  gx::throw_if_interrupted();
  cr.compute(exp, sim);
  gx::throw_if_interrupted();
  const gx::cmp::CompareResult& r = cr.result();

  TempDir tmp{fs::path(run.out_dir)};
  if (!run.quiet) std::cerr << "compare: " << at() << "figures\n";
  gx::cmp::FigureWriter fw(run.fo);
  fw.write(r, exp, sim, tmp.path().string());
  gx::cmp::ReportContext ctx = report_context(run);
  ctx.warnings = r.warnings;
  for (const auto& w : fw.warnings()) ctx.warnings.push_back(w);
  if (!run.quiet) std::cerr << "compare: " << at() << "reports\n";
  gx::throw_if_interrupted();
  gx::cmp::write_reports(r, fw.figures(), ctx, tmp.path().string());
  gx::throw_if_interrupted();
  tmp.commit();
  copy_json(run);
  if (!run.quiet) std::cerr << "compare: " << at() << "done\n";
  for (const auto& w : ctx.warnings) std::cerr << "compare: warning: " << w << "\n";
  std::cout << gx::cmp::summary_text(r) << "report: " << (fs::path(run.out_dir) / "report.md").string() << "\n";
  return gx::kExitOk;
}

// Several experiments or simulations: every pair, a ranking per experiment, the Fig. 9/10 panels.
// Pairs without a match are reported; the exit code is then 4 unless --allow-outside.
int run_multi(const Run& run, const gx::cmp::CompareInputs& in) {
  std::vector<gx::cmp::SideLoader> exps(in.exps.size(), gx::cmp::SideLoader(run.so));
  std::vector<gx::cmp::SideLoader> sims(in.sims.size(), gx::cmp::SideLoader(run.so));
  std::vector<const gx::cmp::SideLoader*> pe, ps;
  for (std::size_t i = 0; i < exps.size(); ++i) {
    if (!run.quiet) std::cerr << "compare: " << at() << "reading experiment " << in.exps[i] << "\n";
    exps[i].load(in.exps[i]);
    pe.push_back(&exps[i]);
    gx::throw_if_interrupted();
  }
  for (std::size_t i = 0; i < sims.size(); ++i) {
    if (!run.quiet) std::cerr << "compare: " << at() << "reading simulation " << joined(in.sims[i]) << "\n";
    sims[i].load(in.sims[i]);
    ps.push_back(&sims[i]);
    gx::throw_if_interrupted();
  }
  gx::cmp::MultiCompare mc(run.co);
  mc.compute(pe, ps, run.quiet ? nullptr : &std::cerr);
  gx::throw_if_interrupted();
  TempDir tmp{fs::path(run.out_dir)};
  if (!run.quiet) std::cerr << "compare: " << at() << "figures and reports\n";
  gx::cmp::ReportContext ctx = report_context(run);
  gx::cmp::write_multi_outputs(mc, pe, ps, run.fo, ctx, tmp.path().string());
  gx::throw_if_interrupted();
  tmp.commit();
  copy_json(run);
  if (!run.quiet) std::cerr << "compare: " << at() << "done\n";
  std::cout << gx::cmp::multi_summary_text(mc, pe, ps) << "report: " << (fs::path(run.out_dir) / "report.md").string() << "\n";
  for (const auto& p : mc.pairs())
    if (!p.matched) std::cerr << "compare: no match: " << p.no_match_reason << "\n";
  return mc.all_matched() || run.co.allow_outside ? gx::kExitOk : gx::kExitNoMatch;
}

}  // namespace

int main(int argc, char** argv) {
  gx::reuse_freed_memory();  // metric phases reuse pages (cli_main.hpp)
  return gx::run_main("compare", [&]() -> int {
    CLI::App app{"Compare an XCT packing with a DEM trajectory at equal F6 (distances, figures, report)"};
    std::string out_dir, pick = "first", region = "none", palette = "default", length_unit = "m";
    std::string stage = "vibrating", vibration_start;
    int bootstrap = 200, noise_splits = 10, permutations = 200;
    std::vector<std::string> exp_args;
    std::vector<std::vector<std::string>> sim_groups;  // one inner list per --sim
    std::string json;
    gx::CommonOptions common;
    uint64_t seed = 20240611;
    bool allow_outside = false, no_figures = false, units_d = false, force = false;
    double frequency = 0.0, timestep = 0.0;
    std::string synth_path;
    std::size_t synth_frames = 200, synth_particles = 5000;
    long synth_exp = -1;
    app.add_option("--exp", exp_args, "experiment: exp.h5 (one frame) or an importable file (dump, xyz, csv); "
                   "repeat it, or give a quoted pattern, for several");
    app.add_option("--sim", sim_groups, "simulation: sim.h5 (T frames), an importable file, a quoted dump pattern "
                   "('dump.vib.*') or the dump files of one run; repeat it, or give a pattern of .h5 files, for several")
        ->allow_extra_args(false);
    app.add_option("-o,--output", out_dir, "output folder (written atomically)");
    gx::add_hidden_alias(app, "--out", out_dir);
    app.add_option("--json", json, "also write report.json here (- for stdout)");
    app.add_option("--pick", pick, "which crossing of F6_exp: first | nearest | all")->capture_default_str();
    app.add_option("--match-region", region, "also match by region F6: none | cw | bw | core")->capture_default_str();
    app.add_option("--stage", stage, "frames where F6_exp is matched: vibrating | relaxed | any")->capture_default_str();
    app.add_option("--vibration-start", vibration_start, "for trajectories without stages (dumps): the step (integer) "
                   "or time (suffix s, e.g. 0.25s) at which the vibration starts");
    app.add_flag("--allow-outside", allow_outside, "F6_exp not crossed in the chosen stage: compare with its closest frame instead of exiting 4");
    app.add_option("--bootstrap", bootstrap, "bootstrap replicates B for the intervals (0: none)")->capture_default_str()->check(CLI::Range(0, 100000));
    app.add_option("--permutations", permutations, "permutations P of the tests of \"same distribution\" (0: none)")->capture_default_str()->check(CLI::Range(0, 100000));
    app.add_option("--noise-splits", noise_splits, "random half splits of the experiment for the noise floor")->capture_default_str()->check(CLI::Range(1, 10000));
    app.add_option("--palette", palette, "colours: default (colour-blind safe: viridis, Okabe-Ito classes) | paper (rainbow) | cb (default with an orange simulation)")->capture_default_str();
    app.add_flag("--no-figures", no_figures, "write figure data and scripts but do not run gnuplot");
    app.add_option("--seed", seed, "seed of the bootstrap, the noise floor and the subsampling")->capture_default_str();
    app.add_flag("--force", force, "compare an experiment and a simulation in different containers (shape, or radius > 2 % apart in units of d) or length units (then in units of d)");
    app.add_flag("--units-d", units_d, "compare sides whose length units or diameters disagree in units of d");
    app.add_option("--frequency", frequency, "vibration frequency in Hz for the period count (default: from the simulation's parameters)");
    app.add_option("--timestep", timestep, "simulation time step in s: time = step * DT (for dumps, which carry steps only)")->check(CLI::NonNegativeNumber);
    app.add_option("--unit", length_unit, "length unit of text inputs: m mm um cm 1 d")->capture_default_str();
    gx::add_hidden_alias(app, "--length-unit", length_unit);
    gx::add_common_options(app, "compare", common, true, "compare --exp exp.h5 --sim sim.h5 -o out/");
    app.add_option("--make-synthetic", synth_path, "")->group("");  // hidden: test/benchmark generator
    app.add_option("--frames", synth_frames, "")->group("");
    app.add_option("--particles", synth_particles, "")->group("");
    // With --make-synthetic: one frame, frame K's noise level drawn with independent noise.
    app.add_option("--synthetic-exp", synth_exp, "")->group("");
    if (!gx::parse_or_help(app, argc, argv)) return gx::kExitOk;  // --help; parse errors: exit 2
    if (common.threads > 0) omp_set_num_threads(common.threads);
    gx::catch_interrupts();  // Ctrl-C / SIGTERM: the output folder being built is removed

    if (!synth_path.empty()) {
      gx::cmp::SyntheticOptions so;
      so.frames = synth_frames;
      so.particles = synth_particles;
      so.seed = seed;
      gx::Trajectory t;
      if (synth_exp >= 0) {
        const auto k = static_cast<std::size_t>(synth_exp);
        t.frames.push_back(gx::cmp::make_synthetic_frame(so, k, gx::cmp::synthetic_sigma(so, k), seed + 1000003));
      } else {
        t = gx::cmp::make_synthetic_trajectory(so);
      }
      for (auto& f : t.frames) f.provenance.command_line = gx::command_line(argc, argv);
      gx::write_h5md(synth_path, t);
      std::cerr << "compare: wrote " << t.frames.size() << " synthetic frames of " << synth_particles << " particles to "
                << synth_path << "\n";
      return gx::kExitOk;
    }
    if (exp_args.empty() || sim_groups.empty() || out_dir.empty())
      throw gx::UsageError("--exp, --sim and -o are required");
    const gx::cmp::CompareInputs inputs = gx::cmp::group_inputs(exp_args, sim_groups);
    {
      gx::OutputCheck oc{inputs.exps, {json}, {out_dir}};
      for (const auto& g : inputs.sims) oc.inputs.insert(oc.inputs.end(), g.begin(), g.end());
      gx::check_outputs(oc);
    }

    gx::cmp::CompareOptions co;
    co.match.pick = gx::cmp::parse_pick(pick);
    co.match.frequency = frequency;
    co.match_region = gx::cmp::parse_match_region(region);
    co.stage = gx::cmp::parse_stage_choice(stage);
    if (!vibration_start.empty()) co.vibration_start = gx::cmp::parse_vibration_start(vibration_start);
    co.allow_outside = allow_outside;
    co.units_d = units_d;
    co.force = force;
    co.timestep = timestep;
    co.bootstrap.replicates = bootstrap;
    co.bootstrap.seed = seed;
    co.best_fit.replicates = bootstrap;
    co.best_fit.seed = seed + 11;
    co.permutation.permutations = permutations;
    co.per_frame_permutations = std::min(permutations, 100);  // per frame: p to 0.01 is enough
    co.permutation.seed = seed + 7;
    co.noise_splits = noise_splits;
    co.energy.seed = seed + 1;
    co.energy_per_frame.seed = seed + 2;
    co.energy_bootstrap.seed = seed + 3;
    gx::cmp::FigureOptions fo;
    fo.palette = gx::cmp::parse_palette(palette);
    fo.render = !no_figures;
    gx::metres_per_unit(length_unit);  // validates the unit (UsageError)

    gx::cmp::SideOptions so;
    so.length_unit = length_unit;
    elapsed_s();
    Run run{co, fo, so, common.quiet, gx::command_line(argc, argv), out_dir, json};
    if (inputs.exps.size() == 1 && inputs.sims.size() == 1) return run_single(run, inputs.exps.front(), inputs.sims.front());
    return run_multi(run, inputs);
  });
}
