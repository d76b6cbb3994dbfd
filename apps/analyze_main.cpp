// analyze INPUT [-o OUT.h5] [--csv per_particle.csv] [--json summary.json] [--frame K|all|last]
// Every order metric of the seed paper for any importable packing file (H5, XYZ, LAMMPS/LIGGGHTS
// dump, CSV), through the shared back-end (gx::ana::OrderAnalysis + Voronoi + packing fraction).
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <memory>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <omp.h>
#include <string>
#include <vector>

#include "gx/atomic_file.hpp"
#include "gx/cli_main.hpp"
#include "gx/errors.hpp"
#include "gx/formats.hpp"
#include "gx/output_policy.hpp"
#include "gx/h5md.hpp"
#include "gx/version.hpp"
#include "gx/ana/order_analysis.hpp"
#include "gx/ana/packing_fraction.hpp"
#include "gx/ana/voronoi.hpp"

namespace {

// NaN is not JSON: write null.
nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

std::vector<std::size_t> select_frames(const std::string& spec, std::size_t n_frames, bool default_all) {
  std::vector<std::size_t> out;
  std::string s = spec.empty() ? (default_all ? "all" : "last") : spec;
  if (s == "all") {
    for (std::size_t i = 0; i < n_frames; ++i) out.push_back(i);
  } else if (s == "last") {
    out.push_back(n_frames - 1);
  } else {
    long k = 0;
    try {
      std::size_t pos = 0;
      k = std::stol(s, &pos);
      if (pos != s.size()) throw std::invalid_argument(s);
    } catch (const std::exception&) {
      throw gx::UsageError("--frame must be an index, 'last' or 'all', not '" + s + "'");
    }
    if (k < 0) k += static_cast<long>(n_frames);  // -1 = last
    if (k < 0 || static_cast<std::size_t>(k) >= n_frames)
      throw gx::UsageError("--frame " + s + " is out of range: the input has " + std::to_string(n_frames) + " frame(s)");
    out.push_back(static_cast<std::size_t>(k));
  }
  return out;
}

nlohmann::json summarise(const gx::Packing& p, const gx::ana::OrderResult& r, const gx::ana::VoronoiCells* vor,
                         const gx::ana::PackingFractionResult& pf) {
  nlohmann::json j;
  j["step"] = p.step;
  j["time"] = p.time;
  j["N"] = p.size();
  j["N_included"] = r.n_included;
  j["F6"] = num(r.F6);
  j["F6_region"] = {{"CW", num(r.F6_cw)}, {"BW", num(r.F6_bw)}, {"core", num(r.F6_core)},
                    {"top", num(r.F6_top)}, {"interior", num(r.F6_interior)}};
  j["region_counts"] = {{"CW", r.n_cw}, {"BW", r.n_bw}, {"core", r.n_core}, {"top", r.n_top},
                        {"CW_and_BW", r.n_cw_and_bw}, {"interior", r.n_interior}};
  std::map<std::string, std::size_t> counts;
  for (int c = 0; c <= 6; ++c) counts[gx::ana::structure_class_name(c)] = 0;
  std::map<std::string, std::size_t> fig6;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (!r.included[i]) continue;
    counts[gx::ana::structure_class_name(r.structure_class[i])]++;
    if (r.fig6_class[i] != gx::ana::kClassOther) fig6[gx::ana::structure_class_name(r.fig6_class[i])]++;
  }
  nlohmann::json fr = nlohmann::json::object();
  for (auto& [name, c] : counts) fr[name] = r.n_included ? double(c) / double(r.n_included) : 0.0;
  j["class_fractions"] = fr;
  nlohmann::json f6j = nlohmann::json::object();
  for (auto& [name, c] : fig6) f6j[name] = r.n_included ? double(c) / double(r.n_included) : 0.0;
  j["fig6_fractions"] = f6j;
  double s6_mean = 0, q6_mean = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    if (r.included[i]) s6_mean += r.s6[i], q6_mean += r.q6[i];
  j["mean_S6"] = num(r.n_included ? s6_mean / r.n_included : NAN);
  j["mean_Q6"] = num(r.n_included ? q6_mean / r.n_included : NAN);
  if (!r.gt.empty()) {
    j["GT"] = {{"mean", num(r.gt_mean)}, {"highly_crystallised", num(r.gt_highly_crystallised)},
               {"moderately_ordered", num(r.gt_moderately_ordered)}, {"liquid_like", num(r.gt_liquid_like)}};
  }
  j["packing_fraction"] = num(pf.phi);
  j["packing_fraction_core"] = num(pf.phi_core);
  j["bed_height"] = num(pf.bed_height);
  j["bed_height_estimated"] = pf.bed_height_estimated;
  if (vor) {
    double sum = 0;
    std::size_t n = 0;
    for (std::size_t i = 0; i < p.size(); ++i)
      if (r.included[i] && std::isfinite(vor->packing_fraction()[i])) sum += vor->packing_fraction()[i], ++n;
    j["voronoi"] = {{"mean_phi", num(n ? sum / n : NAN)},
                    {"cells_ok", vor->count(gx::ana::CellStatus::ok)},
                    {"cells_estimated_boundary", vor->count(gx::ana::CellStatus::estimated_boundary)},
                    {"cells_cut_unknown", vor->count(gx::ana::CellStatus::cut_unknown)},
                    {"cells_failed", vor->count(gx::ana::CellStatus::failed)}};
  }
  return j;
}

}  // namespace

int main(int argc, char** argv) {
  gx::reuse_freed_memory();  // metric phases reuse pages (cli_main.hpp)
  return gx::run_main("analyze", [&]() -> int {
    CLI::App app{"analyze: the seed paper's order metrics for any packing file (granxtal " + std::string(gx::version()) + ")"};
    std::vector<std::string> inputs;
    std::string out_h5, csv, json_path, frame_spec, unit = "m", gt_ensemble = "self";
    double radius = 0, cyl_radius = 0;
    gx::ana::OrderOptions opt;
    bool no_voronoi = false, timing = false;
    gx::CommonOptions common;
    app.add_option("INPUT", inputs, "packing file: .h5 (exp/sim), .xyz, LAMMPS/LIGGGHTS dump, .csv; or the dump "
                   "files of one run (a quoted pattern 'dump.*' or the shell's list)")->required();
    app.add_option("-o,--output", out_h5, "write the frames with all per-particle metrics to this .h5");
    app.add_option("--csv", csv, "per-particle CSV: id,x,y,z,r[,vx,vy,vz][,flags], then the metrics under their .h5 names "
                   "(q4 q6 w4 w6 s6 f6 gt phi_voronoi ... class fig6_class region); lengths in --unit");
    app.add_option("--json", json_path, "summary JSON (F6, per-region F6, class fractions, packing fraction, N)");
    app.add_option("--frame", frame_spec, "frame index (negative from the end), 'last' or 'all' "
                   "(default: all for -o, last for --csv/--json)");
    app.add_option("--unit", unit, "length unit of text inputs: m, mm, um, cm, 1")->capture_default_str();
    app.add_option("--radius", radius, "particle radius for inputs without one (in --unit)");
    app.add_option("--cylinder-radius", cyl_radius, "container radius for text inputs without a container (in --unit)");
    app.add_option("--f6-threshold", opt.f6_threshold, "CosSimi threshold of f6 (strict)")->capture_default_str();
    app.add_option("--layer-gap", opt.layer_gap_diameters, "region layer test: wall gap below this many d")->capture_default_str();
    app.add_option("--gt-ensemble", gt_ensemble, "granular-temperature ensemble: self (i + N12, n = 13) or neighbours (N12, n = 12)")
        ->check(CLI::IsMember({"self", "neighbours"}))->capture_default_str();
    app.add_flag("--no-voronoi", no_voronoi, "skip the Voronoi cells");
    gx::add_common_options(app, "analyze", common, true, "analyze exp.h5 --json summary.json --csv metrics.csv");
    app.add_flag("--timing", timing, "print wall-clock seconds of reading, metrics and Voronoi on stderr");
    if (!gx::parse_or_help(app, argc, argv)) return gx::kExitOk;  // --help; parse errors: exit 2
    gx::check_outputs({inputs, {out_h5, csv, json_path}, {}});
    const std::string input = inputs.size() == 1 ? inputs.front()
                                                 : inputs.front() + " (and " + std::to_string(inputs.size() - 1) + " more)";
    if (common.threads > 0) omp_set_num_threads(common.threads);
    const bool quiet = common.quiet;
    opt.gt_include_self = gt_ensemble == "self";
    if (out_h5.empty() && csv.empty() && json_path.empty()) json_path = "-";  // summary to stdout

    gx::ReadOptions ro;
    ro.length_unit = unit;
    ro.default_radius = radius;
    ro.cylinder_radius = cyl_radius;
    double t0 = omp_get_wtime();
    gx::Trajectory traj = gx::read_any(inputs, ro);
    double t_read = omp_get_wtime() - t0, t_metrics = 0, t_voronoi = 0;
    if (traj.frames.empty()) throw gx::InputError(input, "no frames");

    std::vector<std::size_t> frames = select_frames(frame_spec, traj.frames.size(), !out_h5.empty());
    std::vector<std::size_t> table_frames = frame_spec.empty() ? std::vector<std::size_t>{traj.frames.size() - 1} : frames;
    if (table_frames.size() > 1 && !csv.empty())
      table_frames = {frames.back()};  // one CSV table: the last selected frame

    gx::ana::OrderAnalysis order(opt);
    gx::Trajectory out;
    out.parameters = traj.parameters;
    out.parameters["analyze.command_line"] = gx::command_line(argc, argv);
    nlohmann::json summary;
    summary["schema_version"] = 1;
    summary["input"] = input;
    summary["granxtal_version"] = gx::version();
    summary["frames"] = nlohmann::json::array();
    std::size_t done = 0;
    for (std::size_t fi : frames) {
      gx::Packing& p = traj.frames[fi];
      double tm = omp_get_wtime();
      order.compute(p);
      order.attach_to(p);
      t_metrics += omp_get_wtime() - tm;
      // Without a container there is no container volume: the global packing fraction is NaN
      // (reported as null), never invented.
      gx::ana::PackingFraction pf;
      if (p.container.kind != gx::Container::Kind::none) pf.compute(p.position, p.radius, p.container);
      p.observables["packing_fraction"] = pf.result().phi;
      // Without a container the outer cells reach an unknown boundary: their status says so and
      // their volume is NaN, never invented.
      std::unique_ptr<gx::ana::VoronoiCells> vor;
      if (!no_voronoi) {
        double tv = omp_get_wtime();
        vor = std::make_unique<gx::ana::VoronoiCells>();
        vor->compute(p.position, p.radius, p.container);
        p.fields["phi_voronoi"] = vor->packing_fraction();
        t_voronoi += omp_get_wtime() - tv;
      }
      bool tabulate = std::find(table_frames.begin(), table_frames.end(), fi) != table_frames.end();
      nlohmann::json fs = summarise(p, order.result(), vor.get(), pf.result());
      fs["frame"] = fi;
      if (tabulate || frames.size() <= 1000) summary["frames"].push_back(fs);
      if (tabulate && !csv.empty()) gx::write_centres_csv(csv, p, gx::metres_per_unit(unit));
      if (!out_h5.empty()) out.frames.push_back(p);
      ++done;
      if (!quiet && frames.size() > 1)
        std::fprintf(stderr, "\ranalyze: frame %zu/%zu  F6 = %.4f", done, frames.size(), order.result().F6);
    }
    if (!quiet && frames.size() > 1) std::fprintf(stderr, "\n");
    if (timing)
      std::fprintf(stderr, "analyze: timing N=%zu frames=%zu threads=%d read %.3f s metrics %.3f s voronoi %.3f s\n",
                   traj.frames[0].size(), frames.size(), omp_get_max_threads(), t_read, t_metrics, t_voronoi);
    // The summary's top level is the table frame (the last selected one), for quick reading.
    for (auto& fs : summary["frames"])
      if (fs["frame"] == table_frames.back()) summary["summary"] = fs;
    if (!out_h5.empty()) {
      for (auto& f : out.frames) {
        f.provenance.tool = "analyze";
        f.provenance.version = gx::version();
        f.provenance.command_line = gx::command_line(argc, argv);
        f.provenance.input_path = input;
        f.provenance.created = gx::utc_now_iso8601();
      }
      gx::write_h5md(out_h5, out);
    }
    if (!json_path.empty()) {
      gx::write_whole_file(json_path, summary.dump(2) + "\n");
    }
    return 0;
  });
}
