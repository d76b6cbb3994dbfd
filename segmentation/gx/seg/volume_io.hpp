// Reading XCT volumes: multi-page TIFF (8/16-bit integer, 32-bit float), numbered TIFF slice series
// (a printf pattern "slice_%04d.tif" or a folder of *.tif), NRRD (.nrrd/.nhdr), MetaImage
// (.mha/.mhd + raw). TIFF is read with libtiff so that the ImageJ description (`spacing=`, `unit=`),
// the resolution tags and OME-XML PhysicalSize* give the voxel size (ITK ignores them and reads
// multi-page TIFF with z spacing 1); NRRD/MHA go through ITK's ImageIO.
//
// Every problem is an InputError(file, problem): unreadable/truncated files, 2D images, RGB or
// multi-channel/4D stacks, non-finite values, and header sizes that would not fit in memory (the
// size is checked against the file size and the available memory before anything is allocated).
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "gx/seg/volume.hpp"

namespace gx::seg {

struct VolumeInfo {
  int nx = 0, ny = 0, nz = 0;
  int bits = 8;
  bool is_float = false;
  std::array<double, 3> spacing{1.0, 1.0, 1.0};
  std::string unit;  // empty: unknown
  bool spacing_known = false;
};

struct ReadVolumeOptions {
  int z_begin = 0;   // first page to read
  int z_end = -1;    // one past the last page (-1: to the end)
  // Bytes per voxel the caller will need in total (volume + working images); the check against
  // available memory uses it. 0: only the float volume itself (4).
  double bytes_per_voxel_budget = 0.0;
  // Upper bound on memory (bytes); 0: MemAvailable from /proc/meminfo.
  double memory_limit = 0.0;
};

// Header only (no voxel data): dimensions, type, voxel size.
VolumeInfo read_volume_info(const std::string& path);
Volume read_volume(const std::string& path, const ReadVolumeOptions& options = {});

// Writes a multi-page TIFF (8 or 16 bit unsigned, values clamped/rounded) with an ImageJ description
// (`spacing=`, `unit=`) and resolution tags, so that read_volume recovers the voxel size.
void write_tiff_stack(const std::string& path, const Volume& volume, int bits);

// The same TIFF written page by page, so that a volume larger than memory can be streamed to disk
// (xct-synth renders in z-chunks). `header` gives nx, ny, nz and the voxel size (its data is not
// used); pages come in z order, nx * ny values each (x fastest). The file appears under `path` only
// when commit() succeeds after all nz pages; otherwise the temporary is removed. BigTIFF when the
// pixel data exceed ~3.9 GB.
class TiffStackWriter {
 public:
  TiffStackWriter(const std::string& path, const Volume& header, int bits);
  TiffStackWriter(const TiffStackWriter&) = delete;
  TiffStackWriter& operator=(const TiffStackWriter&) = delete;
  ~TiffStackWriter();
  void write_page(const float* page);
  void commit();
  int pages_written() const { return k_; }

 private:
  struct Impl;
  Impl* impl_ = nullptr;
  int k_ = 0;
};

// Bytes of memory available to this process (MemAvailable, or the cgroup limit if lower).
double available_memory_bytes();
// Peak resident set size of this process (bytes).
double peak_rss_bytes();

}  // namespace gx::seg
