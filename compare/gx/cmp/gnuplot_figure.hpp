// gnuplot figures of compare: the terminals present, the colours of each palette, and the writer
// of one figure (its data files, a script a user can restyle and re-run, the rendered PNG/PDF).
// Shared by the pair figures (figures.hpp) and the several-simulation panels (multi_figures.hpp).
#pragma once
#include <fstream>
#include <string>
#include <vector>

#include "gx/cmp/compare_run.hpp"

namespace gx::cmp {

enum class Palette { standard, paper, colour_blind };
Palette parse_palette(const std::string& text);  // default|paper|cb; UsageError otherwise
const char* palette_name(Palette p);

struct FigureOptions {
  Palette palette = Palette::standard;
  bool render = true;               // false: write .dat and .gp only
  std::string gnuplot = "gnuplot";  // executable
  std::string tool = "compare";     // named in each script's first line
};

struct FigureRecord {
  std::string name;                // file stem, e.g. "fig2_s6_hist"
  std::string title;               // one line
  std::vector<std::string> files;  // data and script files written (relative to the folder)
  std::string png, pdf;            // rendered files (empty when not rendered)
  std::string note;                // why something is missing
};

struct Terminals {
  std::string png = "pngcairo", pdf = "pdfcairo";  // empty pdf: none
  bool gnuplot = true;
};
// Asks `gnuplot -e 'set terminal'` which terminals exist (pngcairo/png, pdfcairo).
Terminals probe_terminals(const std::string& gnuplot);

struct Colours {
  std::string exp = "#000000", sim = "#0072B2";
  std::string cls[kNumClassBins];  // HCP, FCC, surface hexagon, BCC, other
  std::string palette;             // gnuplot `set palette` command
};
Colours colours_for(Palette p);

// A number for a data file or script: %.10g, NaN for non-finite values.
std::string gp_num(double v);
// Literal text inside a single-quoted enhanced-mode string: quotes doubled, _ ^ { } @ & ~ escaped
// (a file name "exp_a" would otherwise print "exp" with a subscript a).
std::string gp_text(const std::string& s);
// The PDF font size (pt) of a page `width_in` inches wide: 9 pt when scaled to an 85 mm column.
int pdf_font_pt(double width_in);

// One output folder; figures are written through it one at a time.
class GnuplotWriter {
 public:
  GnuplotWriter(std::string dir, const Terminals& t, const FigureOptions& o, const Colours& c)
      : dir_(std::move(dir)), term_(t), opt_(o), col_(c) {}

  // Opens DIR/FILE for writing and records it in rec.files; throws gx::Error when it cannot.
  std::ofstream open(FigureRecord& rec, const std::string& file);

  // Writes NAME.gp around `body` (the plotting commands, run once per output format) and renders
  // it; a rendering failure is recorded in rec.note, never thrown.
  void script(FigureRecord& rec, int w, int h, const std::string& setup, const std::string& body);

  const Colours& colours() const { return col_; }

 private:
  std::string dir_;
  Terminals term_;
  FigureOptions opt_;
  Colours col_;
};


}  // namespace gx::cmp
