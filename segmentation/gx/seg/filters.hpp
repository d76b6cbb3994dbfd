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

// ITK SmoothingRecursiveGaussianImageFilter (Deriche IIR: cost independent of sigma), in place.
void itk_smooth(Volume& v, double sigma);

// Denoise (as itk_smooth) and threshold without keeping a smoothed copy: mask = smoothed > t where
// `inside` (one value per xy pixel, non-zero inside the field of view), t = Otsu threshold of the
// smoothed values inside (or `fixed_threshold` when finite). Returns t.
double smooth_threshold(const Volume& v, double sigma, const std::vector<uint8_t>& inside, double fixed_threshold,
                        std::vector<uint8_t>& mask);

// A distance map held in ITK's own buffer (no copy): index like a vector.
struct DistanceMap {
  std::shared_ptr<void> keep;
  const float* data = nullptr;
  float operator[](std::size_t i) const { return data[i]; }
};

// Euclidean distance (voxels) from every foreground voxel (mask != 0) to the nearest background
// voxel centre; 0 on background. ITK SignedMaurerDistanceMapImageFilter (exact EDT). The volume
// border is not background, so beads cut by the border keep their distance maxima.
DistanceMap distance_map(const std::vector<uint8_t>& mask, int nx, int ny, int nz);

// Otsu threshold of the values where `use` is non-zero (all values if `use` is empty); 256 bins
// between the 0.1 and 99.9 percentiles.
double otsu_threshold(const std::vector<float>& values, const std::vector<uint8_t>& use);

}  // namespace gx::seg
