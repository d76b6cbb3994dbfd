// The trajectory figures of the seed paper (Figs. 1-8), drawn across a study's conditions
// (docs/study.md "Report"). Each figure is FIGNAME.png + .pdf + its .dat files + a gnuplot
// script (`gnuplot FIGNAME.gp` in the report folder re-renders it), written through the same
// GnuplotWriter as compare's figures. Panels: rows are the geometry axis' values, amplitudes
// are columns or line styles; which run each panel shows: study_data.hpp.
//   fig1_packing           Voronoi phi histograms (initial, both final relaxed states; legend
//                          gamma and F6) and gamma(t), F6(t) for both amplitudes
//   fig2_phase_A*          coarse-grained S6 central slices (x = 0, y = 0, z = mid-bed planes),
//                          rows geometries, columns periods, one colour scale [0, 12]; cell
//                          backgrounds: the phase of phase_rule.hpp
//   fig3_regions           F6 of CW, BW and core against periods
//   fig4_s6_distributions  S6 distributions at the report's periods
//   fig4_granular_temperature  GT of HC, MO, LL and the mean against periods
//   fig5_w4q6              (W-hat4, Q6) densities over periods for the chosen geometries
//   fig6_rupture           distorted-HCP and rupture particles among the CW particles against
//                          periods, and where they are (the unrolled wall, last vibrating frame)
//   fig7_final_A*          final relaxed (W-hat4, Q6) densities and the central slab coloured by class
//   fig8_friction          F6(t) for each friction from the shared initial state (+ experiment)
#pragma once
#include <string>
#include <vector>

#include "gx/cmp/gnuplot_figure.hpp"
#include "gx/study/study_data.hpp"

namespace gx::study {

struct ExperimentLine {  // fig8's experiment F6 (from --exp exp.h5)
  bool present = false;
  double F6 = 0;
  std::string label;
};

class StudyFigures {
 public:
  StudyFigures(const StudyData& data, cmp::GnuplotWriter& writer, std::string dir)
      : d_(data), w_(writer), dir_(std::move(dir)) {}
  // Writes every figure; a figure whose runs are missing is recorded with a note, not drawn.
  void write_all(const ExperimentLine& exp);
  const std::vector<cmp::FigureRecord>& figures() const { return figs_; }
  // Phase per geometry x amplitude x report period column (phase_rule.hpp), for the report table.
  struct PhaseCell {
    std::string geometry, amplitude;
    double periods;
    int phase, leader;
  };
  const std::vector<PhaseCell>& phases() const { return phases_; }

 private:
  void write_series();  // data/series_HASH.dat of every finished run
  void fig1();
  void fig2(std::size_t amplitude_index);
  void fig3();
  void fig4_s6();
  void fig4_gt();
  void fig5();
  void fig6();
  void fig7(std::size_t amplitude_index);
  void fig8(const ExperimentLine& exp);

  std::vector<std::string> geometries() const { return d_.values(d_.geometry_axis); }
  std::vector<std::string> amplitudes() const { return d_.values(d_.amplitude_axis); }
  const RunData* run(const std::string& g, const std::string& a, const std::string& mu = "") const;
  std::string series_file(const RunData& r) const { return "data/series_" + r.hash + ".dat"; }
  void missing(cmp::FigureRecord& rec, const std::string& why);

  const StudyData& d_;
  cmp::GnuplotWriter& w_;
  std::string dir_;
  std::vector<cmp::FigureRecord> figs_;
  std::vector<PhaseCell> phases_;
};

// 'text' for a gnuplot script (the text already escaped with gp_text where it needs it).
std::string gp_quote(const std::string& s);
// The gnuplot commands of an empty panel with a centred note (study_figures.cpp).
std::string empty_panel(const std::string& why);

// Axis values as the figures label them: "D30", "D = 12 mm", "A = 0.1d", "A = 0.23 mm", "mu = 0.5".
std::string value_label(const std::string& axis, const std::string& value);

}  // namespace gx::study
