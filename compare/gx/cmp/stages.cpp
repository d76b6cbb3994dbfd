#include "gx/cmp/stages.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>

#include "gx/errors.hpp"

namespace gx::cmp {
namespace {

constexpr int kSettled = 0, kVibrating = 1, kRelaxed = 2;

// Position of a step on the time axis: exact on a stored frame, linear between two, extrapolated
// with the nearest pair's slope outside.
double step_on_axis(const TimeAxis& a, double step) {
  if (a.is_step) return step;
  if (a.timestep > 0.0) return step * a.timestep;
  const std::size_t n = a.step.size();
  if (n == 1) return a.t[0];
  std::size_t k = 0;
  while (k + 2 < n && static_cast<double>(a.step[k + 1]) < step) ++k;
  const double s0 = static_cast<double>(a.step[k]), s1 = static_cast<double>(a.step[k + 1]);
  if (s1 == s0) return a.t[k];
  return a.t[k] + (step - s0) * (a.t[k + 1] - a.t[k]) / (s1 - s0);
}

}  // namespace

StageChoice parse_stage_choice(const std::string& text) {
  if (text == "vibrating") return StageChoice::vibrating;
  if (text == "relaxed") return StageChoice::relaxed;
  if (text == "any") return StageChoice::any;
  throw UsageError("--stage must be vibrating, relaxed or any (got '" + text + "')");
}

const char* stage_choice_name(StageChoice c) {
  switch (c) {
    case StageChoice::vibrating: return "vibrating";
    case StageChoice::relaxed: return "relaxed";
    case StageChoice::any: return "any";
  }
  return "?";
}

const char* stage_name(int stage) {
  switch (stage) {
    case kSettled: return "settled";
    case kVibrating: return "vibrating";
    case kRelaxed: return "relaxed";
    default: return "unknown";
  }
}

VibrationStart parse_vibration_start(const std::string& text) {
  VibrationStart v;
  const bool seconds = !text.empty() && text.back() == 's';
  const std::string number = seconds ? text.substr(0, text.size() - 1) : text;
  char* end = nullptr;
  const double x = std::strtod(number.c_str(), &end);
  const bool whole = !number.empty() && end == number.c_str() + number.size() && std::isfinite(x);
  const bool integer = whole && number.find_first_not_of("0123456789") == std::string::npos;
  if (seconds && whole && x >= 0.0) {
    v.kind = VibrationStart::Kind::time;
  } else if (!seconds && integer) {
    v.kind = VibrationStart::Kind::step;
  } else {
    throw UsageError("--vibration-start takes a step (an integer, e.g. 120000) or a time in seconds with the suffix s "
                     "(e.g. 0.25s), not '" + text + "'");
  }
  v.value = x;
  return v;
}

double StageTimeline::periods_at(double t) const {
  return frequency > 0.0 ? (t - vibration_start) * frequency : std::numeric_limits<double>::quiet_NaN();
}

void StageTimelineBuilder::compute(const TimeAxis& axis, const std::vector<int>& file_stages) {
  if (axis.t.empty() || axis.t.size() != file_stages.size() || axis.step.size() != axis.t.size())
    throw Error("stage timeline: the time axis and the stages differ in length");
  result_ = StageTimeline{};
  warnings_.clear();
  result_.choice = choice_;
  result_.frequency = frequency_;
  assign_stages(axis, file_stages);
  find_vibration_start(axis);
  result_.periods.resize(axis.t.size());
  for (std::size_t k = 0; k < axis.t.size(); ++k) result_.periods[k] = result_.periods_at(axis.t[k]);
  find_window();
}

void StageTimelineBuilder::assign_stages(const TimeAxis& axis, const std::vector<int>& file_stages) {
  const bool from_file = std::any_of(file_stages.begin(), file_stages.end(), [](int s) { return s >= 0; });
  result_.stage = file_stages;
  if (from_file) {
    result_.source = "file";
    if (start_.kind != VibrationStart::Kind::none)
      warnings_.push_back("the simulation's frames carry their stages; --vibration-start is ignored");
    return;
  }
  if (start_.kind == VibrationStart::Kind::none) {
    result_.source = "none";
    warnings_.push_back("the simulation's frames carry no protocol stages (not written by demsim): every frame is a "
                        "candidate for the match and periods count from the first frame; pass --vibration-start "
                        "STEP|TIME to say where the vibration starts");
    return;
  }
  if (start_.kind == VibrationStart::Kind::time && axis.is_step)
    throw UsageError("--vibration-start " + std::to_string(start_.value) +
                     "s is a time, but the simulation's frames carry steps only: give the step, or pass --timestep");
  result_.source = "--vibration-start";
  result_.vibration_start = start_.kind == VibrationStart::Kind::step ? step_on_axis(axis, start_.value) : start_.value;
  // The last frame at or before the start is the state the vibration starts from.
  std::size_t settled_end = 0;
  bool any_before = false;
  for (std::size_t k = 0; k < axis.t.size(); ++k)
    if (axis.t[k] <= result_.vibration_start) settled_end = k, any_before = true;
  for (std::size_t k = 0; k < axis.t.size(); ++k)
    result_.stage[k] = any_before && k <= settled_end ? kSettled : kVibrating;
}

void StageTimelineBuilder::find_vibration_start(const TimeAxis& axis) {
  if (result_.source == "--vibration-start") return;
  if (result_.source == "none") {
    result_.vibration_start = axis.t.front();
    return;
  }
  // demsim writes the settled frame at the instant the vibration starts.
  long settled = -1;
  for (std::size_t k = 0; k < axis.t.size(); ++k)
    if (result_.stage[k] == kSettled) settled = static_cast<long>(k);
  if (settled >= 0) {
    result_.vibration_start = axis.t[static_cast<std::size_t>(settled)];
    return;
  }
  result_.vibration_start = axis.t.front();
  warnings_.push_back("the simulation has no settled frame (the vibration's start): periods count from its first frame");
}

void StageTimelineBuilder::find_window() {
  const auto& st = result_.stage;
  const std::size_t n = st.size();
  if (result_.source == "none" || choice_ == StageChoice::any) {
    result_.first = 0;
    result_.last = n - 1;
    return;
  }
  const int want = choice_ == StageChoice::vibrating ? kVibrating : kRelaxed;
  long first = -1, last = -1;
  for (std::size_t k = 0; k < n; ++k)
    if (st[k] == want) {
      if (first < 0) first = static_cast<long>(k);
      last = static_cast<long>(k);
    }
  if (first < 0) {
    result_.empty = true;
    return;
  }
  // The window starts at the frame the stage starts from: the settled frame before the first
  // vibrating one (period 0), or the last vibrating frame before the first relaxed one.
  const int before = choice_ == StageChoice::vibrating ? kSettled : kVibrating;
  if (first > 0 && st[static_cast<std::size_t>(first - 1)] == before) --first;
  result_.first = static_cast<std::size_t>(first);
  result_.last = static_cast<std::size_t>(last);
}

}  // namespace gx::cmp
