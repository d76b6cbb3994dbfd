// xct2centroids' pipeline as a compute object: XCT volume -> bead centres, radii, flags, container.
//
// Steps (voxel units; frame of the volume: x = column, y = row, z = page):
//  1. field of view: columns constant along z at the corners mark a circular FOV mask;
//  2. denoise: separable sampled Gaussian (sigma = denoise_sigma) in z-chunks, 16-bit codes of
//     the smoothed values; Otsu threshold inside the FOV (filters.hpp: no float copy of the volume);
//  3. container (container_fit): the wall is the ring where the z-fraction of foreground is ~1: its
//     inner edge is found on 360 rays and fitted with a circle per z-chunk (axis = line through the
//     chunk centres); the plate is the run of slices at the bottom whose fraction inside the wall is
//     ~1, its top face where that fraction crosses 1/2. Wall, plate and everything outside are
//     removed from the mask (a plain Otsu keeps the wall and yields ~1000 false beads);
//  4. seeds: exact distance map of the mask (16-bit squared, filters.hpp); local maxima >= R/2 in descending order with
//     non-maximum suppression within 0.65 D (beads do not overlap, so two seeds closer than that
//     are one bead): this splits touching beads without a watershed;
//  5. expected diameter: from the distance-map maxima unless given, then the median fitted one;
//  6. sub-voxel fit (subvoxel_fit.hpp): blurred-sphere grey-value model with neighbours, 3 sweeps:
//     the start radius from a ~300-seed subset, a coarse first sweep on 1/4 of the voxels, then
//     Gauss-Seidel sweeps on the edge shell (1/3 of its voxels, then all) refitting only beads whose
//     neighbourhood changed; implausible fits and duplicates removed in between;
//  7. flags: cut (sphere crosses the scan border or the FOV circle), wall (reaches the inner wall),
//     bottom (reaches the plate); fit quality = contrast / residual rms;
//  8. container frame: axis z along the fitted axis, origin at the plate-top centre; without a
//     visible container, from the beads (circle around the outermost beads, bottom = lowest bead).
#pragma once
#include <string>
#include <vector>

#include "gx/packing.hpp"
#include "gx/seg/subvoxel_fit.hpp"
#include "gx/seg/volume.hpp"

namespace gx::seg {

struct SegParams {
  double diameter_vox = 0;       // expected bead diameter (voxels); 0: estimate from the data
  double denoise_sigma = 1.0;    // voxels
  bool detect_container = true;  // false: container from the beads only
  int sweeps = 3;
  int max_iterations = 15;
  double min_quality = 1.5;      // fits with contrast/rms below this are rejected
  bool verbose = true;           // progress on stderr
};

struct ContainerFit {
  bool wall_found = false, plate_found = false, from_beads = false;
  Vec3 axis_point = Vec3::Zero();     // voxel coordinates of the full scan, at z index 0
  Vec3 axis_dir = Vec3(0, 0, 1);      // unit, voxel coordinates
  double r_inner = 0, r_outer = 0;    // voxels
  double s_plate = 0;                 // plate top along the axis from axis_point (voxels)
  bool fov_found = false;
  double fov_x = 0, fov_y = 0, fov_r = 0;
  double threshold = 0;
  int wall_rays = 0;                  // rays that found the wall edge (of 360 per chunk)
  double wall_rms = 0;                // circle-fit residual rms (voxels)
};

struct Bead {
  SphereFit fit;        // voxel coordinates of the full scan (z includes volume.z0)
  uint32_t flags = 0;   // ParticleFlag bits
  Vec3 container_pos = Vec3::Zero();  // container frame, voxel-size units (multiply by voxel size)
};

class SegPipeline {
 public:
  explicit SegPipeline(SegParams params) : p_(params) {}
  // Runs everything on `volume` (z0/nz_total honoured for the border flags).
  void compute(const Volume& volume);
  // Container-frame transform with a given container (slabs use the full-scan fit).
  void set_container(const ContainerFit& c) { container_ = c; have_container_ = true; }

  const std::vector<Bead>& beads() const { return beads_; }
  const ContainerFit& container() const { return container_; }
  double diameter_vox() const { return diameter_; }
  double seconds() const { return seconds_; }
  int seeds() const { return n_seeds_; }
  int rejected() const { return n_rejected_; }


 private:
  SegParams p_;
  ContainerFit container_;
  bool have_container_ = false;
  std::vector<Bead> beads_;
  double diameter_ = 0, seconds_ = 0;
  int n_seeds_ = 0, n_rejected_ = 0;
};

// Flags (cut/wall/bottom) and container-frame positions of beads in full-scan voxel coordinates;
// sorts the beads by container-frame z, y, x.
void assign_flags(std::vector<Bead>& beads, const ContainerFit& container, int nx, int ny, int nz_total);

// Container frame coordinates (voxel units) of a point in voxel coordinates of the full scan.
Vec3 to_container_frame(const ContainerFit& c, const Vec3& p);

// Beads as a packing in the container frame, lengths = voxels x `length_per_voxel` (metres per
// voxel, or 1 to keep voxel units): ids 1..N, flags, fit quality and input voxel coordinates as fields.
Packing beads_to_packing(const std::vector<Bead>& beads, const ContainerFit& container, double diameter_vox,
                         double length_per_voxel);

}  // namespace gx::seg
