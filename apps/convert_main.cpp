// gx-convert: converts packings between the formats of gx::io.
//   gx-convert INPUT... -o OUTPUT [--unit mm] [--radius R] [--frame K|all] [--cylinder-radius R]
// Input: .h5/.xyz/.dump/.lammpstrj/.liggghts/.csv, a quoted dump pattern ("dump.*", "dump.%d") or
// the list of dump files the shell makes of an unquoted one. Output format from the extension:
// .h5 (H5MD, SI), .h5md (H5MD in MDAnalysis' units), .vtp (one frame), .pvd (+ one .vtp per
// frame), .dump/.lammpstrj (LAMMPS text dump: LAMMPS read_dump, OVITO, MDAnalysis), .csv (one frame).
#include <CLI/CLI.hpp>

#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "gx/cli_main.hpp"
#include "gx/errors.hpp"
#include "gx/formats.hpp"
#include "gx/output_policy.hpp"
#include "gx/h5md.hpp"
#include "gx/version.hpp"

namespace {

std::string lower_extension(const std::string& path) {
  std::string e = std::filesystem::path(path).extension().string();
  for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

}  // namespace

int main(int argc, char** argv) {
  return gx::run_main("gx-convert", [&]() -> int {
    CLI::App app{"Converts sphere packings between extended XYZ, LAMMPS/LIGGGHTS dumps, CSV of centres, H5MD, "
                 "VTP/PVD (ParaView) and LAMMPS dumps (OVITO)."};
    std::vector<std::string> inputs;
    std::string output, unit = "m", frame = "all", output_unit = "m", profile;
    double radius = 0, cylinder_radius = 0;
    bool dump_time = false;
    gx::CommonOptions common;
    app.add_option("input", inputs, "input file, a quoted dump pattern ('dump.*', 'dump.%d') or several dump files")
        ->required();
    app.add_option("-o,--output", output, "output file: .h5, .h5md, .vtp, .pvd, .dump/.lammpstrj or .csv")->required();
    app.add_option("--unit", unit, "length unit of text inputs: m, cm, mm, um, 1 or d")->capture_default_str();
    app.add_option("--radius", radius, "radius (in --unit) for inputs without radii")->check(CLI::PositiveNumber);
    app.add_option("--frame", frame, "frame index (0-based; negative counts from the end) or 'all'")
        ->capture_default_str();
    app.add_option("--cylinder-radius", cylinder_radius,
                   "cylinder container radius (in --unit), data in the container frame (axis z at x = y = 0)")
        ->check(CLI::PositiveNumber);
    app.add_option("--output-unit", output_unit, "length unit of a .csv output")->capture_default_str();
    app.add_option("--h5md-profile", profile,
                   "H5MD flavour: granxtal (SI, /particles/all; default for .h5) or mdanalysis (nm, ps, "
                   "/particles/trajectory; default for .h5md)")
        ->check(CLI::IsMember({"granxtal", "mdanalysis"}));
    app.add_flag("--dump-time", dump_time, "dump output: write ITEM: TIME as LAMMPS `dump_modify time yes` does "
                 "(MDAnalysis 2.4 cannot read it)");
    gx::add_common_options(app, "gx-convert", common, false, "gx-convert sim.h5 -o sim.pvd      gx-convert dump.vib.* -o sim.h5");
    if (!gx::parse_or_help(app, argc, argv)) return gx::kExitOk;  // --help / --version; parse errors: exit 2

    gx::metres_per_unit(unit);  // UsageError for an unknown unit before reading anything
    const double out_scale = gx::metres_per_unit(output_unit);
    const std::string ext = lower_extension(output);
    const bool single = ext == ".vtp" || ext == ".csv";
    if (!(ext == ".h5" || ext == ".hdf5" || ext == ".h5md" || ext == ".pvd" || ext == ".dump" || ext == ".lammpstrj" ||
          single))
      throw gx::UsageError("unknown output format '" + output + "' (use .h5, .vtp, .pvd, .dump, .lammpstrj or .csv)");
    gx::check_outputs({inputs, {output}, {}});
    const std::string input = inputs.size() == 1 ? inputs.front() : inputs.front() + " (and " +
                                                                        std::to_string(inputs.size() - 1) + " more)";
    long long frame_index = 0;
    const bool all = frame == "all";
    if (!all) {
      try {
        std::size_t used = 0;
        frame_index = std::stoll(frame, &used);
        if (used != frame.size()) throw std::invalid_argument(frame);
      } catch (const std::exception&) {
        throw gx::UsageError("--frame must be an integer or 'all', got '" + frame + "'");
      }
    }

    gx::ReadOptions options;
    options.length_unit = unit;
    options.default_radius = radius;
    options.cylinder_radius = cylinder_radius;
    if (!common.quiet) std::cerr << "gx-convert: reading " << input << "\n";
    gx::Trajectory t = gx::read_any(inputs, options);
    const long long nframes = static_cast<long long>(t.frames.size());
    if (!all) {
      long long k = frame_index < 0 ? nframes + frame_index : frame_index;
      if (k < 0 || k >= nframes)
        throw gx::UsageError("--frame " + frame + " is out of range: " + input + " holds " + std::to_string(nframes) +
                             " frame(s)");
      gx::Packing keep = std::move(t.frames[static_cast<std::size_t>(k)]);
      t.frames.clear();
      t.frames.push_back(std::move(keep));
    } else if (single && nframes > 1) {
      throw gx::UsageError(input + " holds " + std::to_string(nframes) + " frames and " + output +
                           " holds one: choose it with --frame K (or write .pvd, .h5, .dump)");
    }
    const std::string created = gx::utc_now_iso8601();
    const std::string cmd = gx::command_line(argc, argv);
    // The input of this conversion is the file read (an H5MD input carries its own, older
    // provenance); for a pattern of dumps every frame keeps the file it came from.
    std::string input_sha;
    {
      std::error_code ec;
      if (inputs.size() == 1 && std::filesystem::is_regular_file(input, ec)) {
        input_sha = t.frames.front().provenance.input_path == input ? t.frames.front().provenance.input_sha256
                                                                     : gx::sha256_file(input);
        for (auto& p : t.frames) {
          p.provenance.input_path = input;
          p.provenance.input_sha256 = input_sha;
        }
      }
    }
    for (auto& p : t.frames) {
      // Record this conversion as the writer.
      p.provenance.tool = "gx-convert";
      p.provenance.version = gx::version();
      p.provenance.command_line = cmd;
      p.provenance.created = created;
    }

    if (profile.empty()) profile = ext == ".h5md" ? "mdanalysis" : "granxtal";
    if (ext == ".h5" || ext == ".hdf5" || ext == ".h5md")
      gx::write_h5md(output, t, profile == "mdanalysis" ? gx::H5mdProfile::mdanalysis : gx::H5mdProfile::granxtal);
    else if (ext == ".vtp") gx::write_vtp(output, t.frames.front());
    else if (ext == ".pvd") gx::write_pvd(output, t);
    else if (ext == ".csv") gx::write_centres_csv(output, t.frames.front(), out_scale);
    else gx::write_lammps_dump(output, t, gx::DumpWriteOptions{dump_time});
    if (common.quiet) return gx::kExitOk;
    if ((ext == ".dump" || ext == ".lammpstrj") && gx::lammps_id_offset(t.frames.front()) != 0)
      std::cerr << "gx-convert: note: LAMMPS needs atom ids >= 1: ids written as id + "
                << gx::lammps_id_offset(t.frames.front()) << "\n";
    std::cerr << "gx-convert: wrote " << t.frames.size() << " frame(s) of " << t.frames.front().size()
              << " particles to " << output << "\n";
    return gx::kExitOk;
  });
}
