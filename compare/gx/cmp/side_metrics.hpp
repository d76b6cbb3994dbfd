// One side of a comparison (experiment or simulation): its frames with the per-particle metrics
// of the seed paper, loaded from any importable file.
//
// Metrics stored in the file are reused when a frame carries all of fields q6 w4 s6 f6 and
// int_fields class region (names of docs/formats.md); otherwise the whole set is computed with the
// shared back-end (gx::ana::OrderAnalysis), so both sides use the same definitions and each side's
// regions are taken in its own container frame. Particles flagged kFlagCut stay neighbours (the
// metrics of the others are computed with them) but are left out of every statistic here.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "gx/ana/order_analysis.hpp"
#include "gx/packing.hpp"

namespace gx::cmp {

// Per-frame statistics sample: included (not cut) particles only, in file order.
struct SideFrame {
  std::size_t frame_index = 0;
  int64_t step = 0;
  double time = 0.0;                 // s
  int stage = -1;                    // protocol stage from the file's "stage" observable (stages.hpp); -1 unknown
  std::vector<double> q6, w4, s6, f6;
  std::vector<int32_t> cls, region;  // StructureClass, RegionBit mask
  std::vector<std::size_t> source_index;  // index in the Packing of each included particle
  double F6 = 0, F6_cw = 0, F6_bw = 0, F6_core = 0;  // over included particles (eq 8)
  std::size_t n_total = 0;                   // particles in the frame (cut ones included)
  bool metrics_reused = false;               // true: from the file, false: computed here
  std::size_t size() const { return s6.size(); }
};

struct SideOptions {
  gx::ana::OrderOptions order;    // definitions used when metrics are computed
  std::string length_unit = "m";  // for text formats without units (ReadOptions::length_unit)
  double default_radius = 0.0;    // CSV/xyz without radii (in length_unit)
  bool keep_packings = true;      // keep the frames' Packing (positions) for spatial figures
};

struct SideInfo {
  std::string path;
  std::string format;         // "h5md", "lammps-dump", "xyz", "csv" (from the extension)
  std::size_t n_frames = 0, n_particles = 0, n_included_first = 0;
  double mean_diameter = 0.0;  // m (or the file's unit when dimensionless)
  std::string length_unit;     // unit the data came in
  std::string container;       // "cylinder R=... H=...", "box ...", "none"
  Container geometry;          // the first frame's container (in the file's length unit)
  Provenance provenance;
  std::string sha256;
  bool metrics_reused = false;  // every frame's metrics came from the file
  std::map<std::string, std::string> parameters;  // run parameters (simulation)
};

// Compute object: SideLoader loader(options); loader.load(path); frames(), packings(), info().
class SideLoader {
 public:
  explicit SideLoader(SideOptions options = {}) : options_(std::move(options)) {}
  // Reads `path` with gx::read_any and prepares every frame. Throws gx::InputError(path, ...) for
  // an empty trajectory, a frame without particles, NaN/Inf in positions or stored metrics, and a
  // frame that has neither positions nor stored metrics.
  void load(const std::string& path);
  // Several dump files of one run (the shell's expansion of dump.*), as one trajectory.
  void load(const std::vector<std::string>& paths);
  // Same for an in-memory trajectory (tests, the matched-frame re-use); `path` names it in errors.
  void load(Trajectory trajectory, const std::string& path);

  const std::vector<SideFrame>& frames() const { return frames_; }
  const std::vector<Packing>& packings() const { return packings_; }  // empty unless keep_packings
  const SideInfo& info() const { return info_; }

 private:
  SideOptions options_;
  std::vector<SideFrame> frames_;
  std::vector<Packing> packings_;
  SideInfo info_;
};

// Extracts the statistics sample of one analysed packing (fields present) into a SideFrame.
// Exposed for tests.
SideFrame side_frame_from_packing(const Packing& packing, std::size_t frame_index, const std::string& source);
// True when `packing` carries every stored metric SideLoader needs.
bool has_stored_metrics(const Packing& packing);
// Mean diameter (2 * mean radius) of a packing.
double mean_diameter(const Packing& packing);

}  // namespace gx::cmp
