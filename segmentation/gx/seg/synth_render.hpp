// Rendering a packing as a realistic XCT volume (xct-synth), with the ground truth.
//
// Model (grey values before noise, voxel units): I(x) = [mu_pore + (mu_bead - mu_pore) O_b(x) +
// (mu_wall - mu_pore) O_w(x)] * C(rho_rot), blurred by an isotropic Gaussian PSF (sigma = blur), plus
// ring artefacts R(rho_rot), Poisson noise (counts = I * poisson_scale) and Gaussian noise (sd =
// noise), outside the circular field of view set to 0, then cropped and rounded. O_b is the exact
// partial-volume occupancy of the spheres (each voxel split into ss x ss sub-columns whose chord
// through the sphere is integrated analytically along z), O_w that of the cylinder wall (inner radius
// R_c, thickness wall_thickness) and of the bottom plate (thickness plate_thickness, its top face at
// the container-frame z = 0). C = 1 - cupping (1 - rho_rot^2 / R_fov^2) darkens the centre like beam
// hardening. Rings are centred on the rotation axis (offset from the container axis by
// rotation_offset): random thin circles of amplitude ~N(0, rings). Defaults look like the ALS
// bead-pack slices (bead 172, pore 84, CNR ~6.5 with rings).
//
// Geometry: voxel size = mean bead diameter / voxels_per_diameter; the container axis is the volume's
// z axis through the centre of the xy plane; z index 0 is below the plate (a margin of `margin_z`
// voxels). Truth: centres in the container frame (packing units) and in voxel index coordinates of
// the cropped output.
#pragma once
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "gx/packing.hpp"
#include "gx/seg/volume.hpp"

namespace gx::seg {

struct SynthParams {
  double voxels_per_diameter = 16.0;
  double blur = 0.8;            // PSF sigma (voxels)
  double noise = 4.0;           // Gaussian noise sd (grey)
  double poisson_scale = 0.0;   // counts per grey unit for Poisson noise; 0: none
  double rings = 0.0;           // ring amplitude sd (grey)
  double rotation_offset = 0.0; // distance of the rotation axis from the container axis (voxels)
  double cupping = 0.0;         // relative darkening of the centre
  bool fov_mask = false;        // zero outside the inscribed circle (reconstruction field of view)
  bool container = true;        // render the wall and plate (only for cylinder packings)
  double wall_thickness = 0.3;  // in bead diameters
  double plate_thickness = 0.5; // in bead diameters
  double mu_pore = 84, mu_bead = 172, mu_wall = 150, mu_air = 84;
  int margin_xy = 4, margin_z = 3;  // voxels of air around the container
  double headroom = 0.3;            // container wall above the top bead (bead diameters)
  int crop_z0 = 0, crop_z1 = -1;    // z-range of the output (voxels of the uncropped volume)
  int crop_xy = 0;                  // voxels removed from each side in x and y
  int bits = 8;
  int supersampling = 6;
  uint64_t seed = 7;
  double physical_diameter_mm = 0.0;  // dimensionless packings: mean diameter in mm (0: keep units)
  // Pages rendered at a time by render_synthetic_pages (0: as many as fit in ~1 GiB of float
  // pages, at least one bead diameter). Any value gives the same voxels: it only bounds memory.
  int chunk_pages = 0;
};

struct SynthTruth {
  std::vector<int64_t> id;
  Vec3List centre_vox;     // voxel index coordinates of the output volume
  std::vector<double> radius_vox;
  Vec3List centre_mm;      // container frame, mm (or packing units if dimensionless)
  std::vector<double> radius_mm;
  double voxel_size_mm = 0;
  // container axis in voxel coordinates: (cx, cy); bottom plate top face at z_plate
  double axis_x = 0, axis_y = 0, z_plate = 0, container_radius_vox = 0;
};

// Renders `packing` (positions in its units, container frame). Throws UsageError on bad params.
Volume render_synthetic(const Packing& packing, const SynthParams& params, SynthTruth* truth);

// The same rendering streamed in z: `begin(header)` is called once with the output's dimensions and
// voxel size (no data), then `page(k, values)` for k = 0 .. nz-1 in order, nx * ny values each (x
// fastest). Memory is bounded by about (chunk_pages + 2 ceil(4 blur) + 2) float pages of the
// uncropped volume, not by the volume: the occupancy and grey values are made chunk by chunk (beads
// in their input order, so every voxel sums the same floats in the same order), blurred in x and y
// per page, in z from a sliding window of pages (the kernel and replicated borders of
// gaussian_blur), and the noise is drawn page by page from one generator in the voxel order of
// render_synthetic; the voxels are bit-identical to render_synthetic's.
using SynthHeaderFn = std::function<void(const Volume& header)>;
using SynthPageFn = std::function<void(int k, const float* page)>;
void render_synthetic_pages(const Packing& packing, const SynthParams& params, SynthTruth* truth,
                            const SynthHeaderFn& begin, const SynthPageFn& page);

// Writes truth as CSV: id,x,y,z,r (mm, container frame),x_vox,y_vox,z_vox,r_vox,inside (centre inside
// the volume: 1/0).
void write_truth_csv(const std::string& path, const SynthTruth& truth, const Volume& volume);

}  // namespace gx::seg
