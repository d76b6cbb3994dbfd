// Format dispatch (formats.hpp: read_any): by extension, else by content.
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#include "gx/errors.hpp"
#include "gx/formats.hpp"
#include "gx/h5md.hpp"
#include "gx/reader_common.hpp"
#include "gx/text_scan.hpp"

namespace gx {
namespace {

enum class Format { h5md, extxyz, dump, csv, unknown };

Format from_extension(const std::string& path) {
  std::string ext = text::to_lower(std::filesystem::path(path).extension().string());
  if (ext == ".h5" || ext == ".hdf5" || ext == ".h5md") return Format::h5md;
  if (ext == ".xyz" || ext == ".extxyz") return Format::extxyz;
  if (ext == ".dump" || ext == ".lammpstrj" || ext == ".liggghts") return Format::dump;
  if (ext == ".csv") return Format::csv;
  return Format::unknown;
}

Format from_content(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, std::string("cannot open: ") + std::strerror(errno));
  char magic[8] = {};
  in.read(magic, 8);
  if (in.gcount() == 8 && std::memcmp(magic, "\x89HDF\r\n\x1a\n", 8) == 0) return Format::h5md;
  in.clear();
  in.seekg(0);
  std::string line;
  while (std::getline(in, line)) {
    std::string_view t = text::trim(line);
    if (t.empty()) continue;
    if (t.substr(0, 5) == "ITEM:") return Format::dump;
    int64_t n;
    if (text::parse_int64(t, n)) return Format::extxyz;
    if (t.front() == '#') continue;
    if (t.find(',') != std::string_view::npos) return Format::csv;
    break;
  }
  return Format::unknown;
}

// The dispatch; read_any adds what every format shares.
Trajectory read_one(const std::string& path, const ReadOptions& options) {
  Format f = from_extension(path);
  if (f == Format::unknown) {
    std::error_code ec;
    if (path.find_first_of("*?%") != std::string::npos && !std::filesystem::exists(path, ec))
      return read_lammps_dump(path, options);  // a pattern of dump files
    f = from_content(path);
  }
  switch (f) {
    case Format::h5md: {
      Trajectory t = read_h5md(path, options.default_radius > 0 ? detail::default_radius_m(options) : 0.0);
      // The same invariants as for every text input (coincident particles included).
      validate_trajectory(t, path);
      if (options.cylinder_radius > 0) {
        for (const Packing& p : t.frames)
          if (p.container.kind == Container::Kind::cylinder)
            throw UsageError("a cylinder radius was given but " + path + " already has a cylinder container");
        detail::apply_cylinder_option(t, options, path);
      }
      return t;
    }
    case Format::extxyz: return read_extxyz(path, options);
    case Format::dump: return read_lammps_dump(path, options);
    case Format::csv: return read_centres_csv(path, options);
    case Format::unknown: break;
  }
  throw InputError(path, "unknown format: expected .h5, .xyz, .dump/.lammpstrj/.liggghts or .csv (or such content)");
}

}  // namespace

Trajectory read_any(const std::string& path, const ReadOptions& options) {
  Trajectory t = read_one(path, options);
  for (Packing& p : t.frames) p.source = path;
  return t;
}

Trajectory read_any(const std::vector<std::string>& paths, const ReadOptions& options) {
  if (paths.empty()) throw UsageError("no input file given");
  if (paths.size() == 1) return read_any(paths.front(), options);
  for (const auto& p : paths)
    if (from_extension(p) != Format::dump && from_content(p) != Format::dump)
      throw InputError(p, "several inputs must all be LAMMPS/LIGGGHTS dumps (one trajectory, one file per step); "
                          "other formats take one file");
  const std::string source = paths.front() + " (and " + std::to_string(paths.size() - 1) + " more)";
  Trajectory t = read_lammps_dump_files(paths, options, source);
  for (Packing& p : t.frames) p.source = source;
  return t;
}

}  // namespace gx
