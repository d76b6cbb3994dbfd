// The three phases of the seed paper's Fig. 2 ("approximately determined by the competition
// between cylindrical and bottom modes"), made an explicit rule on the F6 of the two wall layers
// (regions CW and BW, paper Fig. 3; docs/study.md "Phase rule"):
//   c(k), b(k): F6_cw and F6_bw of vibrating frame k, each a centred running mean over `smooth`
//               vibrating frames (3: one frame either side; the ends use what exists);
//   c*(k), b*(k): their largest value over frames 0..k.
//   sole-mode dictating (3): one layer has fallen from its own peak by at least `drop` and lies
//               below the other by at least `contrast`: c* - c >= drop and b - c >= contrast
//               (the cylindrical mode wiped out), or the same with b and c swapped;
//   single-mode prevailing (2): otherwise |c - b| >= contrast (one mode leads: "the contrast
//               extends or a crossover arises");
//   dual-modes cooperating (1): otherwise (both layers order together).
// Defaults: contrast 0.10, drop 0.10 (the F6 scale of the paper's Fig. 3, where the wall layers'
// values differ by 0.05-0.3). Frames that are not vibrating (settled: the initial state; relaxed)
// get the phase of the nearest vibrating frame before them, the settled frame phase 1.
#pragma once
#include <vector>

namespace gx::study {

enum Phase : int { kPhaseDual = 1, kPhaseSingle = 2, kPhaseSole = 3 };
const char* phase_name(int phase);  // "dual-modes cooperating", ...

struct PhaseRule {
  double contrast = 0.10;
  double drop = 0.10;
  int smooth = 3;
};

// One phase per frame; which mode leads (+1 cylindrical, -1 bottom, 0 none) in `leader` if given.
// NaN F6 values (an empty layer) give phase 1.
std::vector<int> classify_phases(const std::vector<double>& f6_cw, const std::vector<double>& f6_bw,
                                 const std::vector<int>& stage, const PhaseRule& rule = {},
                                 std::vector<int>* leader = nullptr);

}  // namespace gx::study
