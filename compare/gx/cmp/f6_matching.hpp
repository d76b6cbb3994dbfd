// Matching a trajectory to an experiment at equal overall order: the state where
// F6_sim(t) = F6_exp (F6: seed paper eq 8, mean of f6 over included particles).
//
// A crossing lies between stored frames k and k+1 when g = F6 - F6_exp changes sign (or is zero at
// a frame). Its time is the linear interpolation t* = t_k + (t_{k+1} - t_k) g_k / (g_k - g_{k+1});
// the frame used for distributions is the nearer stored frame in F6 (|F6 - F6_exp| smallest, ties
// to the earlier frame), and the report says how far its F6 is from F6_exp.
#pragma once
#include <cstddef>
#include <string>
#include <vector>

namespace gx::cmp {

enum class Pick { first, nearest, all };
Pick parse_pick(const std::string& text);  // "first" | "nearest" | "all"; UsageError otherwise
const char* pick_name(Pick pick);

struct Crossing {
  double time = 0.0;         // interpolated crossing time (s)
  double periods = 0.0;      // (time - time_origin) * vibration frequency; NaN when the frequency is unknown
  std::size_t frame_before = 0, frame_after = 0;  // bracketing stored frames (equal at an exact hit)
  double fraction = 0.0;     // position between them, in [0, 1]
  std::size_t nearest_frame = 0;  // stored frame used for distributions
  double nearest_f6 = 0.0;        // its F6
  double f6_offset = 0.0;         // nearest_f6 - target
  bool rising = true;             // F6 increases through the crossing
};

struct MatchResult {
  double target = 0.0;               // F6_exp (or the region's)
  std::vector<Crossing> crossings;   // every crossing, in time order
  std::vector<std::size_t> picked;   // indices into crossings chosen by the pick rule
  bool outside = false;              // target outside [min F6, max F6] of the trajectory: no crossing
  std::size_t closest_frame = 0;     // frame with F6 nearest the target (always set)
  double closest_f6 = 0.0;
  double f6_min = 0.0, f6_max = 0.0;
};

struct MatchOptions {
  Pick pick = Pick::first;
  double frequency = 0.0;  // vibration frequency (Hz) for the period count; <= 0: unknown
  double time_origin = 0.0;  // the vibration's start on the time axis (stages.hpp): periods count from it
};

// Compute object: F6Matcher m(options); m.compute(times, f6, target); m.result().
class F6Matcher {
 public:
  explicit F6Matcher(MatchOptions options = {}) : options_(options) {}
  // times and f6 have one entry per stored frame (times non-decreasing). Throws gx::Error on
  // empty or mismatched input and on non-finite values. Never throws for no crossing: then
  // result().outside is true and closest_frame says where the trajectory comes nearest.
  void compute(const std::vector<double>& times, const std::vector<double>& f6, double target);
  const MatchResult& result() const { return result_; }
  // Throws gx::NoMatchError with a plain message naming the closest frame when outside;
  // `what` names the quantity ("F6", "F6_cw", ...).
  void require_inside(const std::string& what) const;
  // The result of a match computed on frames [first, ...] of a longer trajectory, with every frame
  // index made an index of the whole trajectory.
  static MatchResult shifted(MatchResult r, std::size_t first);

 private:
  MatchOptions options_;
  MatchResult result_;
};

}  // namespace gx::cmp
