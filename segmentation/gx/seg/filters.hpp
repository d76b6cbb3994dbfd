// Image filters on gx::seg::Volume (no ITK types in this header).
#pragma once
#include <cstdint>
#include <vector>

#include "gx/seg/volume.hpp"

namespace gx::seg {

// Separable Gaussian convolution with a sampled, normalised kernel (radius ceil(4 sigma)), borders
// replicated. Exact for small sigma (used for the synthetic PSF). In place; OpenMP over lines.
void gaussian_blur(Volume& v, double sigma);

// ITK SmoothingRecursiveGaussianImageFilter (Deriche IIR: cost independent of sigma), in place.
void itk_smooth(Volume& v, double sigma);

// Euclidean distance (voxels) from every foreground voxel (mask != 0) to the nearest background
// voxel centre; 0 on background. ITK SignedMaurerDistanceMapImageFilter (exact EDT). The volume
// border is not background, so beads cut by the border keep their distance maxima.
std::vector<float> distance_map(const std::vector<uint8_t>& mask, int nx, int ny, int nz);

// Otsu threshold of the values where `use` is non-zero (all values if `use` is empty); 256 bins
// between the 0.1 and 99.9 percentiles.
double otsu_threshold(const std::vector<float>& values, const std::vector<uint8_t>& use);

}  // namespace gx::seg
