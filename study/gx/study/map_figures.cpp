// The map figures of StudyFigures (study_figures.hpp): Figs. 2, 5 and 7.
#include <cmath>
#include <sstream>

#include "gx/ana/coarse_grain.hpp"
#include "gx/ana/histogram.hpp"
#include "gx/cmp/compare_run.hpp"
#include "gx/study/phase_rule.hpp"
#include "gx/study/study_figures.hpp"

namespace gx::study {

using cmp::FigureRecord;
using cmp::gp_num;
using cmp::gp_text;

namespace {


// Top of the bed: the lid if there is one, else the highest sphere.
double bed_top(const Packing& f) {
  if (std::isfinite(f.container.cylinder.lid_z) && f.container.cylinder.lid_z > 0) return f.container.cylinder.lid_z;
  double top = 0;
  for (std::size_t i = 0; i < f.size(); ++i) top = std::max(top, f.position[i].z() + f.radius[i]);
  return top;
}

// Coarse-grained S6 (eqs 10-11, hbar: the local mean) on the three central planes of the bed:
// x = 0 (u = y, v = z), y = 0 (u = x, v = z), z = mid-bed (u = x, v = y); spacing d/3. Written as
// three gnuplot index blocks "u_mm v_mm S6".
bool write_s6_slices(std::ostream& o, const Packing& f, double d) {
  ana::CoarseGrain cg(3.0);
  cg.set_particles(f.position, f.radius, f.fields.at("s6"));
  const double R = f.container.cylinder.radius, top = bed_top(f), h = d / 3.0;
  if (!(h > 0) || !(R > 0) || !(top > 0)) return false;  // no particles or no cylinder: nothing to map
  const int nr = std::max(2, int(std::ceil(2 * R / h)) + 1), nz = std::max(2, int(std::ceil(top / h)) + 1);
  for (int plane = 0; plane < 3; ++plane) {
    Vec3List pts;
    const int nu = nr, nv = plane == 2 ? nr : nz;
    for (int j = 0; j < nv; ++j)
      for (int i = 0; i < nu; ++i) {
        const double u = -R + 2 * R * i / (nu - 1);
        const double v = plane == 2 ? -R + 2 * R * j / (nv - 1) : top * j / (nv - 1);
        pts.push_back(plane == 0 ? Vec3(0, u, v) : plane == 1 ? Vec3(u, 0, v) : Vec3(u, v, 0.5 * top));
      }
    std::vector<double> dens, wt;
    cg.evaluate(pts, dens, wt);
    o << "# plane " << (plane == 0 ? "x = 0 (u = y, v = z)" : plane == 1 ? "y = 0 (u = x, v = z)" : "z = mid-bed (u = x, v = y)")
      << ": u_mm v_mm coarse_grained_S6 (NaN outside the container or where no kernel reaches)\n";
    for (int j = 0; j < nv; ++j) {
      for (int i = 0; i < nu; ++i) {
        const std::size_t k = std::size_t(j) * nu + i;
        const double u = plane == 0 ? pts[k].y() : pts[k].x(), v = plane == 2 ? pts[k].y() : pts[k].z();
        const bool inside = plane != 2 || u * u + v * v <= R * R;
        const double s = inside && wt[k] > 0 ? dens[k] / wt[k] : std::nan("");
        o << gp_num(u * 1e3) << ' ' << gp_num(v * 1e3) << ' ' << gp_num(s) << "\n";
      }
      o << "\n";
    }
    o << "\n";
  }
  return true;
}

const char* kPhaseFill[] = {"#FFFFFF", "#DCEBFA", "#FFF0C8", "#F8D2D2"};

}  // namespace

// ---- Fig. 2: the phase diagram of coarse-grained S6 -------------------------------------------------
void StudyFigures::fig2(std::size_t ai) {
  const auto G = geometries(), A = amplitudes();
  const std::string a = A[ai];
  FigureRecord rec{"fig2_phase_A" + std::to_string(ai),
                   "Phase diagram, " + value_label(d_.amplitude_axis, a) +
                       ": coarse-grained S6 on the central planes (x = 0 | y = 0 | z = mid-bed); backgrounds: "
                       "blue dual-modes cooperating, yellow single-mode prevailing, red sole-mode dictating",
                   {}, "", "", ""};
  const auto& P = d_.periods;
  const double cw = 0.86 / P.size(), ch = 0.84 / G.size(), x0 = 0.085, y_top = 0.92;
  std::ostringstream body;
  body << "  set multiplot\n  set cbrange [0:12]; unset key; unset xtics; unset ytics; unset colorbox\n"
       << "  set lmargin 0; set rmargin 0; set tmargin 0; set bmargin 0\n";
  bool any = false;
  std::string last_name;
  for (std::size_t g = 0; g < G.size(); ++g) {
    const RunData* r = run(G[g], a);
    std::vector<int> phase, leader;
    if (r) phase = classify_phases(r->series.F6_cw, r->series.F6_bw, r->series.stage, PhaseRule{}, &leader);
    const double ylo = y_top - (g + 1) * ch;
    body << "  set label 1 " << gp_quote(gp_text(value_label(d_.geometry_axis, G[g]))) << " at screen 0.005," << gp_num(ylo + ch / 2)
         << " font ',10'\n";
    for (std::size_t c = 0; c < P.size(); ++c) {
      const double xlo = x0 + c * cw;
      if (g == 0)
        body << "  set label 2 " << gp_quote(gp_text(gp_num(P[c]) + " periods")) << " at screen " << gp_num(xlo + cw / 2)
             << "," << gp_num(y_top + 0.03) << " center font ',11'\n";
      const int k = r ? r->series.nearest(P[c]) : -1;
      const Packing* f = r ? d_.frame(*r, P[c]) : nullptr;
      const int ph = k >= 0 ? phase[k] : 0;
      if (r && k >= 0) phases_.push_back({G[g], a, P[c], ph, leader[k]});
      body << "  set object 1 rect from screen " << gp_num(xlo) << "," << gp_num(ylo) << " to screen "
           << gp_num(xlo + cw) << "," << gp_num(ylo + ch) << " behind fc rgb '" << kPhaseFill[ph]
           << "' fs solid 1.0 noborder\n";
      std::string name;
      if (f && f->fields.count("s6")) {
        any = true;
        name = rec.name + "_" + std::to_string(g) + "_" + std::to_string(c) + ".dat";
        const std::string name_before = last_name;
        last_name = name;
        auto o = w_.open(rec, name);
        o << "# " << r->label << ", frame at " << gp_num(f->observables.count("periods") ? f->observables.at("periods") : NAN)
          << " periods, phase " << ph << " (" << phase_name(ph) << ")\n";
        if (!write_s6_slices(o, *f, r->diameter)) name.clear();
        if (name.empty()) last_name = name_before;
      }
      for (int plane = 0; plane < 3; ++plane) {
        const double sub = cw / 3.0;
        body << "  set origin " << gp_num(xlo + plane * sub + 0.003) << "," << gp_num(ylo + 0.01)
             << "; set size ratio -1 " << gp_num(sub - 0.006) << "," << gp_num(ch - 0.02) << "\n";
        if (name.empty())
          body << "  plot [0:1][0.1:1] 2 notitle\n";
        else
          body << "  plot " << gp_quote(name) << " index " << plane << " u 1:2:3 w image notitle\n";
        if (plane == 0) body << "  unset object 1; unset label 1; unset label 2\n";
      }
    }
  }
  // The one colour scale: a last, invisibly small plot of a map that draws only its colour box.
  for (int ph = 1; ph <= 3; ++ph) {
    const double lx = 0.085 + (ph - 1) * 0.28;
    body << "  set object " << 20 + ph << " rect from screen " << gp_num(lx) << ",0.012 to screen " << gp_num(lx + 0.025)
         << ",0.045 front fc rgb '" << kPhaseFill[ph] << "' fs solid 1.0 border lc rgb '#888888'\n"
         << "  set label " << 20 + ph << " '" << ph << ": " << phase_name(ph) << "' at screen " << gp_num(lx + 0.032)
         << ",0.028 font ',10'\n";
  }
  body << "  set colorbox user origin screen 0.955,0.1 size screen 0.012,0.7; set cbtics font ',9'\n"
       << "  set cblabel 'coarse-grained S_6'\n  set origin 0.0,0.0; set size 0.001,0.001\n  plot " << gp_quote(last_name)
       << " index 0 u 1:2:3 w image notitle\n  unset multiplot\n";
  if (!any) return missing(rec, "no finished run of " + value_label(d_.amplitude_axis, a));
  w_.script(rec, 260 * int(P.size()) + 120, 230 * int(G.size()) + 90, "set size ratio 0\n", body.str());
  figs_.push_back(rec);
}

namespace {
// The (W-hat4, Q6) density (histogram.hpp's standard view) as a gnuplot image block.
void write_w4q6(std::ostream& o, const Packing& f) {
  ana::Density2D d = ana::Density2D::w4_q6();
  d.add(f.fields.at("w4"), f.fields.at("q6"));
  const auto& v = d.density();
  o << "# W4 Q6 density (kernel density, bandwidth 0.01; integrates to 1 over the window)\n";
  for (int j = 0; j < d.ny(); ++j) {
    for (int i = 0; i < d.nx(); ++i)
      o << gp_num(d.x_centre(i)) << ' ' << gp_num(d.y_centre(j)) << ' ' << gp_num(v[std::size_t(i) * d.ny() + j]) << "\n";
    o << "\n";
  }
}
const char* kRefLines =
    "  set arrow 11 from -0.1593, graph 0 to -0.1593, graph 1 nohead front dt 2 lw 1.5 lc rgb '#E69F00'\n"
    "  set arrow 12 from graph 0, first 0.5745 to graph 1, first 0.5745 nohead front dt 2 lw 1.5 lc rgb '#E69F00'\n"
    "  set arrow 13 from 0.1341, graph 0 to 0.1341, graph 1 nohead front dt 2 lw 1.5 lc rgb '#009E73'\n"
    "  set arrow 14 from graph 0, first 0.4848 to graph 1, first 0.4848 nohead front dt 2 lw 1.5 lc rgb '#009E73'\n";
}  // namespace

// ---- Fig. 5: (W-hat4, Q6) density series -----------------------------------------------------------
void StudyFigures::fig5() {
  FigureRecord rec{"fig5_w4q6", "(W-hat4, Q6) densities over vibration periods; dashed: FCC (orange) and HCP (green)",
                   {}, "", "", ""};
  const auto A = amplitudes();
  const auto& P = d_.periods;
  std::vector<std::pair<std::string, std::string>> rows;
  for (const auto& g : d_.fig5)
    for (const auto& a : A) rows.emplace_back(g, a);
  std::ostringstream body;
  body << "  set multiplot layout " << rows.size() << "," << P.size()
       << "\n  set xrange [-0.25:0.25]; set yrange [0:0.7]; set xtics 0.1 font ',8'; set ytics 0.1 font ',8'\n"
       << "  unset colorbox; unset key\n" << kRefLines;
  bool any = false;
  for (std::size_t ri = 0; ri < rows.size(); ++ri) {
    const RunData* r = run(rows[ri].first, rows[ri].second);
    for (std::size_t c = 0; c < P.size(); ++c) {
      const Packing* f = r ? d_.frame(*r, P[c]) : nullptr;
      body << "  set title " << gp_quote(gp_text(value_label(d_.geometry_axis, rows[ri].first) + ", " +
                                               value_label(d_.amplitude_axis, rows[ri].second) + ", " + gp_num(P[c]) + " periods"))
           << " font ',9'\n";
      if (!f || !f->fields.count("w4")) {
        body << empty_panel("not finished");
        continue;
      }
      any = true;
      const std::string name = rec.name + "_" + std::to_string(ri) + "_" + std::to_string(c) + ".dat";
      {
        auto o = w_.open(rec, name);
        write_w4q6(o, *f);
      }
      body << "  plot " << gp_quote(name) << " u 1:2:3 w image notitle\n";
    }
  }
  body << "  unset multiplot\n";
  if (!any) return missing(rec, "no finished run of the Fig. 5 geometries");
  w_.script(rec, 250 * int(P.size()), 260 * int(rows.size()), "set xlabel 'W_4' font ',8'; set ylabel 'Q_6' font ',8'\n",
            body.str());
  figs_.push_back(rec);
}

// ---- Fig. 7: final relaxed densities and the packing coloured by class -----------------------------
void StudyFigures::fig7(std::size_t ai) {
  const auto G = geometries();
  const std::string a = amplitudes()[ai];
  FigureRecord rec{"fig7_final_A" + std::to_string(ai),
                   "Final relaxed state, " + value_label(d_.amplitude_axis, a) +
                       ": (W-hat4, Q6) density and the central slab |y| <= d/2 coloured by class",
                   {}, "", "", ""};
  std::ostringstream body;
  body << "  set multiplot layout " << G.size() << ",2\n  unset colorbox\n";
  bool any = false;
  for (std::size_t g = 0; g < G.size(); ++g) {
    const RunData* r = run(G[g], a);
    const Packing* f = r ? d_.frame(*r, -1) : nullptr;
    const std::string title = value_label(d_.geometry_axis, G[g]);
    if (!f || !f->fields.count("w4") || !f->int_fields.count("class")) {
      body << "  set title " << gp_quote(gp_text(title + ": not finished")) << "\n" << empty_panel("not finished")
           << empty_panel("not finished");
      continue;
    }
    any = true;
    const std::string dn = rec.name + "_" + std::to_string(g) + "_density.dat", sn = rec.name + "_" + std::to_string(g) + "_slab.dat";
    {
      auto o = w_.open(rec, dn);
      write_w4q6(o, *f);
    }
    {
      auto o = w_.open(rec, sn);
      o << "# x_mm z_mm radius_mm class_bin (0 HCP, 1 FCC, 2 surface hexagon, 3 BCC, 4 other; |y| <= d/2)\n";
      const auto& cls = f->int_fields.at("class");
      for (std::size_t i = 0; i < f->size(); ++i)
        if (std::abs(f->position[i].y()) <= 0.5 * r->diameter)
          o << gp_num(f->position[i].x() * 1e3) << ' ' << gp_num(f->position[i].z() * 1e3) << ' '
            << gp_num(f->radius[i] * 1e3 * 0.9) << ' ' << cmp::class_bin(cls[i]) << "\n";
    }
    body << "  set title " << gp_quote(gp_text(title) + ": (W_4, Q_6) density") << "\n" << kRefLines
         << "  set xrange [-0.25:0.25]; set yrange [0:0.7]; set xlabel 'W_4'; set ylabel 'Q_6'; unset key\n"
         << "  plot " << gp_quote(dn) << " u 1:2:3 w image notitle\n"
         << "  unset arrow 11; unset arrow 12; unset arrow 13; unset arrow 14; set autoscale xy\n"
         << "  set title " << gp_quote(gp_text(title + ": central slab |y| <= d/2 by class"))
         << "\n  set xlabel 'x (mm)'; set ylabel 'z (mm)'; set size ratio -1; set style fill solid 0.9 border lc rgb '#444444'\n"
         << "  set key outside right top font ',9'\n"
         << "  plot " << gp_quote(sn) << " u 1:2:3:($4==0?0xD62728:$4==1?0x1F77B4:$4==2?0x2CA02C:$4==3?0x9467BD:0xF2D22E) "
         << "w circles lc rgb variable notitle, NaN w p pt 7 ps 2 lc rgb '#D62728' t 'HCP', NaN w p pt 7 ps 2 lc rgb "
         << "'#1F77B4' t 'FCC', NaN w p pt 7 ps 2 lc rgb '#2CA02C' t 'surface hex.', NaN w p pt 7 ps 2 lc rgb '#9467BD' "
         << "t 'BCC', NaN w p pt 7 ps 2 lc rgb '#F2D22E' t 'other'\n  set size noratio; unset key\n";
  }
  body << "  unset multiplot\n";
  if (!any) return missing(rec, "no finished run of " + value_label(d_.amplitude_axis, a));
  w_.script(rec, 1100, 420 * int(G.size()), "", body.str());
  figs_.push_back(rec);
}

}  // namespace gx::study
