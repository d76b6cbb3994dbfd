// Image filters on gx::seg::Volume (no ITK types in this header).
#pragma once
#include <cstdint>
#include <memory>
#include <vector>

#include "gx/seg/volume.hpp"

namespace gx::seg {

// Separable Gaussian convolution with a sampled, normalised kernel (radius ceil(4 sigma)), borders
// replicated. Exact for small sigma (used for the synthetic PSF). In place; OpenMP over lines.
void gaussian_blur(Volume& v, double sigma);

// The sampled, normalised kernel of gaussian_blur: weights w[i + radius], i in [-radius, radius],
// radius = max(1, ceil(4 sigma)) (returned in `radius`).
std::vector<double> gaussian_kernel(double sigma, int& radius);

// ITK SmoothingRecursiveGaussianImageFilter (Deriche IIR: cost independent of sigma), in place.
void itk_smooth(Volume& v, double sigma);

// Denoise and threshold without a smoothed float copy: mask = smoothed > t where `inside` (one value
// per xy pixel, non-zero inside the field of view), t = Otsu threshold of the smoothed values inside
// (or `fixed_threshold` when finite). Returns t. The smoothing is the sampled separable Gaussian of
// gaussian_blur (radius ceil(4 sigma), borders replicated), computed in z-chunks of a few pages;
// for the Otsu threshold the smoothed values are held as 16-bit codes of the volume's grey range
// (2 bytes per voxel, resolution range / 65535), none when the threshold is fixed.
double smooth_threshold(const Volume& v, double sigma, const std::vector<uint8_t>& inside, double fixed_threshold,
                        std::vector<uint8_t>& mask);

// Distance map: for every foreground voxel (mask != 0) the Euclidean distance (voxels) from its
// centre to the centre of the nearest contour voxel, where the contour is the set of foreground
// voxels with a background voxel among their 26 neighbours; 0 on the contour and on background.
// This is exactly the inside of ITK's SignedMaurerDistanceMapImageFilter (fully connected
// contour), which the seeding thresholds and the R estimate of seg_pipeline were tuned on; note it
// is NOT "distance to the background minus one" (that differs by up to sqrt(3) - 1 per voxel, +0.3
// on average, and lost 2 of 200 seeds in tests/cli/seg_roundtrip.sh). Exact (separable squared
// EDT, Felzenszwalb & Huttenlocher 2012), stored as saturating 16-bit squared distances: exact up to
// 255 voxels (2 bytes per voxel). The volume border is not background, so beads cut by the border
// keep their distance maxima.
struct DistanceMap {
  std::vector<uint16_t> d2;  // squared distance to the nearest contour voxel centre, saturated at 65535
  std::vector<float> lut;    // sqrt(d2)
  float operator[](std::size_t i) const { return lut[d2[i]]; }
};
DistanceMap distance_map(const std::vector<uint8_t>& mask, int nx, int ny, int nz);

// Otsu threshold of the values where `use` is non-zero (all values if `use` is empty); 256 bins
// between the 0.1 and 99.9 percentiles.
double otsu_threshold(const std::vector<float>& values, const std::vector<uint8_t>& use);

}  // namespace gx::seg
