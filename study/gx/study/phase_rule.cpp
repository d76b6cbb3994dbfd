#include "gx/study/phase_rule.hpp"

#include <algorithm>
#include <cmath>
#include "gx/errors.hpp"

namespace gx::study {

const char* phase_name(int phase) {
  switch (phase) {
    case kPhaseDual: return "dual-modes cooperating";
    case kPhaseSingle: return "single-mode prevailing";
    case kPhaseSole: return "sole-mode dictating";
    default: return "unknown";
  }
}

namespace {
std::vector<double> running_mean(const std::vector<double>& v, int width) {
  const int n = int(v.size()), h = std::max(0, width / 2);
  std::vector<double> out(n);
  for (int i = 0; i < n; ++i) {
    double s = 0;
    int c = 0;
    for (int j = std::max(0, i - h); j <= std::min(n - 1, i + h); ++j) s += v[j], ++c;
    out[i] = s / c;
  }
  return out;
}
}  // namespace

std::vector<int> classify_phases(const std::vector<double>& f6_cw, const std::vector<double>& f6_bw,
                                 const std::vector<int>& stage, const PhaseRule& rule, std::vector<int>* leader) {
  const std::size_t n = stage.size();
  if (f6_cw.size() != n || f6_bw.size() != n) throw Error("classify_phases: the F6 series and the stages differ in length");
  std::vector<std::size_t> vib;  // indices of vibrating frames (stage 1)
  for (std::size_t k = 0; k < n; ++k)
    if (stage[k] == 1) vib.push_back(k);
  std::vector<double> c_raw, b_raw;
  for (std::size_t k : vib) c_raw.push_back(f6_cw[k]), b_raw.push_back(f6_bw[k]);
  const std::vector<double> c = running_mean(c_raw, rule.smooth), b = running_mean(b_raw, rule.smooth);
  std::vector<int> phase(n, kPhaseDual), lead(n, 0);
  double c_peak = -1e300, b_peak = -1e300;
  for (std::size_t i = 0; i < vib.size(); ++i) {
    const std::size_t k = vib[i];
    if (!std::isfinite(c[i]) || !std::isfinite(b[i])) continue;
    c_peak = std::max(c_peak, c[i]);
    b_peak = std::max(b_peak, b[i]);
    if (c_peak - c[i] >= rule.drop && b[i] - c[i] >= rule.contrast) {
      phase[k] = kPhaseSole, lead[k] = -1;
    } else if (b_peak - b[i] >= rule.drop && c[i] - b[i] >= rule.contrast) {
      phase[k] = kPhaseSole, lead[k] = +1;
    } else if (std::abs(c[i] - b[i]) >= rule.contrast) {
      phase[k] = kPhaseSingle, lead[k] = c[i] > b[i] ? +1 : -1;
    }
  }
  // Non-vibrating frames: the settled state is phase 1; a relaxed frame keeps the last phase.
  int last = kPhaseDual, last_lead = 0;
  for (std::size_t k = 0; k < n; ++k) {
    if (stage[k] == 1) {
      last = phase[k], last_lead = lead[k];
    } else if (stage[k] == 2) {
      phase[k] = last, lead[k] = last_lead;
    }
  }
  if (leader) *leader = lead;
  return phase;
}

}  // namespace gx::study
