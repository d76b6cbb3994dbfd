// Frames of a run in the project's sim.h5 format (gx::H5mdStreamWriter): positions in the
// container frame (z measured from the bottom plate, so that frames taken at vibration phase 0
// are comparable), velocities, ids in id order, the container with its lid, and per frame the
// metric set of gx::ana::OrderAnalysis (F6 and per-region F6, eq 8) plus packing_fraction,
// kinetic_energy (J), max_overlap (m), periods (vibration periods done), stage (0 initial, 1 vibrating, 2 final).
#pragma once
#include <map>
#include <memory>
#include <string>

#include "gx/h5md.hpp"
#include "gx/packing.hpp"
#include "gx/sim/dem_system.hpp"

namespace gx::sim {

enum FrameStage : int { kFrameInitial = 0, kFrameVibrating = 1, kFrameFinal = 2 };

// One frame of the system with every observable attached (runs the order analysis).
Packing make_frame(const DemSystem& sys, int stage, double periods, bool with_order = true);
// Packing fraction: particle volume over the cylinder volume up to the bed height (the lid when
// present, else the highest sphere top), metrics.md "Packing fraction / Global".
double global_packing_fraction(const DemSystem& sys);

// An existing file at the output path is never destroyed by a run that has not finished: the new
// run then writes PATH.part (readable while it runs, resumable) and renames it onto PATH only when
// the run is complete (finish()). Without an old file the run writes PATH itself from its first frame.
class TrajectoryWriter {
 public:
  TrajectoryWriter(std::string path, std::map<std::string, std::string> parameters)
      : path_(std::move(path)), parameters_(std::move(parameters)) {}
  // Resume: re-open the file keeping its first `frames` frames.
  void resume_at(std::size_t frames) { resume_frames_ = frames; resume_ = frames > 0; frames_ = frames; }
  void append(const Packing& frame);
  std::size_t frames_written() const { return frames_; }
  const std::string& path() const { return path_; }
  // The file the frames go to: path(), or path() + ".part" while an older file sits at path().
  const std::string& working_path();
  // Closes the file (it stays valid: an interrupted run resumes into it).
  void close();
  // The run is complete: close, and move PATH.part onto PATH.
  void finish();

 private:
  std::string path_, working_;
  std::map<std::string, std::string> parameters_;
  std::unique_ptr<H5mdStreamWriter> writer_;
  std::size_t frames_ = 0, resume_frames_ = 0;
  bool resume_ = false;
};

}  // namespace gx::sim
