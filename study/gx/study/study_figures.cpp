#include "gx/study/study_figures.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "gx/ana/histogram.hpp"
#include "gx/errors.hpp"

namespace gx::study {

namespace fs = std::filesystem;
using cmp::FigureRecord;
using cmp::gp_num;
using cmp::gp_text;

namespace {
const char* kLine[] = {"#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000"};
std::string line_colour(std::size_t i) { return kLine[i % 7]; }


// x of the time plots: vibration periods of the settled and vibrating frames (stage 0, 1).
const char* kVibX = "($3<=1?$1:NaN)";
}  // namespace

// An empty panel saying why: `plot NaN` or an empty file is a gnuplot error that would stop the
// whole figure, a function outside fixed ranges draws an empty frame.
std::string gp_quote(const std::string& s) { return "'" + s + "'"; }

std::string empty_panel(const std::string& why) {
  return "  set label 99 '" + why + "' at graph 0.5,0.5 center\n  plot [0:1][0.1:1] 2 notitle\n  unset label 99\n";
}

namespace {
}  // namespace

std::string value_label(const std::string& axis, const std::string& value) {
  if (axis.empty()) return "";
  char buf[96];
  const double v = std::atof(value.c_str());
  if (axis == "preset") return value;
  if (axis == "container.diameter") return std::snprintf(buf, sizeof buf, "D = %g mm", v * 1e3), buf;
  if (axis == "vibration.amplitude_d") return std::snprintf(buf, sizeof buf, "A = %gd", v), buf;
  if (axis == "vibration.amplitude") return std::snprintf(buf, sizeof buf, "A = %g mm", v * 1e3), buf;
  if (axis == "material.friction") return "mu = " + value;
  const auto dot = axis.rfind('.');
  return (dot == std::string::npos ? axis : axis.substr(dot + 1)) + " = " + value;
}

const RunData* StudyFigures::run(const std::string& g, const std::string& a, const std::string& mu) const {
  std::map<std::string, std::string> fixed;
  if (!d_.geometry_axis.empty()) fixed[d_.geometry_axis] = g;
  if (!d_.amplitude_axis.empty()) fixed[d_.amplitude_axis] = a;
  if (!d_.friction_axis.empty() && !mu.empty()) fixed[d_.friction_axis] = mu;
  return d_.pick(fixed);
}

void StudyFigures::missing(FigureRecord& rec, const std::string& why) {
  rec.note = why;
  figs_.push_back(rec);
}

void StudyFigures::write_series() {
  std::error_code ec;
  fs::create_directories(fs::path(dir_) / "data", ec);
  if (ec) throw Error("cannot create " + dir_ + "/data: " + ec.message());
  for (const auto& r : d_.runs()) {
    if (!r.done) continue;
    std::ofstream f(fs::path(dir_) / series_file(r));
    if (!f) throw Error("cannot write " + dir_ + "/" + series_file(r));
    f << "# run " << r.hash << ": " << r.label << "\n"
      << "# periods time_s stage F6 F6_cw F6_bw F6_core gamma phi_voronoi_mean GT_mean GT_HC GT_MO GT_LL "
         "n_distorted_hcp_cw n_rupture_cw (stage 0 settled, 1 vibrating, 2 relaxed; GT in m^2/s^2)\n";
    const Series& s = r.series;
    for (std::size_t k = 0; k < s.size(); ++k)
      f << gp_num(s.periods[k]) << ' ' << gp_num(s.time[k]) << ' ' << s.stage[k] << ' ' << gp_num(s.F6[k]) << ' '
        << gp_num(s.F6_cw[k]) << ' ' << gp_num(s.F6_bw[k]) << ' ' << gp_num(s.F6_core[k]) << ' ' << gp_num(s.gamma[k])
        << ' ' << gp_num(s.phi_voronoi_mean[k]) << ' ' << gp_num(s.GT_mean[k]) << ' ' << gp_num(s.GT_HC[k]) << ' '
        << gp_num(s.GT_MO[k]) << ' ' << gp_num(s.GT_LL[k]) << ' ' << gp_num(s.n_distorted_cw[k]) << ' '
        << gp_num(s.n_rupture_cw[k]) << "\n";
  }
}

void StudyFigures::write_all(const ExperimentLine& exp) {
  figs_.clear();
  phases_.clear();
  write_series();
  fig1();
  for (std::size_t a = 0; a < amplitudes().size(); ++a) fig2(a);
  fig3();
  fig4_s6();
  fig4_gt();
  fig5();
  fig6();
  for (std::size_t a = 0; a < amplitudes().size(); ++a) fig7(a);
  fig8(exp);
}

// ---- Fig. 1: Voronoi phi histograms and gamma(t), F6(t) ------------------------------------------
void StudyFigures::fig1() {
  FigureRecord rec{"fig1_packing", "Voronoi packing fraction of the initial and final relaxed states; gamma(t) and F6(t)",
                   {}, "", "", ""};
  const auto G = geometries(), A = amplitudes();
  std::ostringstream body;
  body << "  set multiplot layout " << G.size() << ",2\n  set grid\n";
  bool any = false;
  for (std::size_t g = 0; g < G.size(); ++g) {
    const std::string name = rec.name + "_" + std::to_string(g) + ".dat";
    std::vector<ana::Histogram1D> h;
    std::vector<std::string> titles;
    auto add_hist = [&](const Packing* p, const std::string& what) {
      ana::Histogram1D x = ana::Histogram1D::voronoi_phi();
      if (p && p->fields.count("phi_voronoi")) x.add(p->fields.at("phi_voronoi"));
      char t[160];  // enhanced-text markup: only `what` needs escaping
      std::snprintf(t, sizeof t, ": \xCE\xB3 = %.4f, F_6 = %.4f",
                    p ? p->observables.count("packing_fraction") ? p->observables.at("packing_fraction") : NAN : NAN,
                    p ? p->observables.count("F6") ? p->observables.at("F6") : NAN : NAN);
      h.push_back(x);
      titles.push_back(gp_text(what) + t);
    };
    const RunData* first = run(G[g], A.front());
    add_hist(first ? d_.frame(*first, 0) : nullptr, "initial");
    for (const auto& a : A) {
      const RunData* r = run(G[g], a);
      add_hist(r ? d_.frame(*r, -1) : nullptr, "final " + value_label(d_.amplitude_axis, a));
    }
    {
      auto f = w_.open(rec, name);
      f << "# phi_bin_centre density_initial";
      for (const auto& a : A) f << " density_final_" << a;
      f << " (" << value_label(d_.geometry_axis, G[g]) << "; Voronoi cell packing fraction, bins of "
        << gp_num(h[0].width()) << ")\n";
      std::vector<std::vector<double>> dens;
      for (auto& x : h) dens.push_back(x.total() > 0 ? x.density() : std::vector<double>(x.bins(), 0.0));
      for (int k = 0; k < h[0].bins(); ++k) {
        f << gp_num(h[0].bin_centre(k));
        for (auto& d : dens) f << ' ' << gp_num(d[k]);
        f << "\n";
      }
    }
    body << "  set title " << gp_quote(gp_text(value_label(d_.geometry_axis, G[g]) + ": Voronoi cell packing fraction"))
         << "\n  set xlabel 'local packing fraction'; set ylabel 'probability density'; set key top left font ',9'\n"
         << "  set style fill transparent solid 0.35 noborder\n  plot ";
    for (std::size_t i = 0; i < h.size(); ++i)
      body << (i ? ", " : "") << gp_quote(name) << " u 1:" << i + 2 << " w boxes lc rgb '" << line_colour(i) << "' t "
           << gp_quote(titles[i]);
    body << "\n  set title " << gp_quote(gp_text(value_label(d_.geometry_axis, G[g]) + ": packing fraction and F6 while vibrating"))
         << "\n  set xlabel 'vibration periods'; set ylabel 'F_6'; set y2label '\xCE\xB3 (packing fraction)'; set y2tics; set ytics nomirror\n"
         << "  set key bottom right font ',9'\n  plot ";
    bool first_line = true;
    for (std::size_t a = 0; a < A.size(); ++a) {
      const RunData* r = run(G[g], A[a]);
      if (!r) continue;
      any = true;
      const std::string s = gp_quote(series_file(*r)), lab = value_label(d_.amplitude_axis, A[a]);
      body << (first_line ? "" : ", ") << s << " u " << kVibX << ":4 w l lw 2 lc rgb '" << line_colour(a) << "' t "
           << gp_quote("F_6, " + gp_text(lab)) << ", " << s << " u " << kVibX << ":8 axes x1y2 w l dt 2 lc rgb '"
           << line_colour(a) << "' t " << gp_quote("\xCE\xB3, " + gp_text(lab));
      first_line = false;
    }
    if (first_line) body << "[0:1][0.1:1] 2 notitle";
    body << "\n  unset y2tics; unset y2label; set ytics mirror\n";
  }
  body << "  unset multiplot\n";
  if (!any) return missing(rec, "no finished run");
  w_.script(rec, 1300, 360 * int(G.size()), "", body.str());
  figs_.push_back(rec);
}

// ---- Fig. 3: F6 per region -------------------------------------------------------------------------
void StudyFigures::fig3() {
  FigureRecord rec{"fig3_regions", "F6 of the cylindrical-wall layer (CW), the bottom-wall layer (BW) and the core", {}, "", "", ""};
  const auto G = geometries(), A = amplitudes();
  const int cols = G.size() > 1 ? 2 : 1, rows = int((G.size() + cols - 1) / cols);
  std::ostringstream body;
  body << "  set multiplot layout " << rows << "," << cols << "\n  set grid; set xlabel 'vibration periods'; set ylabel 'F_6'\n"
       << "  set key bottom right font ',9'\n";
  bool any = false;
  for (const auto& g : G) {
    body << "  set title " << gp_quote(gp_text(value_label(d_.geometry_axis, g) + " (solid: " +
                                             value_label(d_.amplitude_axis, A.front()) +
                                             (A.size() > 1 ? ", dashed: " + value_label(d_.amplitude_axis, A.back()) : "") + ")"))
         << "\n  plot ";
    bool first = true;
    for (std::size_t a = 0; a < A.size(); ++a) {
      const RunData* r = run(g, A[a]);
      if (!r) continue;
      any = true;
      const std::string s = gp_quote(series_file(*r)), dt = a == 0 ? "1" : "2";
      const std::string sfx = A.size() > 1 ? ", " + value_label(d_.amplitude_axis, A[a]) : "";
      body << (first ? "" : ", ") << s << " u " << kVibX << ":5 w l lw 2 dt " << dt << " lc rgb '#D55E00' t "
           << gp_quote(gp_text("CW" + sfx)) << ", " << s << " u " << kVibX << ":6 w l lw 2 dt " << dt
           << " lc rgb '#0072B2' t " << gp_quote(gp_text("BW" + sfx)) << ", " << s << " u " << kVibX << ":7 w l lw 2 dt "
           << dt << " lc rgb '#009E73' t " << gp_quote(gp_text("core" + sfx));
      first = false;
    }
    if (first) body << "[0:1][0.1:1] 2 notitle";
    body << "\n";
  }
  body << "  unset multiplot\n";
  if (!any) return missing(rec, "no finished run");
  w_.script(rec, 1200, 420 * rows, "", body.str());
  figs_.push_back(rec);
}

// ---- Fig. 4a: S6 distributions over time -----------------------------------------------------------
void StudyFigures::fig4_s6() {
  FigureRecord rec{"fig4_s6_distributions", "S6 distributions at the report's vibration periods", {}, "", "", ""};
  const auto G = geometries(), A = amplitudes();
  std::ostringstream body;
  body << "  set multiplot layout " << G.size() << "," << A.size()
       << "\n  set grid; set xlabel 'S_6'; set ylabel 'probability density'; set key top left font ',8'\n"
       << "  set xrange [0:12]\n";
  bool any = false;
  for (std::size_t g = 0; g < G.size(); ++g)
    for (std::size_t a = 0; a < A.size(); ++a) {
      const RunData* r = run(G[g], A[a]);
      body << "  set title " << gp_quote(gp_text(value_label(d_.geometry_axis, G[g]) + ", " + value_label(d_.amplitude_axis, A[a])))
           << "\n";
      if (!r) {
        body << empty_panel("not finished");
        continue;
      }
      any = true;
      const std::string name = rec.name + "_" + std::to_string(g) + "_" + std::to_string(a) + ".dat";
      std::vector<std::vector<double>> dens;
      std::vector<double> got;
      ana::Histogram1D proto = ana::Histogram1D::s6_paper();
      for (double p : d_.periods) {
        const Packing* f = d_.frame(*r, p);
        if (!f || !f->fields.count("s6")) continue;
        ana::Histogram1D h = ana::Histogram1D::s6_paper();
        h.add(f->fields.at("s6"));
        dens.push_back(h.total() > 0 ? h.density() : std::vector<double>(h.bins(), 0.0));
        got.push_back(f->observables.count("periods") ? f->observables.at("periods") : p);
      }
      {
        auto f = w_.open(rec, name);
        f << "# S6_bin_centre then the density at periods";
        for (double p : got) f << ' ' << gp_num(p);
        f << " (bins of 0.5 on [0, 12]; the frame nearest to each report period)\n";
        for (int k = 0; k < proto.bins(); ++k) {
          f << gp_num(proto.bin_centre(k));
          for (auto& d : dens) f << ' ' << gp_num(d[k]);
          f << "\n";
        }
      }
      body << "  plot ";
      for (std::size_t i = 0; i < got.size(); ++i)
        body << (i ? ", " : "") << gp_quote(name) << " u 1:" << i + 2 << " w l lw 2 lc palette frac "
             << gp_num(got.size() > 1 ? double(i) / double(got.size() - 1) : 0.0) << " t "
             << gp_quote(gp_text(gp_num(got[i]) + " periods"));
      if (got.empty()) body << "[0:1][0.1:1] 2 notitle";
      body << "\n";
    }
  body << "  unset multiplot\n";
  if (!any) return missing(rec, "no finished run");
  w_.script(rec, 560 * int(A.size()), 380 * int(G.size()), "unset colorbox\n", body.str());
  figs_.push_back(rec);
}

// ---- Fig. 4b-d: granular temperature of the groups ---------------------------------------------------
void StudyFigures::fig4_gt() {
  FigureRecord rec{"fig4_granular_temperature",
                   "Granular temperature of the highly crystallised (HC), moderately ordered (MO) and liquid-like (LL) "
                   "particles and the average (AVE)", {}, "", "", ""};
  const auto G = geometries(), A = amplitudes();
  std::ostringstream body;
  body << "  set multiplot layout " << G.size() << "," << A.size()
       << "\n  set grid; set logscale y; set format y '10^{%L}'; set xlabel 'vibration periods'"
       << "; set ylabel 'GT (m^2/s^2)'; set key top right font ',9'\n";
  bool any = false;
  for (const auto& g : G)
    for (const auto& a : A) {
      const RunData* r = run(g, a);
      body << "  set title " << gp_quote(gp_text(value_label(d_.geometry_axis, g) + ", " + value_label(d_.amplitude_axis, a)))
           << "\n";
      if (!r) {
        body << empty_panel("not finished");
        continue;
      }
      any = true;
      const std::string s = gp_quote(series_file(*r));
      const char* x = "($3==1?$1:NaN)";  // vibrating frames only: the settled bed is at rest
      body << "  plot " << s << " u " << x << ":11 w lp pt 7 ps 0.4 lw 2 lc rgb '#0072B2' t 'HC', " << s << " u " << x
           << ":12 w lp pt 7 ps 0.4 lw 2 lc rgb '#009E73' t 'MO', " << s << " u " << x
           << ":13 w lp pt 7 ps 0.4 lw 2 lc rgb '#D55E00' t 'LL', " << s << " u " << x
           << ":10 w l lw 2 dt 2 lc rgb '#000000' t 'AVE'\n";
    }
  body << "  unset multiplot\n";
  if (!any) return missing(rec, "no finished run");
  w_.script(rec, 560 * int(A.size()), 380 * int(G.size()), "", body.str());
  figs_.push_back(rec);
}

// ---- Fig. 6 (counts and where): distorted HCP and rupture near the cylindrical wall ------------------
void StudyFigures::fig6() {
  FigureRecord rec{"fig6_rupture",
                   "Distorted-HCP (0.465 <= Q6 <= 0.505, W4 >= 0.08) and rupture (|W4| <= 0.02) particles in the "
                   "cylindrical-wall layer", {}, "", "", ""};
  const auto G = geometries(), A = amplitudes();
  std::ostringstream body;
  body << "  set multiplot layout 1," << A.size() + 1 << "\n  set grid; set key top left font ',9'; set yrange [0:*]\n";
  bool any = false;
  for (const auto& a : A) {
    body << "  set title " << gp_quote(gp_text("CW layer, " + value_label(d_.amplitude_axis, a) + " (solid: distorted HCP, dashed: rupture)"))
         << "\n  set xlabel 'vibration periods'; set ylabel 'particles'\n  plot ";
    bool first = true;
    for (std::size_t g = 0; g < G.size(); ++g) {
      const RunData* r = run(G[g], a);
      if (!r) continue;
      any = true;
      const std::string s = gp_quote(series_file(*r));
      body << (first ? "" : ", ") << s << " u " << kVibX << ":14 w l lw 2 lc rgb '" << line_colour(g) << "' t "
           << gp_quote(gp_text(value_label(d_.geometry_axis, G[g]))) << ", " << s << " u " << kVibX
           << ":15 w l lw 2 dt 2 lc rgb '" << line_colour(g) << "' notitle";
      first = false;
    }
    if (first) body << "[0:1][0.1:1] 2 notitle";
    body << "\n";
  }
  // Where: the unrolled cylindrical wall (arc length R theta, z) of the first geometry at the
  // strongest amplitude, last vibrating frame.
  const RunData* r = run(G.front(), A.back());
  const int kv = r ? r->series.last_vibrating() : -1;
  const Packing* f = r && kv >= 0 && r->frames.count(kv) ? &r->frames.at(kv) : nullptr;
  const std::string name = rec.name + "_wall.dat";
  std::size_t n_wall = 0;
  {
    auto out = w_.open(rec, name);
    out << "# arc_mm z_mm kind (CW-layer particles of " << (r ? r->label : "-")
        << ", last vibrating frame; kind 1 distorted HCP, 2 rupture, 0 other)\n";
    if (f && f->int_fields.count("region") && f->int_fields.count("fig6_class")) {
      const auto& reg = f->int_fields.at("region");
      const auto& cls = f->int_fields.at("fig6_class");
      for (std::size_t i = 0; i < f->size(); ++i) {
        if (!(reg[i] & ana::kRegionCW)) continue;
        const Vec3& p = f->position[i];
        const int kind = cls[i] == ana::kClassDistortedHCP ? 1 : cls[i] == ana::kClassRupture ? 2 : 0;
        out << gp_num(r->container_radius * std::atan2(p.y(), p.x()) * 1e3) << ' ' << gp_num(p.z() * 1e3) << ' '
            << kind << "\n";
        ++n_wall;
      }
    }
  }
  body << "  set title " << gp_quote(gp_text("where: the unrolled wall, " + (r ? r->label : std::string("no run"))))
       << "\n  set xlabel 'R {/Symbol q} (mm)'; set ylabel 'z (mm)'; set size ratio -1\n";
  if (n_wall == 0)
    body << empty_panel("no CW particles") << "  set size noratio\n  unset multiplot\n";
  else
    body << "  plot " << gp_quote(name) << " u 1:($3==0?$2:NaN) w p pt 7 ps 0.5 lc rgb '#BBBBBB' t 'other CW', '' u 1:($3==1?$2:NaN) "
       << "w p pt 7 ps 0.8 lc rgb '#0072B2' t 'distorted HCP', '' u 1:($3==2?$2:NaN) w p pt 7 ps 0.8 lc rgb '#E69F00' t 'rupture'\n"
       << "  set size noratio\n  unset multiplot\n";
  if (!any) return missing(rec, "no finished run");
  w_.script(rec, 520 * int(A.size() + 1), 460, "", body.str());
  figs_.push_back(rec);
}

// ---- Fig. 8: F6(t) per friction from the same initial state -----------------------------------------
void StudyFigures::fig8(const ExperimentLine& exp) {
  FigureRecord rec{"fig8_friction", "F6(t) of the frictionless and frictional runs from the same initial state", {}, "", "", ""};
  const auto G = geometries(), A = amplitudes();
  const auto M = d_.values(d_.friction_axis);
  const int cols = G.size() > 1 ? 2 : 1, rows = int((G.size() + cols - 1) / cols);
  std::ostringstream setup, body;
  if (exp.present) setup << "F6_exp = " << gp_num(exp.F6) << "\n";
  body << "  set multiplot layout " << rows << "," << cols
       << "\n  set grid; set xlabel 'vibration periods'; set ylabel 'F_6'; set key bottom right font ',9'\n";
  bool any = false;
  for (const auto& g : G) {
    body << "  set title " << gp_quote(gp_text(value_label(d_.geometry_axis, g) +
                                             " (points at the right: final relaxed states)"))
         << "\n  plot ";
    bool first = true;
    for (std::size_t m = 0; m < M.size(); ++m)
      for (std::size_t a = 0; a < A.size(); ++a) {
        const RunData* r = run(g, A[a], M[m]);
        if (!r) continue;
        any = true;
        const std::string s = gp_quote(series_file(*r));
        const std::string lab = value_label(d_.friction_axis, M[m]) + (A.size() > 1 ? ", " + value_label(d_.amplitude_axis, A[a]) : "");
        body << (first ? "" : ", ") << s << " u " << kVibX << ":4 w l lw 2 dt " << a + 1 << " lc rgb '" << line_colour(m)
             << "' t " << gp_quote(gp_text(lab.empty() ? r->label : lab)) << ", " << s
             << " u ($3==2?$1:NaN):4 w p pt 5 ps 1 lc rgb '" << line_colour(m) << "' notitle";
        first = false;
      }
    if (exp.present)
      body << (first ? "" : ", ") << "F6_exp w l lw 2 dt 3 lc rgb '#000000' t " << gp_quote(gp_text(exp.label)), first = false;
    if (first) body << "[0:1][0.1:1] 2 notitle";
    body << "\n";
  }
  body << "  unset multiplot\n";
  if (!any) return missing(rec, "no finished run");
  w_.script(rec, 1200, 420 * rows, setup.str(), body.str());
  figs_.push_back(rec);
}

}  // namespace gx::study
