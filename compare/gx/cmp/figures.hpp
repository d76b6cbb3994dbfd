// The matched figure pairs: for each figure a data file (.dat, columns named in its header), a
// gnuplot script (.gp) that a user can restyle and re-run (`gnuplot NAME.gp` in the output folder),
// and the rendered NAME.png and NAME.pdf (pngcairo/pdfcairo; plain `png` when cairo is missing,
// no PDF when pdfcairo is missing). Within a pair both panels share axes, bins and colour range.
//
// Figures (seed paper Figs. 8-10): 1 F6(t) with F6_exp and the matched state, F6(t) per region;
// 2 S6 histograms (overlaid and side by side); 3 (W-hat4, Q6) densities with FCC/HCP reference
// lines dashed and the class windows outlined; 4 coarse-grained S6 central slices (xz, yz, xy);
// 5 side views coloured by structure class; 6 Voronoi packing fraction histograms and radial
// density profiles; 7 distances against time with the noise floors.
// Palettes: `default` colour-blind safe (viridis, defined explicitly, with the Okabe-Ito class
// colours); `paper` the seed paper's look (rainbow map, red/blue/green classes); `cb` the default
// with an orange simulation line. PDF text is 9 pt once a page is scaled to an 85 mm column.
#pragma once
#include <array>
#include <string>
#include <vector>

#include "gx/cmp/compare_run.hpp"
#include "gx/cmp/gnuplot_figure.hpp"

namespace gx::cmp {

// Writes every figure of `result` into `dir` (which exists). Never throws for a rendering failure:
// it is recorded in the note and as a warning.
// Central slab of a packing in units of d: (x, z, class bin) of the particles with |y - y_c| <= d/2
// (class bins as class_fractions; -1 for cut particles, which are no statistic).
struct SideView {
  std::vector<std::array<double, 3>> pts;
};
SideView side_view(const Packing& p, const SideFrame& f);

class FigureWriter {
 public:
  explicit FigureWriter(FigureOptions options = {}) : options_(std::move(options)) {}
  void write(const CompareResult& result, const SideLoader& exp, const SideLoader& sim, const std::string& dir);
  const std::vector<FigureRecord>& figures() const { return figures_; }
  const std::vector<std::string>& warnings() const { return warnings_; }

 private:
  FigureOptions options_;
  std::vector<FigureRecord> figures_;
  std::vector<std::string> warnings_;
};

}  // namespace gx::cmp
