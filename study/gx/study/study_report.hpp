// gx-study report: the study's figures (study_figures.hpp) and an index.html that shows them all
// with the runs table (state, final F6 and gamma) and Fig. 2's phases, plus report.json for
// scripts. The HTML is self-contained (no script, no remote resource): every image is a file
// beside it.
#pragma once
#include <string>

#include "gx/cmp/gnuplot_figure.hpp"
#include "gx/study/study_figures.hpp"

namespace gx::study {

struct ReportOptions {
  cmp::FigureOptions figures;
  ExperimentLine exp;
};

class StudyReport {
 public:
  explicit StudyReport(ReportOptions o) : opt_(std::move(o)) {}
  // Reads the study folder and writes the report into out (created). Throws InputError for a
  // folder without study.json, gx::Error when a file cannot be written.
  void compute(const std::string& study_dir, const std::string& out);
  std::size_t runs_done() const { return done_; }
  std::size_t runs_total() const { return total_; }
  std::size_t figures_rendered() const { return rendered_; }
  std::size_t figures_total() const { return figures_; }

 private:
  ReportOptions opt_;
  std::size_t done_ = 0, total_ = 0, rendered_ = 0, figures_ = 0;
};

}  // namespace gx::study
