// The comparison itself: an experiment (one frame) against a simulation (T frames) at equal
// overall order F6 (seed paper eq 8; Figs. 8-10 made quantitative).
//
// Steps: (1) both sides' metrics (side_metrics.hpp: reused from the files or computed with the
// shared back-end; cut particles excluded from statistics on both sides); (2) F6_sim(t) against
// F6_exp: crossings, pick rule, nearest stored frame (f6_matching.hpp); optional region match;
// (3) distances for every frame (curve against time) and, for the matched frame(s), with bootstrap
// intervals and the experiment's split-half noise floor (distances.hpp, bootstrap.hpp);
// (4) class fractions, F6 per region, packing fractions, radial profiles (ana_bridge.hpp).
#pragma once
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "gx/cmp/ana_bridge.hpp"
#include "gx/cmp/best_fit.hpp"
#include "gx/cmp/bootstrap.hpp"
#include "gx/cmp/distances.hpp"
#include "gx/cmp/f6_matching.hpp"
#include "gx/cmp/permutation_1d.hpp"
#include "gx/cmp/side_metrics.hpp"
#include "gx/cmp/stages.hpp"

namespace gx::cmp {

enum class MatchRegion { none, cw, bw, core };
MatchRegion parse_match_region(const std::string& text);  // none|cw|bw|core, UsageError otherwise
const char* match_region_name(MatchRegion r);

struct CompareOptions {
  MatchOptions match;               // pick rule; frequency (<= 0: from the simulation's parameters)
  StageChoice stage = StageChoice::vibrating;  // frames where the match is looked for (stages.hpp)
  VibrationStart vibration_start;   // for trajectories without stages (dumps)
  MatchRegion match_region = MatchRegion::none;
  bool allow_outside = false;       // false: F6_exp outside the trajectory's range -> gx::NoMatchError
  bool units_d = false;             // compare sides whose length units disagree in units of d
  double diameter_tolerance = 0.01; // relative diameter difference above which a warning is issued
  double diameter_ratio_max = 5.0;  // larger ratios (same units) mean mismatched units: InputError
  double container_tolerance = 0.02;  // relative cylinder-radius difference (in units of d) refused
  bool force = false;               // compare different containers anyway (a warning at the top)
  BootstrapOptions bootstrap;       // B, level, seed (also seeds the noise-floor splits)
  PermutationOptions permutation;   // P and seed of the permutation tests (bootstrap.hpp)
  int per_frame_permutations = 100; // P of every frame's W1(S6)/KS(S6) tests (0: none)
  BestFitOptions best_fit;          // paired bootstrap of the best-fitting frame by W1(S6) (best_fit.hpp)
  int noise_splits = 10;
  // Energy distance: the matched frame's value with `energy` (exact up to 2000 x 2000 particles,
  // else a fixed-seed 2000-point subsample per side); the per-frame curve, the bootstrap
  // replicates and the noise-floor splits with 500-point subsamples (fixed seeds). The
  // subsampled statistic has a larger variance than the full one, so its bootstrap interval and
  // floor are conservative (wider / higher); report.json records both settings.
  EnergyOptions energy;
  EnergyOptions energy_per_frame{2.5e5, 777};
  EnergyOptions energy_bootstrap{2.5e5, 778};
  DensityGrid grid;                 // one fixed (W4, Q6) grid for every density
  int s6_bins = 48;                 // S6 histogram: [-12, 12] in bins of 0.5
  bool spatial = true;              // packing fractions, radial profiles, CG slices
  // Time axis: > 0: time = step * timestep (s), for dumps without times. Otherwise the frames'
  // times; when they are all equal while the steps differ (LAMMPS/LIGGGHTS dumps carry steps
  // only), the step number is used as the time axis, with a warning, and no periods are given.
  double timestep = 0.0;
};

// Distances between one simulation frame and the experiment.
struct DistanceSet {
  double w1_s6 = 0, ks_s6 = 0, ks_p = 1, js_q6w4 = 0, energy_q6w4 = 0;
  // Permutation tests of W1(S6) and KS(S6) at the frame's sizes (permutation_1d.hpp); NaN when
  // CompareOptions::per_frame_permutations is 0.
  double w1_s6_p = std::nan(""), w1_s6_null_q95 = std::nan(""), ks_s6_perm_p = std::nan(""), ks_s6_null_q95 = std::nan("");
};

// Structure-class fractions over included particles, order HCP, FCC, surface hexagon, BCC, other.
constexpr int kNumClassBins = 5;
const char* class_bin_name(int bin);
int class_bin(int32_t structure_class);  // the bin of a gx::ana StructureClass (4: other)
using ClassFractions = std::array<double, kNumClassBins>;
ClassFractions class_fractions(const std::vector<int32_t>& cls);

struct RegionF6 {
  double F6 = 0, cw = 0, bw = 0, core = 0;
};

// One distance of the matched state: bias-corrected estimate with its basic bootstrap interval,
// and the permutation test of "same distribution" at the actual sample sizes (bootstrap.hpp).
struct Assessed {
  Interval interval;
  PermutationTest test;
  bool available = false;
};

struct MatchedState {
  Crossing crossing;      // the crossing it came from (or the closest frame when outside)
  bool outside = false;   // no crossing: closest frame used (--allow-outside)
  std::size_t frame = 0;
  double time = 0, F6 = 0;
  DistanceSet d;
  Interval w1_s6, ks_s6, js_q6w4, energy_q6w4;  // bootstrap intervals over particles
  PermutationTest p_w1_s6, p_ks_s6, p_js_q6w4, p_energy_q6w4;  // permutation tests
  Assessed w1_phi, ks_phi;                       // Voronoi packing fraction distributions
  std::array<Assessed, kNumClassBins> class_diff;  // f_sim - f_exp per class (signed; test of |diff|)
  ClassFractions classes_sim{};
  RegionF6 f6_sim;
  PackingFractions phi_sim;
  RadialProfile radial_sim;
  double w1_phi_voronoi = std::nan("");  // W1 between Voronoi packing fraction distributions (NaN: n/a)
  double ks_phi_voronoi = std::nan("");
};

struct RegionMatch {
  MatchRegion region = MatchRegion::none;
  double target = 0;        // F6_region of the experiment
  MatchResult match;
};

struct CompareResult {
  SideInfo exp_info, sim_info;
  double d_exp = 0, d_sim = 0;        // mean diameters (m or the file's unit)
  std::vector<std::string> warnings;  // printed on stderr and listed in the report
  RegionF6 f6_exp;
  std::size_t n_exp = 0;              // included experiment particles
  ClassFractions classes_exp{};
  PackingFractions phi_exp;
  RadialProfile radial_exp;
  // Simulation series, one entry per frame.
  std::vector<double> time, F6, F6_cw, F6_bw, F6_core;
  std::vector<DistanceSet> per_frame;
  StageTimeline stages;               // stage and periods of every frame, the matching window
  MatchResult match;                  // global F6 match, within the window (frame indices of the whole trajectory)
  MatchResult match_all_frames;       // the same over every frame (crossings outside the window are named)
  std::size_t crossings_outside_stage = 0;
  // Why there is no match in the window, in a sentence naming the closest frame of the window;
  // empty when there is one.
  std::string no_match_reason;
  RegionMatch region_match;           // region == none: not requested
  double frequency = 0;               // Hz used for periods (0: unknown)
  std::string time_axis = "time";     // "time", "step * timestep" or "step" (see CompareOptions::timestep)
  std::vector<double> periods;        // per frame, from the vibration's start (NaN: frequency unknown)
  // A value on the time axis as text: "t = 0.1234 s", or "step 43292" when the frames carry steps
  // only (a dump without ITEM: TIME): steps are never printed as seconds.
  std::string time_text(double t) const;
  const char* time_unit() const { return time_axis == "step" ? "step" : "s"; }
  std::vector<MatchedState> matched;  // one per picked crossing (or the closest frame)
  // Best fit by W1(S6) within the matching window (every frame when it is empty); frame indices of
  // the whole trajectory. equal_f6_agrees: the first matched frame is indistinguishable from it.
  BestFitResult best_fit;
  bool equal_f6_agrees = false;
  NoiseFloor nf_w1_s6, nf_ks_s6, nf_js_q6w4, nf_energy_q6w4;
  CompareOptions options;
};

// Compute object: CompareRun run(options); run.compute(exp, sim); run.result().
class CompareRun {
 public:
  explicit CompareRun(CompareOptions options = {}) : options_(std::move(options)) {}
  // Throws InputError (mismatched units, experiment with several frames), NoMatchError (outside
  // and not allowed). `exp` must hold one frame (its first is used, with a warning, if more).
  void compute(const SideLoader& exp, const SideLoader& sim);
  const CompareResult& result() const { return result_; }

  // Distances of one frame against the experiment (the per-frame curve). Exposed for tests.
  static DistanceSet distances(const SideFrame& exp, const SideFrame& sim, const CompareOptions& options,
                               const EnergyOptions& energy);

 private:
  // F6 crossings in the stage window, and over every frame; the no-match reason (NoMatchError
  // unless allow_outside).
  void match_global(CompareResult& r, const MatchOptions& mo, double target) const;
  // Different container shapes, or cylinder radii (in units of d) more than container_tolerance
  // apart: InputError naming both files, unless force (then a warning first in the report).
  void check_containers(CompareResult& r, const SideInfo& exp, const SideInfo& sim) const;
  // Intervals and permutation tests of the matched state's distances (S6, (W4, Q6), classes).
  void assess_distributions(MatchedState& m, const SideFrame& E, const SideFrame& S) const;
  void find_best_fit(CompareResult& r, const SideFrame& E, const std::vector<SideFrame>& frames) const;
  void assess_voronoi(MatchedState& m, const std::vector<double>& exp, const std::vector<double>& sim) const;
  CompareOptions options_;
  CompareResult result_;
};

}  // namespace gx::cmp
