// Steps shared by the text readers (extended XYZ, LAMMPS dump, CSV): provenance, the
// --cylinder-radius container option, the data bounding box, validation. Internal to gx::io.
#pragma once
#include <string>

#include "gx/formats.hpp"

namespace gx::detail {

// Provenance of data read from `path`: input_path and its SHA-256.
Provenance input_provenance(const std::string& path);

// Default radius from ReadOptions in metres (0 when none was given).
double default_radius_m(const ReadOptions& options);

// Container::box of a none/cylinder container holds the data's bounding box (centres +- radius).
void set_bounding_box(Packing& p);

// Applies ReadOptions::cylinder_radius (> 0): every non-periodic frame gets a cylinder container
// of that radius (in options.length_unit), axis z through x = y = 0. The data must already be in
// the container frame: a centre outside the cylinder is an InputError. A periodic box with a
// cylinder radius is a UsageError.
void apply_cylinder_option(Trajectory& t, const ReadOptions& options, const std::string& source);


// Cylinder option, bounding boxes, then (validate) validate_trajectory(t, source).
void finish_trajectory(Trajectory& t, const ReadOptions& options, const std::string& source, bool validate = true);

}  // namespace gx::detail
