#include "gx/cmp/gnuplot_figure.hpp"

#include <sys/stat.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>

#include "gx/errors.hpp"
#include "gx/interrupt.hpp"

namespace gx::cmp {

static Terminals probe_once(const std::string& gnuplot);  // the `gnuplot -e "set terminal"` query

Palette parse_palette(const std::string& text) {
  if (text == "default") return Palette::standard;
  if (text == "paper") return Palette::paper;
  if (text == "cb") return Palette::colour_blind;
  throw UsageError("--palette must be default, paper or cb (got '" + text + "')");
}

const char* palette_name(Palette p) {
  switch (p) {
    case Palette::standard: return "default";
    case Palette::paper: return "paper";
    case Palette::colour_blind: return "cb";
  }
  return "?";
}

Terminals probe_terminals(const std::string& gnuplot) {
  // Asked once per executable and process: a comparison of many pairs writes many figure sets.
  static std::mutex mutex;
  static std::map<std::string, Terminals> known;
  std::lock_guard<std::mutex> lock(mutex);
  if (auto it = known.find(gnuplot); it != known.end()) return it->second;
  return known[gnuplot] = probe_once(gnuplot);
}

static Terminals probe_once(const std::string& gnuplot) {
  Terminals t;
  const std::string cmd = gnuplot + " -e 'set terminal' 2>&1";
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) {
    t.gnuplot = false;
    return t;
  }
  std::string out;
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  const int rc = ::pclose(p);
  if (rc != 0 && out.find("terminal") == std::string::npos) {
    t.gnuplot = false;
    return t;
  }
  auto has = [&](const std::string& name) {
    std::istringstream is(out);
    std::string line;
    while (std::getline(is, line)) {
      std::istringstream ls(line);
      std::string first;
      ls >> first;
      if (first == name) return true;
    }
    return false;
  };
  t.png = has("pngcairo") ? "pngcairo" : (has("png") ? "png" : "");
  t.pdf = has("pdfcairo") ? "pdfcairo" : "";
  if (t.png.empty() && t.pdf.empty()) t.gnuplot = false;
  return t;
}

const char* kViridis =
    "set palette defined (0 '#440154', 0.125 '#472c7a', 0.25 '#3b518b', 0.375 '#2c718e', 0.5 '#21908d', "
    "0.625 '#27ad81', 0.75 '#5cc863', 0.875 '#aadc32', 1 '#fde725')";
const char* kRainbow =
    "set palette defined (0 '#00008f', 0.125 '#0000ff', 0.375 '#00ffff', 0.625 '#ffff00', 0.875 '#ff0000', 1 '#800000')";

Colours colours_for(Palette p) {
  Colours c;
  if (p == Palette::paper) {
    const char* std_cls[kNumClassBins] = {"#E41A1C", "#1F5FBF", "#2CA02C", "#8E44AD", "#F2D21B"};
    for (int i = 0; i < kNumClassBins; ++i) c.cls[i] = std_cls[i];
    c.exp = "#D62728";
    c.sim = "#1F5FBF";
    c.palette = kRainbow;
    return c;
  }
  // Default and cb: colour-blind safe. Okabe & Ito (2008) classes (vermillion, blue, bluish
  // green, reddish purple, yellow), viridis densities; the cb palette keeps its orange simulation.
  const char* cb[kNumClassBins] = {"#D55E00", "#0072B2", "#009E73", "#CC79A7", "#F0E442"};
  for (int i = 0; i < kNumClassBins; ++i) c.cls[i] = cb[i];
  c.exp = "#000000";
  c.sim = p == Palette::colour_blind ? "#E69F00" : "#0072B2";
  c.palette = kViridis;
  return c;
}

std::string gp_num(double v) {
  if (!std::isfinite(v)) return "NaN";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

int pdf_font_pt(double width_in) {
  // 9 pt once the page is scaled to an 85 mm (3.35 in) journal column.
  return static_cast<int>(std::ceil(9.0 * std::max(width_in, 3.35) / 3.35));
}

std::string gp_text(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '\'') o += "''";
    else if (std::string("_^{}@&~").find(c) != std::string::npos) o += std::string("\\") + c;
    else o += c;
  }
  return o;
}

std::ofstream GnuplotWriter::open(FigureRecord& rec, const std::string& file) {
  rec.files.push_back(file);
  std::ofstream f(dir_ + "/" + file);
  if (!f) throw Error("cannot write " + dir_ + "/" + file);
  f.precision(10);
  return f;
}

void GnuplotWriter::script(FigureRecord& rec, int w, int h, const std::string& setup, const std::string& body) {
  const std::string gp = rec.name + ".gp";
  {
    std::ofstream f = open(rec, gp);
    f << "# granxtal " << opt_.tool << ": " << rec.title << "\n"
      << "# Restyle freely and re-run in this folder: gnuplot " << gp << "\n"
      << "# Data: " << rec.name << "*.dat (columns named in each file's header).\n"
      << "reset\n" << col_.palette << "\n"
      << "exp_colour = '" << col_.exp << "'\nsim_colour = '" << col_.sim << "'\n";
    for (int i = 0; i < kNumClassBins; ++i) f << "class_colour_" << i << " = '" << col_.cls[i] << "'\n";
    f << setup << "\n";
    std::string formats;
    if (!term_.png.empty()) formats += "png";
    if (!term_.pdf.empty()) formats += formats.empty() ? "pdf" : " pdf";
    f << "do for [fmt in \"" << formats << "\"] {\n"
      << "  if (fmt eq \"png\") {\n"
      << "    set terminal " << (term_.png.empty() ? "pngcairo" : term_.png) << " size " << w << "," << h
      << (term_.png == "pngcairo" ? " enhanced font 'Sans,11'" : "") << "\n"
      << "    set output '" << rec.name << ".png'\n"
      << "  } else {\n"
      << "    set terminal pdfcairo size " << gp_num(w / 100.0) << "in," << gp_num(h / 100.0) << "in enhanced font 'Sans,"
      << pdf_font_pt(w / 100.0) << "'\n"
      << "    set output '" << rec.name << ".pdf'\n"
      << "  }\n"
      << body << "\n"
      << "  set output\n"
      << "}\n";
  }
  if (!opt_.render || !term_.gnuplot) {
    rec.note = opt_.render ? "gnuplot not found: data and script written, not rendered" : "not rendered (--no-figures)";
    return;
  }
  const std::string log = dir_ + "/" + rec.name + ".log";
  const std::string cmd = "cd '" + dir_ + "' && " + opt_.gnuplot + " " + gp + " > '" + rec.name + ".log' 2>&1";
  const int rc = run_shell(cmd);  // Ctrl-C / SIGTERM reach compare while gnuplot runs
  struct stat st {};
  const bool png_ok = !term_.png.empty() && ::stat((dir_ + "/" + rec.name + ".png").c_str(), &st) == 0 && st.st_size > 0;
  const bool pdf_ok = !term_.pdf.empty() && ::stat((dir_ + "/" + rec.name + ".pdf").c_str(), &st) == 0 && st.st_size > 0;
  if (png_ok) rec.png = rec.name + ".png";
  if (pdf_ok) rec.pdf = rec.name + ".pdf";
  if (rc == 0 && png_ok) {
    std::remove(log.c_str());
    if (term_.pdf.empty()) rec.note = "no pdfcairo terminal: PNG only";
  } else {
    rec.files.push_back(rec.name + ".log");
    rec.note = "gnuplot failed (see " + rec.name + ".log)";
  }
}


}  // namespace gx::cmp
