// Import and export of packings in the formats users have: extended XYZ, LAMMPS/LIGGGHTS text
// dumps, CSV of centres, our H5MD files; export to VTP/PVD (ParaView) and LAMMPS dump (OVITO).
#pragma once
#include <string>
#include <vector>

#include "gx/packing.hpp"

namespace gx {

struct ReadOptions {
  // Unit of lengths in text inputs that carry none: "m", "mm", "um", "cm", or "1"/"d" (taken as is).
  std::string length_unit = "m";
  // CSV without an r column, xyz without radius/diameter: this radius (in length_unit); <= 0: error.
  double default_radius = 0.0;
  // Container for text formats that have none: cylinder radius (length_unit); <= 0: keep as read.
  double cylinder_radius = 0.0;
};

// Reads any importable file. Format by extension and content: .h5/.hdf5/.h5md -> H5MD;
// .xyz/.extxyz -> extended XYZ; .dump/.lammpstrj/.liggghts or a LAMMPS "ITEM: TIMESTEP" header ->
// LAMMPS dump (several frames per file; a printf-like pattern "dump.%d" or glob "dump.*" reads one
// file per step, ordered by step); .csv -> CSV of centres. Throws InputError with the file named.
Trajectory read_any(const std::string& path, const ReadOptions& options = {});

Trajectory read_extxyz(const std::string& path, const ReadOptions& options = {});
Trajectory read_lammps_dump(const std::string& path_or_pattern, const ReadOptions& options = {});
// Several dump files, one or more steps each (what the shell makes of `dump.*`), as one trajectory
// ordered by step; a step held twice is an error. `source` names the input in messages.
Trajectory read_lammps_dump_files(const std::vector<std::string>& files, const ReadOptions& options,
                                  const std::string& source);
// Inputs as users type them: one path (any format, or a quoted dump pattern), or a list of dump
// files as the shell expands an unquoted pattern (read_lammps_dump_files).
Trajectory read_any(const std::vector<std::string>& paths, const ReadOptions& options = {});
Trajectory read_centres_csv(const std::string& path, const ReadOptions& options = {});
// The files a quoted pattern names ("runs/*.h5", "dump.%d": wildcards in the file name only),
// sorted; a path that exists, or has no wildcard, is itself. InputError when nothing matches.
std::vector<std::string> expand_file_pattern(const std::string& path_or_pattern);

// VTP: one PolyData of points with a `radius` array, velocities, flags and every field/int_field.
void write_vtp(const std::string& path, const Packing& frame);
// PVD collection pointing to one VTP per frame (files NAME_0000.vtp ... beside it).
void write_pvd(const std::string& path, const Trajectory& trajectory);
struct DumpWriteOptions {
  // Write "ITEM: TIME" before each "ITEM: TIMESTEP", as LAMMPS `dump_modify time yes` does. Off by
  // default, like LAMMPS: MDAnalysis 2.4's LAMMPSDUMP reader expects ITEM: TIMESTEP first and
  // fails on the extra item. Frames whose times are all 0 never get it.
  bool time = false;
};
// LAMMPS text dump ("ITEM: ATOMS id type x y z radius [vx vy vz] fields..."), all frames. LAMMPS
// needs atom ids >= 1: when frame 0 has an id < 1 every id is written as id + lammps_id_offset().
void write_lammps_dump(const std::string& path, const Trajectory& trajectory, const DumpWriteOptions& options = {});
// 0 when every id of the frame is >= 1, else 1 - (smallest id): what write_lammps_dump adds.
int64_t lammps_id_offset(const Packing& frame);
// CSV of centres: id,x,y,z,r (metres unless unit_scale given: value written = metres / scale).
void write_centres_csv(const std::string& path, const Packing& frame, double unit_scale = 1.0);

// Checks every invariant of a packing and throws InputError(source, problem) on the first failure:
// sizes agree, finite positions/velocities, radius > 0, unique ids, no coincident particles (names
// the ids).
void validate_packing(const Packing& packing, const std::string& source);
// Same for a trajectory: N and ids equal in every frame.
void validate_trajectory(const Trajectory& trajectory, const std::string& source);

// Metres per unit for "m", "mm", "um", "cm", "1", "d"; throws UsageError for others.
double metres_per_unit(const std::string& unit);
// SHA-256 of a file, hex (provenance).
std::string sha256_file(const std::string& path);
std::string utc_now_iso8601();

}  // namespace gx
