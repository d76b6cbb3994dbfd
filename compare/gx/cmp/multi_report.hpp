// Output of compare with several experiments or simulations (multi_compare.hpp):
//   OUT/pairs/NN_EXP__SIM/   the single-pair report and figure pairs of every compared pair;
//   OUT/fig9_EXP.{png,pdf}   per experiment, the paper's Fig. 9/10 layout: the S6 distributions of
//                            the experiment and of every matched simulated state in one panel
//                            (legends from each simulation's protocol), below a row of (W-hat4, Q6)
//                            density panels, one per state, on one colour scale;
//   OUT/report.{json,md,html} pairs (each the single-pair object naming its exp and sim files) and
//                            a ranking per experiment (docs/compare.md).
#pragma once
#include <string>
#include <vector>

#include "gx/cmp/gnuplot_figure.hpp"
#include "gx/cmp/multi_compare.hpp"
#include "gx/cmp/report.hpp"

namespace gx::cmp {

// Writes everything into `dir` (which exists). Figure-rendering failures become warnings in ctx.
void write_multi_outputs(const MultiCompare& mc, const std::vector<const SideLoader*>& exps,
                         const std::vector<const SideLoader*>& sims, const FigureOptions& fo, ReportContext ctx,
                         const std::string& dir);

// The lines compare prints on stdout for several pairs.
std::string multi_summary_text(const MultiCompare& mc, const std::vector<const SideLoader*>& exps,
                               const std::vector<const SideLoader*>& sims);

}  // namespace gx::cmp
