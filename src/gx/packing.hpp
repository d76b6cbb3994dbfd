// The packing: one frame of N spheres with their container, and a trajectory of frames.
//
// Units: SI internally (positions and radii in metres, velocities in m/s, time in s). Inputs in
// other units are converted by the readers; `length_unit` records the unit the data came in.
// Dimensionless inputs (the fixtures, d = 1) are read as metres unchanged: every order metric is
// scale-free, so nothing depends on that choice except the printed units.
//
// Frame: for a cylinder container, the container frame: axis z, origin at the centre of the bottom
// plate, the bed above z = 0. For a box, the box's own axes.
#pragma once
#include <Eigen/Core>

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <vector>

namespace gx {

using Vec3 = Eigen::Vector3d;
using Vec3List = std::vector<Vec3, Eigen::aligned_allocator<Vec3>>;

// Cylindrical container in its own frame: axis = z, bottom plate at z = 0, lid at lid_z (NaN: no lid).
struct Cylinder {
  double radius = 0.0;   // inner radius (m)
  double height = std::numeric_limits<double>::quiet_NaN();  // container height (m); NaN: unknown/open
  double lid_z = std::numeric_limits<double>::quiet_NaN();   // lid plate position (m); NaN: no lid
};

// Axis-aligned box, optionally periodic per axis (minimum-image bonds on periodic axes).
struct Box {
  Vec3 lo = Vec3::Zero();
  Vec3 hi = Vec3::Zero();
  std::array<bool, 3> periodic{false, false, false};
  Vec3 edges() const { return hi - lo; }
  bool any_periodic() const { return periodic[0] || periodic[1] || periodic[2]; }
};

struct Container {
  enum class Kind { none, cylinder, box };
  Kind kind = Kind::none;
  Cylinder cylinder;
  Box box;  // for Kind::box; for none/cylinder it may hold the bounding box of the data (non-periodic)

  static Container make_cylinder(double radius, double height = std::numeric_limits<double>::quiet_NaN()) {
    Container c;
    c.kind = Kind::cylinder;
    c.cylinder.radius = radius;
    c.cylinder.height = height;
    return c;
  }
  static Container make_box(const Vec3& lo, const Vec3& hi, std::array<bool, 3> periodic) {
    Container c;
    c.kind = Kind::box;
    c.box.lo = lo;
    c.box.hi = hi;
    c.box.periodic = periodic;
    return c;
  }
  bool periodic() const { return kind == Kind::box && box.any_periodic(); }
};

struct Provenance {
  std::string tool;          // program that wrote the data, e.g. "xct2centroids"
  std::string version;       // granxtal version
  std::string command_line;  // full command line
  std::string input_path;    // the input it read (may be empty)
  std::string input_sha256;  // checksum of that input (may be empty)
  std::string created;       // ISO 8601 UTC time of writing
};

// Per-particle bit flags (segmentation and region results).
enum ParticleFlag : uint32_t {
  kFlagCut = 1u << 0,     // cut by the volume border / field of view: excluded from statistics
  kFlagWall = 1u << 1,    // touches the cylindrical wall
  kFlagBottom = 1u << 2,  // touches the bottom plate
  kFlagTop = 1u << 3,     // at the free top surface or lid
};

// One frame of a packing.
struct Packing {
  Vec3List position;            // N, metres
  std::vector<double> radius;   // N, metres, > 0
  std::vector<int64_t> id;      // N, unique
  Vec3List velocity;            // N or empty (no velocities)
  std::vector<uint32_t> flags;  // N or empty (no flags): ParticleFlag bits
  int64_t step = 0;
  double time = 0.0;            // s
  Container container;
  std::string length_unit = "m";  // unit of the source data before conversion to metres
  Provenance provenance;
  std::string source;  // the file this frame was read from (set by read_any; names it in messages)

  // Per-particle results and per-frame scalars attached by the analysis (names as in docs/formats.md:
  // q4 q6 w4 w6 s6 f6 gt phi_voronoi ...; class and region are integers).
  std::map<std::string, std::vector<double>> fields;
  std::map<std::string, std::vector<int32_t>> int_fields;
  std::map<std::string, double> observables;  // F6, F6_cw, F6_bw, F6_core, packing_fraction, ...
  // Unit of a field or observable in H5MD notation ("m", "m2 s-2", "J"), by name; a name that is
  // not here is dimensionless. Written as the `unit` attribute of its dataset and read back.
  std::map<std::string, std::string> units;

  std::size_t size() const { return position.size(); }
  bool has_velocity() const { return !velocity.empty(); }
};

// Axis-aligned bounds of a frame (metres, non-periodic): a box container's box; for a cylinder the
// union of the container ([-R, R]^2 x [0, lid or height]) and the spheres; for no container the
// spheres' bounding box (centre +- radius); bounds already set in container.box (hi > lo on every
// axis, e.g. read from a file) are kept. What box_lo/box_hi, the dump's BOX BOUNDS and the
// container's lo/hi record.
Box frame_bounds(const Packing& frame);

// T frames of the same N particles (ids in the same order in every frame) plus run parameters.
struct Trajectory {
  std::vector<Packing> frames;
  // Effective configuration of the run that produced it (flattened "section.key" -> value text).
  std::map<std::string, std::string> parameters;
};

}  // namespace gx
