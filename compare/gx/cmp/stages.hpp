// The protocol stages of a simulated trajectory, and the window of frames where compare looks for
// the state at equal F6 (docs/metrics.md, "Matching").
//
// demsim writes every frame with its stage (observable "stage": 0 settled, the state the vibration
// starts from; 1 vibrating; 2 relaxed, after the vibration stopped). The paper's comparison is with
// transient states of the vibration, so matching uses the vibrating window by default:
//   vibrating: the settled frame the vibration starts from (period 0) to the last vibrating frame;
//   relaxed:   the last vibrating frame to the last relaxed frame;
//   any:       every frame.
// A crossing of F6_exp lies between two consecutive frames of the window.
// Periods are counted from the start of the vibration, never as time x frequency from t = 0:
//   periods(t) = (t - t_vib) * f,
// t_vib = the time of the settled frame (demsim writes it at the vibration's start), f the
// vibration frequency (Hz). Dumps carry no stages: --vibration-start STEP|TIME says where the
// vibration starts (frames before it are settled, from it on vibrating, no relaxed frames known);
// without it every frame is a candidate and periods count from the first frame (with a warning).
#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace gx::cmp {

enum class StageChoice { vibrating, relaxed, any };
StageChoice parse_stage_choice(const std::string& text);  // vibrating|relaxed|any; UsageError otherwise
const char* stage_choice_name(StageChoice c);
// "settled", "vibrating", "relaxed" for 0, 1, 2; "unknown" otherwise.
const char* stage_name(int stage);

// --vibration-start: an integer is a step ("120000"), a number with the suffix s a time in
// seconds ("0.25s"). Anything else is a UsageError.
struct VibrationStart {
  enum class Kind { none, step, time } kind = Kind::none;
  double value = 0.0;
};
VibrationStart parse_vibration_start(const std::string& text);

// The trajectory's time axis as compare uses it (CompareResult::time): seconds, or step numbers
// for dumps without times.
struct TimeAxis {
  std::vector<double> t;        // per frame
  std::vector<int64_t> step;    // per frame
  bool is_step = false;         // t holds step numbers
  double timestep = 0.0;        // > 0: t = step * timestep
};

struct StageTimeline {
  std::vector<int> stage;        // per frame: 0, 1, 2, or -1 (unknown)
  std::vector<double> periods;   // per frame, from the vibration start; NaN when f is unknown
  double vibration_start = 0.0;  // t_vib on the time axis
  std::string source;            // "file", "--vibration-start" or "none" (no stages known)
  StageChoice choice = StageChoice::vibrating;
  bool empty = false;            // the chosen stage has no frames
  std::size_t first = 0, last = 0;  // the matching window, inclusive (when !empty)
  double periods_at(double t) const;  // (t - t_vib) * f, NaN when f is unknown
  double frequency = 0.0;
  bool in_window(std::size_t k) const { return !empty && k >= first && k <= last; }
};

// Compute object: StageTimelineBuilder b(choice, start, frequency); b.compute(axis, file_stages);
// b.result(); b.warnings(). file_stages: SideFrame::stage of every frame. Throws UsageError when
// --vibration-start is a time but the axis holds steps without a timestep.
class StageTimelineBuilder {
 public:
  StageTimelineBuilder(StageChoice choice, VibrationStart start, double frequency)
      : choice_(choice), start_(start), frequency_(frequency) {}
  void compute(const TimeAxis& axis, const std::vector<int>& file_stages);
  const StageTimeline& result() const { return result_; }
  const std::vector<std::string>& warnings() const { return warnings_; }

 private:
  void assign_stages(const TimeAxis& axis, const std::vector<int>& file_stages);
  void find_vibration_start(const TimeAxis& axis);
  void find_window();
  StageChoice choice_;
  VibrationStart start_;
  double frequency_;
  StageTimeline result_;
  std::vector<std::string> warnings_;
};

}  // namespace gx::cmp
