// Quality-check images (OpenCV PNGs): grey-value slices with every detected bead's section drawn
// (circle of radius sqrt(R^2 - d^2) where the slice cuts the fitted sphere at distance d from its
// centre), colour-coded by flag (green: interior, red: cut, blue: wall, yellow: bottom, magenta:
// wall+bottom), the fitted container wall in cyan; plus a histogram of the fitted diameters.
// Files: xy_zNNNN.png (the central and four more z slices), xz_central.png, yz_central.png,
// diameter_histogram.png (vertical sections drawn with z up). Grey values are stretched between the 0.5 and 99.5 percentiles.
#pragma once
#include <string>
#include <vector>

#include "gx/seg/seg_pipeline.hpp"
#include "gx/seg/volume.hpp"

namespace gx::seg {

// Returns the paths written. Throws gx::Error if the folder cannot be created or written.
std::vector<std::string> write_qa_images(const std::string& folder, const Volume& volume,
                                         const std::vector<Bead>& beads, const ContainerFit& container,
                                         double voxel_size, const std::string& unit);

}  // namespace gx::seg
