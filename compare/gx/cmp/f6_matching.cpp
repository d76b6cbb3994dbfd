#include "gx/cmp/f6_matching.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "gx/errors.hpp"

namespace gx::cmp {

Pick parse_pick(const std::string& text) {
  if (text == "first") return Pick::first;
  if (text == "nearest") return Pick::nearest;
  if (text == "all") return Pick::all;
  throw UsageError("--pick must be first, nearest or all (got '" + text + "')");
}

const char* pick_name(Pick pick) {
  switch (pick) {
    case Pick::first: return "first";
    case Pick::nearest: return "nearest";
    case Pick::all: return "all";
  }
  return "?";
}

void F6Matcher::compute(const std::vector<double>& times, const std::vector<double>& f6, double target) {
  if (f6.empty()) throw Error("F6 matching: empty trajectory");
  if (times.size() != f6.size()) throw Error("F6 matching: times and F6 differ in length");
  if (!std::isfinite(target)) throw Error("F6 matching: non-finite target F6");
  for (std::size_t k = 0; k < f6.size(); ++k) {
    if (!std::isfinite(f6[k]) || !std::isfinite(times[k]))
      throw Error("F6 matching: non-finite F6 or time at frame " + std::to_string(k));
    if (k && times[k] < times[k - 1]) throw Error("F6 matching: times decrease at frame " + std::to_string(k));
  }
  MatchResult r;
  r.target = target;
  r.f6_min = *std::min_element(f6.begin(), f6.end());
  r.f6_max = *std::max_element(f6.begin(), f6.end());
  r.closest_frame = 0;
  for (std::size_t k = 1; k < f6.size(); ++k)
    if (std::fabs(f6[k] - target) < std::fabs(f6[r.closest_frame] - target)) r.closest_frame = k;
  r.closest_f6 = f6[r.closest_frame];

  const double freq = options_.frequency;
  auto add = [&](std::size_t a, std::size_t b, double frac) {
    Crossing c;
    c.frame_before = a;
    c.frame_after = b;
    c.fraction = frac;
    c.time = times[a] + frac * (times[b] - times[a]);
    c.periods = freq > 0.0 ? (c.time - options_.time_origin) * freq : std::numeric_limits<double>::quiet_NaN();
    const double ga = std::fabs(f6[a] - target), gb = std::fabs(f6[b] - target);
    c.nearest_frame = gb < ga ? b : a;
    c.nearest_f6 = f6[c.nearest_frame];
    c.f6_offset = c.nearest_f6 - target;
    c.rising = f6[b] >= f6[a];
    r.crossings.push_back(c);
  };
  for (std::size_t k = 0; k < f6.size(); ++k) {
    const double g = f6[k] - target;
    if (g == 0.0) {
      // Exact hit at a stored frame: one crossing (direction from the neighbours).
      add(k, k, 0.0);
      r.crossings.back().rising = (k + 1 < f6.size()) ? f6[k + 1] >= f6[k] : (k == 0 || f6[k] >= f6[k - 1]);
      continue;
    }
    if (k + 1 < f6.size()) {
      const double gn = f6[k + 1] - target;
      if (gn != 0.0 && ((g < 0.0) != (gn < 0.0))) add(k, k + 1, g / (g - gn));
    }
  }
  r.outside = r.crossings.empty();
  if (!r.outside) {
    switch (options_.pick) {
      case Pick::first: r.picked = {0}; break;
      case Pick::all:
        for (std::size_t i = 0; i < r.crossings.size(); ++i) r.picked.push_back(i);
        break;
      case Pick::nearest: {
        std::size_t best = 0;
        for (std::size_t i = 1; i < r.crossings.size(); ++i)
          if (std::fabs(r.crossings[i].f6_offset) < std::fabs(r.crossings[best].f6_offset)) best = i;
        r.picked = {best};
        break;
      }
    }
  }
  result_ = std::move(r);
}

MatchResult F6Matcher::shifted(MatchResult r, std::size_t first) {
  r.closest_frame += first;
  for (Crossing& c : r.crossings) {
    c.frame_before += first;
    c.frame_after += first;
    c.nearest_frame += first;
  }
  return r;
}

void F6Matcher::require_inside(const std::string& what) const {
  if (!result_.outside) return;
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "%s_exp = %.6f is outside the trajectory's range [%.6f, %.6f]; closest frame %zu has %s = %.6f "
                "(use --allow-outside to compare with it anyway)",
                what.c_str(), result_.target, result_.f6_min, result_.f6_max, result_.closest_frame, what.c_str(),
                result_.closest_f6);
  throw NoMatchError(buf);
}

}  // namespace gx::cmp
