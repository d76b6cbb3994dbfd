// The project's one HDF5 layout (H5MD 1.1 based) for exp.h5 (one frame) and sim.h5 (T frames).
// The exact profile is docs/formats.md. Readers validate everything they read and throw
// gx::InputError(file, problem) naming the dataset at fault.
#pragma once
#include <memory>
#include <string>

#include "gx/packing.hpp"

namespace gx {

// Writes the whole trajectory to `path` through a temporary file and a rename.
// Profile of the file written: granxtal (SI units, /particles/all; docs/formats.md) or mdanalysis
// (the same layout under /particles/trajectory in nm, ps and nm/ps, the units MDAnalysis' H5MD
// reader knows, so that mda.Universe("x.h5md") opens it; read back by read_h5md as SI).
enum class H5mdProfile { granxtal, mdanalysis };
void write_h5md(const std::string& path, const Trajectory& trajectory, H5mdProfile profile = H5mdProfile::granxtal);

// Reads every frame of an H5MD file written by us or compatible (read_h5md_frame reads one).
// Throws InputError for non-HDF5/truncated files, missing datasets, wrong shapes, N changing
// between frames, NaN/Inf, non-positive radii.
// default_radius (m, > 0): every particle's radius when the file has none (MDAnalysis writes none).
Trajectory read_h5md(const std::string& path, double default_radius = 0.0);
// Number of frames without reading them.
std::size_t count_h5md_frames(const std::string& path);
Packing read_h5md_frame(const std::string& path, std::size_t frame_index);

// Streaming writer for long runs (demsim): frames are appended to chunked, extendible datasets and
// the file is flushed after each append, so a killed run leaves a readable file holding every
// frame appended before. Per-frame fields/observables present in the first frame are written for
// every frame.
class H5mdStreamWriter {
 public:
  // Creates (truncate=true) or re-opens for appending (truncate=false, used by resume; frames after
  // `keep_frames` are dropped so that a resumed run does not duplicate them).
  H5mdStreamWriter(const std::string& path, const Packing& first_frame_layout,
                   const std::map<std::string, std::string>& parameters, bool truncate = true,
                   std::size_t keep_frames = 0);
  ~H5mdStreamWriter();
  H5mdStreamWriter(const H5mdStreamWriter&) = delete;
  H5mdStreamWriter& operator=(const H5mdStreamWriter&) = delete;
  void append(const Packing& frame);
  std::size_t frames_written() const;
  void close();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace gx
