// A scalar 3D grey-value volume in memory (no ITK types: this header is included by other modules).
//
// Layout: x fastest (column), then y (row), then z (page): value(i, j, k) = data[(k * ny + j) * nx + i].
// Index coordinates: the centre of voxel (i, j, k) is at (i, j, k). `z0` is the index of the first
// stored page in the full scan (slab processing reads a z-range only).
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace gx::seg {

struct Volume {
  int nx = 0, ny = 0, nz = 0;
  int z0 = 0;         // first page of this (sub-)volume in the full scan
  int nz_total = 0;   // pages of the full scan (== nz unless a z-range was read)
  std::vector<float> data;
  std::array<double, 3> spacing{1.0, 1.0, 1.0};  // voxel size along x, y, z in `unit`
  std::string unit;                            // "mm", "um", ...; empty: voxel size unknown
  bool spacing_known = false;
  std::string source;                          // file it came from
  int bits = 8;                                // bits per sample of the input (8, 16, 32)
  bool is_float = false;

  std::size_t size() const { return static_cast<std::size_t>(nx) * ny * nz; }
  std::size_t index(int i, int j, int k) const {
    return (static_cast<std::size_t>(k) * ny + j) * nx + i;
  }
  float at(int i, int j, int k) const { return data[index(i, j, k)]; }
  float& at(int i, int j, int k) { return data[index(i, j, k)]; }
};

}  // namespace gx::seg
