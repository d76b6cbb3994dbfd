// Per-particle Voronoi cells bounded by the container: the local packing fraction of
// docs/metrics.md "Packing fraction": phi_i = V_particle / V_cell = (4/3 pi r_i^3) / V_cell.
//
// Method (voro++ style, no Delaunay): each cell starts as the container's bounding box around the
// particle and is clipped by the bisector half-space of every neighbour candidate, nearest first.
// Candidates come from a cell list: first every point within 1.9 mean spacings (sorted by a
// counting sort on d^2), then, for cells still larger, shells of doubling radius. A candidate is
// skipped once it lies beyond 2 R_max (R_max = largest vertex distance of the current cell: its
// bisector cannot reach the cell); the cell is final when every point within 2 R_max is applied.
// Two exact convex-polyhedron clippers: the fast FastCell in voronoi.cpp (the dual triangulation of
// Ray, Sokolov, Lefebvre & Levy 2018, "Meshless Voronoi on the GPU": one triangle of plane indices
// per vertex, vectorised vertex tests, local updates) and the face-list ConvexCell below, used
// when the fast one meets a degenerate patch, for Kind::none and with face_clipper. Vertices
// within 1e-10 of the block size of a plane count as on it, so degenerate lattices (FCC, simple
// cubic) give exact cells.
// CGAL's Delaunay triangulation is not used: the cell list gives the same neighbour candidates
// with no triangulation to build and store, and the walls need the clipper anyway.
// Speed (bench/bench_voronoi.cpp, bench/voronoi_vs_voropp.sh): one thread ~5.0-5.3x voro++ 0.4.6
// on random points (1e5 points, end to end: ~0.31 s wall / 0.30 s user CPU vs ~1.61 s / 1.59 s).
// Branch mispredictions and chains of dependent loads cost as much as arithmetic here, so the
// hot loops (candidate gathering, the boundary of the removed patch) are branch free and the
// long chains (a row's range of points, the walk around the removed patch) are kept off the
// paths that the next step waits on. Cells are independent, so it scales with the OpenMP
// threads. Memory is linear in N (positions sorted by block, ~N/3 blocks, per-thread scratch).
//
// Boundaries (container frame: axis z, origin at the bottom-plate centre):
// - cylinder: bottom plate z = 0; cylindrical wall approximated by tangent planes of a regular
//   polygon with N sides (N a multiple of 1024) circumscribed about the circle, applied only where the
//   cell pokes out of the circle. N is chosen from `cylinder_gap` (largest radial gap between the
//   polygon and the circle, in units of the mean diameter d, default 1e-6 d). The polygon lies
//   outside the circle, so wall cells are too large by at most gap * (area of the cell's wall face):
//   relative error <= 1e-6 for the cells of a packing (wall face area <= ~1.5 d^2, V_cell >= ~0.9 d^3
//   at the wall). The sum of the cell volumes is exactly the polygonal prism N R^2 tan(pi/N) * H,
//   which exceeds pi R^2 H by pi^2 / (3 N^2) relative.
// - top: the lid plane at lid_z when the container has one, else `top_z` when given, else the
//   estimated bed surface z_top = max_i (z_i + r_i); cells with a face on an estimated top plane get
//   status `estimated_boundary` (their volume depends on that estimate).
// - box: non-periodic faces are walls; periodic axes use periodic images as neighbour candidates.
// - none: the boundary is unknown. Cells are clipped by the data's bounding box grown by the largest
//   radius; a cell that reaches that box (every unbounded cell, i.e. every convex-hull particle, and
//   any cell reaching beyond the sampled volume) gets status `cut_unknown` and NaN volume.
// A particle whose centre lies outside its container gets status `failed` and NaN volume.
#pragma once
#include <array>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include "gx/packing.hpp"

namespace gx::ana {

enum class CellStatus : uint8_t {
  ok = 0,                  // bounded by neighbours and known walls
  estimated_boundary = 1,  // has a face on the estimated top surface (volume valid for that estimate)
  cut_unknown = 2,         // reaches an unknown boundary: volume NaN
  failed = 3,              // centre outside the container or a numerical failure: volume NaN
};
const char* cell_status_name(CellStatus s);

// Face labels in the neighbour lists: j >= 0 a particle (periodic images carry j), or a wall code.
enum FaceLabel : int64_t {
  kFaceBottom = -1,        // plate z = 0 (cylinder)
  kFaceLid = -2,           // lid plane / given top_z
  kFaceEstimatedTop = -3,  // estimated bed surface
  kFaceCylinder = -4,      // cylindrical wall (tangent polygon)
  kFaceBoxWall = -5,       // non-periodic box face
  kFaceUnknown = -6,       // bounding box of the data (Kind::none)
  kFaceArtificial = -7,    // start cube on periodic axes; never survives in a correct cell
};

struct VoronoiOptions {
  bool store_neighbours = false;  // keep each cell's face list (label, area)
  double cylinder_gap = 1e-6;     // largest polygon-to-circle gap, units of the mean diameter
  double top_z = std::numeric_limits<double>::quiet_NaN();  // NaN: lid_z, else max(z + r)
  int threads = 0;                // OpenMP threads; 0 = default
  bool face_clipper = false;      // always use the face-list ConvexCell (slower; cross-checks)
};

class VoronoiCells {
 public:
  explicit VoronoiCells(VoronoiOptions options = {});
  // positions in the container frame (metres), radii > 0 (m). Periodic boxes wrap positions.
  // Throws gx::InputError on size mismatch, non-finite input, non-positive radii, bad containers.
  void compute(const Vec3List& positions, const std::vector<double>& radii, const Container& container);

  const std::vector<double>& volume() const { return volume_; }               // m^3; NaN unless ok/estimated
  const std::vector<double>& packing_fraction() const { return phi_; }        // (4/3 pi r^3) / V_cell
  const std::vector<int32_t>& num_faces() const { return faces_; }            // faces of area > 0
  const std::vector<CellStatus>& status() const { return status_; }
  // Face lists (only with store_neighbours): faces of cell i are [offsets[i], offsets[i+1]).
  const std::vector<int64_t>& neighbour_offsets() const { return nb_offsets_; }
  const std::vector<int64_t>& neighbour_labels() const { return nb_labels_; }  // j or FaceLabel
  const std::vector<double>& face_areas() const { return nb_areas_; }          // m^2
  int cylinder_segments() const { return cylinder_segments_; }  // N of the tangent polygon (0: none)
  double top_plane_z() const { return top_z_used_; }            // top plane used (NaN: none)
  std::size_t count(CellStatus s) const;
  // Cells the fast dual clipper gave up on (degenerate patch) and the face-list clipper redid.
  std::size_t robust_fallbacks() const { return fallbacks_; }

 private:
  VoronoiOptions options_;
  std::vector<double> volume_, phi_;
  std::vector<int32_t> faces_;
  std::vector<CellStatus> status_;
  std::vector<int64_t> nb_offsets_, nb_labels_;
  std::vector<double> nb_areas_;
  int cylinder_segments_ = 0;
  std::size_t fallbacks_ = 0;
  double top_z_used_ = std::numeric_limits<double>::quiet_NaN();
};

// One convex polyhedron clipped by half-spaces n.x <= h (exposed for tests and other tools).
// Coordinates are relative to a reference point (the particle centre) for precision.
class ConvexCell {
 public:
  // Axis-aligned box [lo, hi] with a label per face: -x, +x, -y, +y, -z, +z.
  void init_box(const Vec3& lo, const Vec3& hi, const std::array<int64_t, 6>& labels, double eps);
  // Keeps {x : n.x <= h}; n need not be unit (eps is scaled by |n|). Returns true if the cell changed.
  // An empty result sets empty() (the reference point was outside the half-space).
  bool clip(const Vec3& n, double h, int64_t label);
  // Would clip() change the cell? (some vertex strictly outside)
  bool cuts(const Vec3& n, double h) const;
  double volume() const;
  double max_radius2() const { return max_r2_; }  // largest |v|^2
  bool empty() const { return empty_; }
  bool failed() const { return failed_; }
  int num_faces() const { return static_cast<int>(flabel_.size()); }
  int64_t face_label(int f) const { return flabel_[f]; }
  double face_area(int f) const;
  // Distance from the reference point (origin) to face f (a convex polygon).
  double face_distance(int f) const;
  int num_vertices() const { return static_cast<int>(v_.size()); }
  const Vec3& vertex(int k) const { return v_[k]; }
  template <class F>
  void for_each_vertex(F&& f) const {
    for (const auto& p : v_) f(p);
  }
  // (label, area) of every face.
  void faces(std::vector<std::pair<int64_t, double>>& out) const;
  int face_begin(int f) const { return fstart_[f]; }
  int face_end(int f) const { return fstart_[f + 1]; }
  int face_vertex(int k) const { return fv_[k]; }

 private:
  Vec3List v_, v2_;
  std::vector<int> fv_, fstart_, fv2_, fstart2_;
  std::vector<int64_t> flabel_, flabel2_;
  std::vector<double> s_;
  std::vector<int> remap_;
  std::vector<std::array<int, 3>> xcache_;  // (inside vertex, outside vertex, new vertex)
  std::vector<std::array<int, 2>> newedges_;
  std::vector<int> chain_;
  double eps_ = 0.0;
  double max_r2_ = 0.0;
  bool empty_ = false, failed_ = false;
};

}  // namespace gx::ana
