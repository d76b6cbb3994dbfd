// xct-synth: render a packing (exp.h5, sim.h5 frame, xyz, dump, csv) as a realistic XCT volume
// (multi-page TIFF with ImageJ voxel-size tags) and write the ground truth beside it
// (<out stem>.truth.csv). The volume is rendered and written in z-chunks, so its size is bounded by
// the disk, not by memory (about 1 GiB of pages whatever the volume). `--generate N` makes a random
// dense packing in a cylinder instead (gx/seg/synthetic_packing.hpp documents the algorithm).
#include <CLI/CLI.hpp>
#include <omp.h>

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

#include "gx/cli_main.hpp"
#include "gx/errors.hpp"
#include "gx/formats.hpp"
#include "gx/output_policy.hpp"
#include "gx/seg/synth_render.hpp"
#include "gx/seg/synthetic_packing.hpp"
#include "gx/seg/volume_io.hpp"

int main(int argc, char** argv) {
  return gx::run_main("xct-synth", [&]() -> int {
    CLI::App app{"Render a bead packing as a synthetic XCT volume with ground truth"};
    std::string input, output, preset, crop, frame_sel;
    int generate = 0;
    double gen_container_d = 0, gen_poly = 0;
    std::size_t frame = std::size_t(-1);
    gx::seg::SynthParams P;
    bool no_container = false;
    uint64_t gen_seed = 1;
    int gen_iterations = gx::seg::SyntheticPackingParams{}.max_iterations;
    app.add_option("packing", input, "packing file (exp.h5, sim.h5 [last frame], xyz, dump, csv)");
    app.add_option("-o,--output", output, "output TIFF (multi-page)")->required();
    app.add_option("--generate", generate, "instead of a file: random dense packing of N beads (2.3 mm) in a cylinder")
        ->check(CLI::Range(1, 10000000));
    app.add_option("--generate-container-diameters", gen_container_d, "with --generate: cylinder inner diameter in bead diameters (default: bed as high as wide)")
        ->check(CLI::Range(2.0, 10000.0));
    app.add_option("--generate-polydispersity", gen_poly, "with --generate: relative sd of the radii")->check(CLI::Range(0.0, 0.3));
    app.add_option("--generate-seed", gen_seed, "with --generate: random seed");
    app.add_option("--generate-iterations", gen_iterations, "with --generate: relaxation iterations after the growth (fewer: faster, larger residual overlaps)")
        ->check(CLI::Range(10, 1000000));
    app.add_option("--frame", frame, "frame of a trajectory (default: last)");
    app.add_option("--preset", preset, "clean | moderate | hard (set blur, noise, rings, cupping, FOV; later options override)")
        ->check(CLI::IsMember({"clean", "moderate", "hard", "als"}));
    app.add_option("--voxels-per-diameter", P.voxels_per_diameter, "voxels per mean bead diameter")->check(CLI::Range(3.0, 200.0));
    auto* o_blur = app.add_option("--blur", P.blur, "PSF Gaussian sigma (voxels)")->check(CLI::Range(0.0, 20.0));
    auto* o_noise = app.add_option("--noise", P.noise, "Gaussian noise sd (grey values)")->check(CLI::NonNegativeNumber);
    auto* o_pois = app.add_option("--poisson", P.poisson_scale, "Poisson noise: counts per grey unit (0: off)")->check(CLI::NonNegativeNumber);
    auto* o_rings = app.add_option("--rings", P.rings, "ring-artefact amplitude sd (grey values)")->check(CLI::NonNegativeNumber);
    auto* o_roff = app.add_option("--rotation-offset", P.rotation_offset, "distance of the rotation axis (ring centre) from the container axis (voxels)");
    auto* o_cup = app.add_option("--cupping", P.cupping, "relative darkening of the centre (0..1)")->check(CLI::Range(0.0, 1.0));
    auto* o_fov = app.add_flag("--fov", P.fov_mask, "zero outside the circular field of view");
    app.add_flag("--no-container", no_container, "do not render the wall and plate");
    app.add_option("--wall-thickness", P.wall_thickness, "wall thickness (bead diameters)")->check(CLI::Range(0.0, 100.0));
    app.add_option("--plate-thickness", P.plate_thickness, "plate thickness (bead diameters)")->check(CLI::Range(0.0, 100.0));
    app.add_option("--grey", P.mu_bead, "bead grey value");
    app.add_option("--grey-pore", P.mu_pore, "pore grey value");
    app.add_option("--grey-wall", P.mu_wall, "wall/plate grey value");
    app.add_option("--crop", crop, "z-range z0:z1 of the output (voxels; beads cut at top and bottom)");
    app.add_option("--crop-xy", P.crop_xy, "voxels removed on each side in x and y")->check(CLI::NonNegativeNumber);
    app.add_option("--bits", P.bits, "8 or 16")->check(CLI::IsMember({8, 16}));
    app.add_option("--seed", P.seed, "noise/ring random seed");
    app.add_option("--physical-diameter", P.physical_diameter_mm, "dimensionless packings: mean bead diameter in mm (default 2.3)")
        ->check(CLI::PositiveNumber);
    std::string truth_csv;
    app.add_option("--csv", truth_csv, "ground-truth CSV: id,x,y,z,r (mm, container frame), voxel coordinates "
                   "(default: OUTPUT stem + .truth.csv)");
    gx::CommonOptions common;
    gx::add_common_options(app, "xct-synth", common, true, "xct-synth sim.h5 --preset moderate -o scan.tif");
    if (!gx::parse_or_help(app, argc, argv)) return gx::kExitOk;  // --help; parse errors: exit 2
    if (common.threads > 0) omp_set_num_threads(common.threads);
    const std::filesystem::path op(output);
    const std::string truth_path =
        truth_csv.empty() ? (op.parent_path() / (op.stem().string() + ".truth.csv")).string() : truth_csv;
    gx::check_outputs({{input}, {output, truth_path}, {}});
    if (preset == "clean") { P.blur = 0.6; P.noise = 2.0; P.rings = 0; P.cupping = 0; }
    else if (preset == "moderate") { P.blur = 1.0; P.noise = 8.8; P.rings = 3.0; P.rotation_offset = 5; P.cupping = 0.05; }
    else if (preset == "hard") { P.blur = 1.4; P.noise = 10.0; P.poisson_scale = 1.0; P.rings = 6.0; P.rotation_offset = 9; P.cupping = 0.15; P.fov_mask = true; }
    else if (preset == "als") { P.blur = 1.0; P.noise = 4.0; P.rings = 8.0; P.rotation_offset = 0; P.cupping = 0.05; }
    // Explicit options win over the preset: re-parse them.
    if (!preset.empty()) {
      CLI::App again;
      again.allow_extras();
      again.add_option("--blur", P.blur); again.add_option("--noise", P.noise); again.add_option("--poisson", P.poisson_scale);
      again.add_option("--rings", P.rings); again.add_option("--rotation-offset", P.rotation_offset); again.add_option("--cupping", P.cupping);
      bool fov = P.fov_mask;
      auto* f = again.add_flag("--fov", fov);
      again.parse(argc, argv);
      if (f->count()) P.fov_mask = true;
      (void)o_blur; (void)o_noise; (void)o_pois; (void)o_rings; (void)o_roff; (void)o_cup; (void)o_fov;
    }
    P.container = !no_container;
    if (!crop.empty()) {
      int a = 0, b = -1;
      if (std::sscanf(crop.c_str(), "%d:%d", &a, &b) != 2 || a < 0 || b <= a) throw gx::UsageError("--crop expects z0:z1 with 0 <= z0 < z1");
      P.crop_z0 = a; P.crop_z1 = b;
    }
    gx::Packing pk;
    if (generate > 0) {
      gx::seg::SyntheticPackingParams sp;
      sp.n = generate;
      sp.radius = 1.15e-3;
      sp.polydispersity = gen_poly;
      sp.seed = gen_seed;
      sp.max_iterations = gen_iterations;
      if (gen_container_d > 0) sp.container_radius = 0.5 * gen_container_d * 2 * sp.radius;
      if (!common.quiet) std::cerr << "xct-synth: generating a random packing of " << generate << " beads\n";
      pk = gx::seg::make_synthetic_packing(sp);
      if (!common.quiet) std::cerr << "xct-synth: packing done, largest overlap " << pk.observables["max_overlap_rel"] << " r\n";
    } else {
      if (input.empty()) throw gx::UsageError("give a packing file or --generate N");
      gx::Trajectory t = gx::read_any(input);
      if (t.frames.empty()) throw gx::InputError(input, "no frames");
      pk = frame == std::size_t(-1) ? t.frames.back() : t.frames.at(std::min(frame, t.frames.size() - 1));
      pk.provenance.input_path = input;
      double rmean = 0;
      for (double r : pk.radius) rmean += r / double(pk.size());
      // Dimensionless packings (d = 1, or read as metres without a unit: beads of > 5 cm are not
      // what a micro-CT scans) are scaled to 2.3 mm beads unless --physical-diameter says otherwise.
      if (P.physical_diameter_mm <= 0 && (pk.length_unit == "1" || pk.length_unit == "d" || 2 * rmean > 0.05)) {
        P.physical_diameter_mm = 2.3;
        std::cerr << "xct-synth: packing looks dimensionless (mean diameter " << 2 * rmean
                  << "): scaled to 2.3 mm beads (--physical-diameter)\n";
      }
    }
    gx::seg::SynthTruth truth;
    if (!common.quiet) std::cerr << "xct-synth: rendering\n";
    // Rendered and written page by page: memory is bounded by a chunk of pages, not by the volume.
    gx::seg::Volume v;  // header only (dimensions, voxel size)
    std::unique_ptr<gx::seg::TiffStackWriter> writer;
    int next_report = 0;
    gx::seg::render_synthetic_pages(
        pk, P, &truth,
        [&](const gx::seg::Volume& h) {
          v = h;
          writer = std::make_unique<gx::seg::TiffStackWriter>(output, h, P.bits);
        },
        [&](int k, const float* page) {
          writer->write_page(page);
          if (!common.quiet && v.nz >= 200 && k + 1 >= next_report) {
            std::cerr << "xct-synth: " << k + 1 << "/" << v.nz << " pages\n";
            next_report = k + 1 + v.nz / 10;
          }
        });
    writer->commit();
    gx::seg::write_truth_csv(truth_path, truth, v);
    if (!common.quiet)
      std::cerr << "xct-synth: wrote " << output << " (" << v.nx << "x" << v.ny << "x" << v.nz << ", " << P.bits
              << "-bit, voxel " << truth.voxel_size_mm << " mm, " << truth.id.size() << " beads) and " << truth_path << "\n";
    return 0;
  });
}
