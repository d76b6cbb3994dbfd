// xct2centroids: XCT volume of a bead packing -> every bead's centre and radius in the container
// frame (exp.h5, optional CSV, QA images). `xct2centroids merge A.h5 B.h5 ... -o exp.h5` joins the
// results of `--slab K/N` runs. The pipeline is gx/seg/seg_pipeline.hpp.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <sstream>

#include <unistd.h>

#include "gx/atomic_file.hpp"
#include "gx/cli_main.hpp"
#include "gx/errors.hpp"
#include "gx/formats.hpp"
#include "gx/output_policy.hpp"
#include "gx/h5md.hpp"
#include "gx/seg/qa_images.hpp"
#include "gx/seg/seg_pipeline.hpp"
#include "gx/seg/slabs.hpp"
#include "gx/seg/volume_io.hpp"
#include "gx/version.hpp"

namespace {

using namespace gx::seg;

double mm_per_unit(const std::string& u) {
  if (u == "mm") return 1.0;
  if (u == "um") return 1e-3;
  if (u == "cm") return 10.0;
  if (u == "m") return 1e3;
  if (u == "nm") return 1e-6;
  return 0.0;
}

std::string num(double x) {
  std::ostringstream s;
  s.precision(10);
  s << x;
  return s.str();
}

struct Output {
  std::string h5, csv, qa;
};

// Writes exp.h5 and the CSV; beads in full-scan voxel coordinates with flags assigned.
void write_outputs(const Output& o, const std::vector<Bead>& beads, const ContainerFit& cf, double diameter_vox,
                   double vs_mm, bool voxel_units, std::map<std::string, std::string> params, gx::Provenance prov) {
  // Packing in metres (mm inputs) or voxels (--unit voxel, stored unchanged).
  const double vs_m = voxel_units ? 1.0 : vs_mm * 1e-3;
  gx::Packing p = gx::seg::beads_to_packing(beads, cf, diameter_vox, vs_m);
  p.length_unit = voxel_units ? "1" : "mm";
  p.observables["voxel_size"] = vs_m;
  p.observables["container_radius"] = cf.r_inner * vs_m;
  p.observables["container_tilt_deg"] = std::acos(std::min(1.0, std::abs(cf.axis_dir.z()))) * 180 / M_PI;
  p.units["voxel_size"] = p.units["container_radius"] = "m";
  p.units["container_tilt_deg"] = "deg";
  // The container is seen up to the top of the field of view: that is the height on record.
  if (auto it = params.find("seg.volume.nz"); it != params.end() && std::abs(cf.axis_dir.z()) > 0.5) {
    const double top = (std::stod(it->second) - 0.5 - cf.axis_point.z()) / cf.axis_dir.normalized().z();
    p.container.cylinder.height = (top - cf.s_plate) * vs_m;
    params["seg.container.height_source"] = "top of the field of view (the container may be taller)";
  }
  p.provenance = prov;
  container_to_params(cf, params);
  gx::Trajectory t;
  t.frames.push_back(p);
  t.parameters = params;
  // CSV first, exp.h5 last: the same columns as every tool's CSV (id,x,y,z,r, flags, the fields
  // under their exp.h5 names), lengths in mm (voxels with --unit voxel).
  if (!o.csv.empty()) gx::write_centres_csv(o.csv, p, voxel_units ? 1.0 : 1e-3);
  gx::write_h5md(o.h5, t);
}

void print_summary(const std::string& scan, const std::vector<Bead>& beads, const ContainerFit& cf, double dvox, double vs,
                   const std::string& unit, double seconds, int seeds) {
  int cut = 0, wall = 0, bottom = 0;
  for (auto& b : beads) {
    cut += (b.flags & gx::kFlagCut) != 0;
    wall += (b.flags & gx::kFlagWall) != 0;
    bottom += (b.flags & gx::kFlagBottom) != 0;
  }
  std::printf("xct2centroids summary: %s\n", scan.c_str());
  std::printf("  beads found      %zu (from %d seeds); cut %d, wall %d, bottom %d; interior %zu\n", beads.size(), seeds, cut,
              wall, bottom, beads.size() - cut);
  std::printf("  diameter         %.4f %s (%.2f voxels, median of the fits)\n", dvox * vs, unit.c_str(), dvox);
  if (cf.wall_found)
    std::printf("  container        wall: inner radius %.4f %s, tilt %.3f deg, centre-fit rms %.2f vox; plate: %s\n",
                cf.r_inner * vs, unit.c_str(), std::acos(std::min(1.0, std::abs(cf.axis_dir.z()))) * 180 / M_PI, cf.wall_rms,
                cf.plate_found ? "found" : "not visible (bottom = lowest bead)");
  else
    std::printf("  container        not visible: cylinder radius %.4f %s from the beads; plate %s\n", cf.r_inner * vs,
                unit.c_str(), cf.plate_found ? "found" : "not visible");
  if (cf.fov_found) std::printf("  field of view    circle of radius %.1f voxels\n", cf.fov_r);
  std::printf("  time             %.2f s wall, peak memory %.0f MiB\n", seconds, peak_rss_bytes() / 1048576.0);
}

// --json FILE: the summary above for scripts (lengths in `unit`).
void write_summary_json(const std::string& path, const std::string& scan, const std::vector<Bead>& beads,
                        const ContainerFit& cf, double dvox, double vs, const std::string& unit, double seconds) {
  if (path.empty()) return;
  nlohmann::json j;
  j["tool"] = "xct2centroids";
  j["granxtal_version"] = gx::version();
  j["scan"] = scan;
  j["length_unit"] = unit;
  int cut = 0, wall = 0, bottom = 0;
  for (auto& b : beads) {
    cut += (b.flags & gx::kFlagCut) != 0;
    wall += (b.flags & gx::kFlagWall) != 0;
    bottom += (b.flags & gx::kFlagBottom) != 0;
  }
  j["beads"] = beads.size();
  j["cut"] = cut;
  j["wall"] = wall;
  j["bottom"] = bottom;
  j["diameter"] = dvox * vs;
  j["diameter_vox"] = dvox;
  j["container"] = {{"wall_found", cf.wall_found}, {"plate_found", cf.plate_found}, {"radius", cf.r_inner * vs},
                    {"tilt_deg", std::acos(std::min(1.0, std::abs(cf.axis_dir.z()))) * 180 / M_PI},
                    {"wall_rms_vox", cf.wall_rms}};
  j["seconds"] = seconds;
  gx::write_whole_file(path, j.dump(2) + "\n");
}

}  // namespace

int main(int argc, char** argv) {
  // OpenMP threads waiting at a barrier spin by default (libgomp: up to ~300k iterations): on a busy
  // machine that doubled the CPU time of a run without making it faster. libgomp reads the policy
  // once at load time, so set it and restart once (the user's own OMP_WAIT_POLICY is respected).
  if (!std::getenv("OMP_WAIT_POLICY")) {
    setenv("OMP_WAIT_POLICY", "PASSIVE", 1);
    execv("/proc/self/exe", argv);  // returns only on failure: then run as we are
  }
  return gx::run_main("xct2centroids", [&]() -> int {
    const auto t0 = std::chrono::steady_clock::now();
    CLI::App app{"Bead centres from an XCT volume of a packing (exp.h5 in the container frame)"};
    app.require_subcommand(0, 1);
    std::string scan, slab, unit;
    Output out;
    double voxel_size = 0, diameter = 0, denoise = 1.0;
    bool no_container = false, quiet = false;
    int slab_height = 0;
    app.add_option("scan", scan, "multi-page TIFF, TIFF slice pattern (%d) or folder, NRRD, MHA/MHD");
    app.add_option("-o,--output", out.h5, "exp.h5 to write");
    app.add_option("--csv", out.csv, "CSV of centres: id,x,y,z,r (container frame, mm), flags, fit fields and voxel "
                   "coordinates under their exp.h5 names");
    app.add_option("--qa", out.qa, "folder for QA images");
    app.add_option("--voxel-size", voxel_size, "voxel size (overrides the file)")->check(CLI::PositiveNumber);
    app.add_option("--unit", unit, "unit of --voxel-size/--diameter: mm, um, cm, m, or voxel")
        ->check(CLI::IsMember({"mm", "um", "cm", "m", "voxel"}));
    app.add_option("--diameter", diameter, "expected bead diameter (in --unit / the file's unit); default: estimated")->check(CLI::PositiveNumber);
    app.add_option("--denoise", denoise, "Gaussian denoising sigma (voxels)")->check(CLI::Range(0.0, 5.0));
    app.add_flag("--no-container", no_container, "do not look for a container wall/plate");
    app.add_option("--slab", slab, "K/N: process slab K (0-based) of N along z alone (merge with `xct2centroids merge`)");
    app.add_option("--slab-height", slab_height, "process in slabs of this many pages (default: automatic when memory is short)");
    std::string json;
    gx::CommonOptions common;
    app.add_option("--json", json, "summary JSON (beads, cut/wall/bottom counts, diameter, container; - for stdout)");
    gx::add_common_options(app, "xct2centroids", common, true, "xct2centroids scan.tif -o exp.h5 --csv centres.csv --qa qa/");
    app.fallthrough();
    auto* merge = app.add_subcommand("merge", "merge the exp.h5 files of --slab runs");
    std::vector<std::string> parts;
    std::string merge_out, merge_csv;
    merge->add_option("parts", parts, "slab results")->required();
    merge->add_option("-o,--output", merge_out, "merged exp.h5")->required();
    merge->add_option("--csv", merge_csv, "CSV of the merged centres");
    if (!gx::parse_or_help(app, argc, argv)) return gx::kExitOk;  // --help; parse errors: exit 2
    quiet = common.quiet;
    if (common.threads > 0) omp_set_num_threads(common.threads);
    std::map<std::string, std::string> params;
    gx::Provenance prov;
    prov.tool = "xct2centroids";
    prov.version = gx::version();
    prov.command_line = gx::command_line(argc, argv);
    prov.created = gx::utc_now_iso8601();

    if (merge->parsed()) {
      gx::check_outputs({parts, {merge_out, merge_csv, json}, {}});
      std::vector<std::vector<Bead>> slabs;
      std::vector<ContainerFit> fits;
      std::vector<SlabRange> ranges;
      int nx = 0, ny = 0, nz = 0;
      double vs_mm = 0, dsum = 0;
      bool voxel_units = false;
      for (const auto& f : parts) {
        gx::Trajectory t = gx::read_h5md(f);
        if (t.frames.size() != 1) throw gx::InputError(f, "expected one frame");
        const gx::Packing& p = t.frames[0];
        auto need = [&](const std::string& k) {
          auto it = t.parameters.find(k);
          if (it == t.parameters.end()) throw gx::InputError(f, "not a --slab result (missing " + k + ")");
          return it->second;
        };
        // Every value is checked: a damaged part is bad input naming the file and the key.
        auto number = [&](const std::string& k, double lo, double hi) {
          const std::string text = need(k);
          char* end = nullptr;
          const double v = std::strtod(text.c_str(), &end);
          if (end == text.c_str() || *end != '\0' || !(v >= lo && v <= hi))
            throw gx::InputError(f, "parameter " + k + " = '" + text + "' is not a number in [" + num(lo) + ", " + num(hi) + "]");
          return v;
        };
        auto field = [&](const char* name) -> const std::vector<double>& {
          auto it = p.fields.find(name);
          if (it == p.fields.end()) throw gx::InputError(f, std::string("not a --slab result (missing field ") + name + ")");
          return it->second;
        };
        fits.push_back(container_from_params(t.parameters, f));
        constexpr double kMaxDim = 1 << 20;
        SlabRange r;
        r.core_begin = int(number("seg.slab.core_begin", 0, kMaxDim));
        r.core_end = int(number("seg.slab.core_end", r.core_begin, kMaxDim));
        ranges.push_back(r);
        nx = int(number("seg.volume.nx", 1, kMaxDim));
        ny = int(number("seg.volume.ny", 1, kMaxDim));
        nz = int(number("seg.volume.nz", 1, kMaxDim));
        vs_mm = number("seg.voxel_size_mm", 1e-12, 1e12);
        voxel_units = need("seg.unit") == "voxel";
        dsum += number("seg.diameter_vox", 1e-6, kMaxDim);
        auto vs_it = p.observables.find("voxel_size");
        if (vs_it == p.observables.end() || !(vs_it->second > 0))
          throw gx::InputError(f, "not a --slab result (missing or bad observable voxel_size)");
        const auto &xv = field("x_vox"), &yv = field("y_vox"), &zv = field("z_vox");
        const auto &qv = field("fit_quality"), &rv = field("fit_rms"), &sv = field("fit_sigma_vox");
        std::vector<Bead> bs;
        for (std::size_t i = 0; i < p.size(); ++i) {
          Bead b;
          b.fit.centre = gx::Vec3(xv[i], yv[i], zv[i]);
          b.fit.radius = p.radius[i] / vs_it->second;
          b.fit.quality = qv[i];
          b.fit.rms = rv[i];
          b.fit.sigma = sv[i];
          bs.push_back(b);
        }
        slabs.push_back(bs);
        params = t.parameters;
      }
      ContainerFit cf = merge_containers(fits, ranges);
      std::vector<Bead> beads = merge_beads(slabs);
      assign_flags(beads, cf, nx, ny, nz);
      params.erase("seg.slab.core_begin");
      params.erase("seg.slab.core_end");
      params["seg.slab"] = "merged from " + std::to_string(parts.size()) + " slabs";
      params["seg.diameter_vox"] = num(dsum / parts.size());
      write_outputs({merge_out, merge_csv, ""}, beads, cf, dsum / parts.size(), vs_mm, voxel_units, params, prov);
      const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const char* u = voxel_units ? "voxel" : "mm";
      print_summary(merge_out, beads, cf, dsum / parts.size(), voxel_units ? 1.0 : vs_mm, u, secs, int(beads.size()));
      write_summary_json(json, merge_out, beads, cf, dsum / parts.size(), voxel_units ? 1.0 : vs_mm, u, secs);
      return 0;
    }
    if (scan.empty()) throw gx::UsageError("give a SCAN (or the merge subcommand)");
    gx::check_outputs({{scan}, {out.h5, out.csv, json}, {}});
    if (out.h5.empty()) throw gx::UsageError("-o exp.h5 is required");
    VolumeInfo info = read_volume_info(scan);
    // Voxel size: option > file > error (never guessed).
    bool voxel_units = unit == "voxel";
    double vs_mm = 0;
    std::string src;
    if (voxel_size > 0) {
      if (voxel_units) throw gx::UsageError("--voxel-size with --unit voxel makes no sense");
      vs_mm = voxel_size * mm_per_unit(unit.empty() ? "mm" : unit);
      src = "--voxel-size";
    } else if (voxel_units) {
      vs_mm = 1.0;
      src = "--unit voxel";
    } else if (info.spacing_known && mm_per_unit(info.unit) > 0) {
      vs_mm = info.spacing[0] * mm_per_unit(info.unit);
      src = "file";
      if (std::abs(info.spacing[2] / info.spacing[0] - 1) > 0.01 || std::abs(info.spacing[1] / info.spacing[0] - 1) > 0.01)
        std::cerr << "xct2centroids: warning: anisotropic voxels (" << info.spacing[0] << ", " << info.spacing[1] << ", "
                  << info.spacing[2] << "); the x spacing is used for every axis\n";
    } else {
      throw gx::InputError(scan, "no voxel size in the file; give --voxel-size S [--unit mm] or --unit voxel");
    }
    const std::string out_unit = voxel_units ? "voxel" : "mm";
    const double dunit_mm = voxel_units ? 1.0 : (unit.empty() || unit == "voxel" ? (src == "file" ? mm_per_unit(info.unit) : 1.0) : mm_per_unit(unit));
    SegParams sp;
    sp.diameter_vox = diameter > 0 ? diameter * dunit_mm / vs_mm : 0.0;
    sp.denoise_sigma = denoise;
    sp.detect_container = !no_container;
    sp.verbose = !quiet;
    if (!quiet)
      std::fprintf(stderr, "xct2centroids: %s: %dx%dx%d, %d-bit%s, voxel %.6g mm (%s)\n", scan.c_str(), info.nx, info.ny, info.nz,
                   info.bits, info.is_float ? " float" : "", vs_mm, src.c_str());
    // Slabs: explicit, or automatic when ~10 bytes/voxel do not fit in 70% of the available memory
    // (measured peak ~7.5 bytes per voxel of the slab: float volume 4, 16-bit smoothed codes or
    // squared distances 2, mask 1; see docs/benchmarks.md).
    const double bpv = 10.0;
    const double voxels = double(info.nx) * info.ny * info.nz;
    int k_only = -1, n_slabs = 1;
    if (!slab.empty()) {
      if (std::sscanf(slab.c_str(), "%d/%d", &k_only, &n_slabs) != 2 || n_slabs < 1 || k_only < 0 || k_only >= n_slabs)
        throw gx::UsageError("--slab expects K/N with 0 <= K < N");
    } else if (slab_height > 0) {
      n_slabs = std::max(1, (info.nz + slab_height - 1) / slab_height);
    } else if (voxels * bpv > 0.7 * available_memory_bytes()) {
      n_slabs = int(std::ceil(voxels * bpv / (0.5 * available_memory_bytes())));
      if (!quiet) std::fprintf(stderr, "xct2centroids: %.1f GiB needed in one piece: processing in %d slabs\n", voxels * bpv / 1073741824.0, n_slabs);
    }
    params["seg.scan"] = scan;
    params["seg.voxel_size_mm"] = num(vs_mm);
    params["seg.voxel_size_source"] = src;
    params["seg.unit"] = out_unit;
    params["seg.denoise_sigma"] = num(denoise);
    params["seg.diameter_given_vox"] = num(sp.diameter_vox);
    params["seg.detect_container"] = no_container ? "0" : "1";
    params["seg.volume.nx"] = std::to_string(info.nx);
    params["seg.volume.ny"] = std::to_string(info.ny);
    params["seg.volume.nz"] = std::to_string(info.nz);
    params["seg.fit.model"] = "blurred sphere (exact Gaussian-blurred ball), LM, neighbours additive";
    params["seg.fit.sweeps"] = std::to_string(sp.sweeps);
    prov.input_path = scan;
    if (std::filesystem::is_regular_file(scan) && std::filesystem::file_size(scan) < (1ull << 31)) prov.input_sha256 = gx::sha256_file(scan);
    std::vector<Bead> beads;
    ContainerFit cf;
    double dvox = 0;
    int seeds = 0;
    // The pipeline's InputErrors do not know the file: name the scan.
    auto segment = [&](SegPipeline& pipe, const Volume& v) {
      try {
        pipe.compute(v);
      } catch (const gx::InputError& e) {
        if (!e.file().empty()) throw;
        throw gx::InputError(scan, e.problem());
      }
    };
    if (n_slabs == 1) {
      ReadVolumeOptions ro;
      ro.bytes_per_voxel_budget = bpv;
      Volume v = read_volume(scan, ro);
      SegPipeline pipe(sp);
      segment(pipe, v);
      beads = pipe.beads();
      cf = pipe.container();
      dvox = pipe.diameter_vox();
      seeds = pipe.seeds();
      params["seg.diameter_vox"] = num(dvox);
      // QA images first: when they cannot be written (a full disk) the old exp.h5 stays as it was.
      if (!out.qa.empty()) {
        auto files = write_qa_images(out.qa, v, beads, cf, voxel_units ? 1.0 : vs_mm, out_unit);
        if (!quiet) std::fprintf(stderr, "xct2centroids: wrote %zu QA images to %s\n", files.size(), out.qa.c_str());
      }
      write_outputs(out, beads, cf, dvox, vs_mm, voxel_units, params, prov);
    } else {
      // Overlap: one expected diameter (+ fit reach); estimated from the first slab if not given.
      double d_est = sp.diameter_vox;
      std::vector<std::vector<Bead>> per;
      std::vector<ContainerFit> fits;
      std::vector<SlabRange> ranges;
      double dsum = 0;
      int done = 0;
      for (int k = 0; k < n_slabs; ++k) {
        if (k_only >= 0 && k != k_only) continue;
        int overlap = d_est > 0 ? int(std::ceil(1.2 * d_est + 6)) : std::max(48, info.nz / n_slabs / 4);
        SlabRange r = slab_range(info.nz, k, n_slabs, overlap);
        if (!quiet) std::fprintf(stderr, "xct2centroids: slab %d/%d: pages %d-%d (core %d-%d)\n", k, n_slabs, r.read_begin, r.read_end - 1, r.core_begin, r.core_end - 1);
        ReadVolumeOptions ro;
        ro.z_begin = r.read_begin;
        ro.z_end = r.read_end;
        ro.bytes_per_voxel_budget = bpv;
        Volume v = read_volume(scan, ro);
        SegPipeline pipe(sp);
        segment(pipe, v);
        if (d_est <= 0) d_est = pipe.diameter_vox();
        dsum += pipe.diameter_vox();
        ++done;
        seeds += pipe.seeds();
        std::vector<Bead> keep;
        for (const Bead& b : pipe.beads())
          if (b.fit.centre.z() >= r.core_begin - 0.5 && b.fit.centre.z() < r.core_end - 0.5) keep.push_back(b);
        per.push_back(keep);
        fits.push_back(pipe.container());
        ranges.push_back(r);
      }
      cf = merge_containers(fits, ranges);
      beads = merge_beads(per);
      assign_flags(beads, cf, info.nx, info.ny, info.nz);
      dvox = dsum / std::max(1, done);
      params["seg.diameter_vox"] = num(dvox);
      if (k_only >= 0) {
        params["seg.slab.core_begin"] = std::to_string(ranges[0].core_begin);
        params["seg.slab.core_end"] = std::to_string(ranges[0].core_end);
        params["seg.slab"] = slab;
      } else {
        params["seg.slab"] = std::to_string(n_slabs) + " slabs";
      }
      if (!out.qa.empty()) {  // first, as above
        // QA from the central pages only (the whole volume is not in memory).
        ReadVolumeOptions ro;
        const int zc = k_only >= 0 ? (ranges[0].core_begin + ranges[0].core_end) / 2 : info.nz / 2;
        ro.z_begin = std::max(0, zc - 8);
        ro.z_end = std::min(info.nz, zc + 8);
        Volume v = read_volume(scan, ro);
        write_qa_images(out.qa, v, beads, cf, voxel_units ? 1.0 : vs_mm, out_unit);
      }
      write_outputs(out, beads, cf, dvox, vs_mm, voxel_units, params, prov);
    }
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    print_summary(scan, beads, cf, dvox, voxel_units ? 1.0 : vs_mm, out_unit, secs, seeds);
    write_summary_json(json, scan, beads, cf, dvox, voxel_units ? 1.0 : vs_mm, out_unit, secs);
    return 0;
  });
}
