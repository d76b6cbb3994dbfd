#include "gx/cmp/figures.hpp"
#include "gx/cmp/gnuplot_figure.hpp"
#include "gx/interrupt.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <sys/stat.h>

#include "gx/ana/structure_class.hpp"
#include "gx/errors.hpp"

namespace gx::cmp {
namespace {

std::string num(double v) { return gp_num(v); }

std::string matched_suffix(std::size_t i, std::size_t n) { return n > 1 ? "_m" + std::to_string(i) : ""; }

// "; 3 outside the window" when particles lie outside the drawn (W-hat4, Q6) grid (they are not
// in the density); "" otherwise. Said on the figure, so that nothing is dropped silently.
std::string outside_window(const SideFrame& f, const DensityGrid& g) {
  std::size_t n = 0;
  for (std::size_t i = 0; i < f.size(); ++i)
    n += !(f.w4[i] >= g.w4_lo && f.w4[i] < g.w4_hi && f.q6[i] >= g.q6_lo && f.q6[i] < g.q6_hi);
  return n ? "; " + std::to_string(n) + " outside the window" : "";
}

// gnuplot rectangles shading what is not vibration on axis x: the settled frames before the
// vibration's start and the relaxation after it stopped (stages.hpp), each labelled.
std::string stage_shading(const CompareResult& r, const std::vector<double>& x) {
  const auto& st = r.stages.stage;
  if (st.empty() || x.empty()) return "";
  long last_settled = -1, last_vib = -1, last_relaxed = -1;
  for (std::size_t k = 0; k < st.size(); ++k) {
    if (st[k] == 0) last_settled = static_cast<long>(k);
    if (st[k] == 1) last_vib = static_cast<long>(k);
    if (st[k] == 2) last_relaxed = static_cast<long>(k);
  }
  std::ostringstream o;
  auto rect = [&](int id, double a, double b, const char* label) {
    if (!(b > a)) return;
    o << "  set object " << id << " rect from " << num(a) << ", graph 0 to " << num(b)
      << ", graph 1 behind fc rgb '#E6E6E6' fs solid 1.0 noborder\n"
      << "  set label " << id << " '" << label << "' at " << num(0.5 * (a + b)) << ", graph 0.97 center front font ',9'\n";
  };
  if (last_settled > 0) rect(11, x.front(), x[static_cast<std::size_t>(last_settled)], "settling");
  if (last_relaxed >= 0) {
    const std::size_t from = last_vib >= 0 ? static_cast<std::size_t>(last_vib) : (last_settled >= 0 ? static_cast<std::size_t>(last_settled) : 0);
    rect(12, x[from], x[static_cast<std::size_t>(last_relaxed)], "relaxation");
  }
  return o.str();
}

}  // namespace

// Central slab of a packing in units of d: (x, z, class bin) of particles with |y - y_c| <= d/2.
SideView side_view(const Packing& p, const SideFrame& f) {
  SideView v;
  if (p.position.empty()) return v;
  const double d = mean_diameter(p);
  double yc = 0.0;
  if (p.container.kind != Container::Kind::cylinder) {
    double lo = p.position[0].y(), hi = lo;
    for (const auto& r : p.position) lo = std::min(lo, r.y()), hi = std::max(hi, r.y());
    yc = 0.5 * (lo + hi);
  }
  std::vector<int> bin(p.position.size(), -1);  // -1: cut (not a statistic)
  for (std::size_t k = 0; k < f.source_index.size(); ++k) bin[f.source_index[k]] = class_bin(f.cls[k]);
  for (std::size_t i = 0; i < p.position.size(); ++i) {
    if (std::fabs(p.position[i].y() - yc) > 0.5 * d) continue;
    v.pts.push_back({p.position[i].x() / d, p.position[i].z() / d, static_cast<double>(bin[i])});
  }
  return v;
}

void FigureWriter::write(const CompareResult& r, const SideLoader& exp, const SideLoader& sim, const std::string& dir) {
  figures_.clear();
  warnings_.clear();
  Terminals term;
  if (options_.render) term = probe_terminals(options_.gnuplot);
  if (options_.render && !term.gnuplot) warnings_.push_back("gnuplot not found: figures are written as data and scripts only");
  GnuplotWriter w(dir, term, options_, colours_for(options_.palette));
  const SideFrame& E = exp.frames().front();
  const double nan = std::nan("");
  // Time axes are vibration periods from the vibration's start when the frequency is known.
  const bool in_periods = r.frequency > 0 && !r.periods.empty();
  const std::string xlabel = in_periods ? "vibration periods" : (r.time_axis == "step" ? "step" : "time (s)");
  std::vector<double> x = in_periods ? r.periods : r.time;
  const std::string shading = stage_shading(r, x);
  const double x_match = r.matched.empty() ? nan : (in_periods ? r.matched.front().crossing.periods : r.matched.front().crossing.time);

  // ---- 1: F6(t) ---------------------------------------------------------------------------------
  {
    FigureRecord rec{"fig1_f6_time", "F6(t) of the simulation, the experiment's F6 and the matched state; F6(t) per region", {}, "", "", ""};
    {
      auto f = w.open(rec, rec.name + ".dat");
      f << "# frame time_s periods F6 F6_cw F6_bw F6_core stage x (x: the plotted axis, " << xlabel
        << "; periods from the vibration's start; stage 0 settled, 1 vibrating, 2 relaxed, -1 unknown)\n";
      for (std::size_t k = 0; k < r.time.size(); ++k)
        f << k << ' ' << num(r.time[k]) << ' ' << num(r.periods.empty() ? nan : r.periods[k]) << ' '
          << num(r.F6[k]) << ' ' << num(r.F6_cw[k]) << ' ' << num(r.F6_bw[k]) << ' ' << num(r.F6_core[k]) << ' '
          << (r.stages.stage.empty() ? -1 : r.stages.stage[k]) << ' ' << num(x[k]) << "\n";
    }
    {
      auto f = w.open(rec, rec.name + "_match.dat");
      f << "# crossing_x F6_exp nearest_frame_x nearest_frame_F6 picked (x: " << xlabel << ")\n";
      for (std::size_t i = 0; i < r.match.crossings.size(); ++i) {
        const Crossing& c = r.match.crossings[i];
        const bool picked = std::find(r.match.picked.begin(), r.match.picked.end(), i) != r.match.picked.end();
        f << num(in_periods ? c.periods : c.time) << ' ' << num(r.match.target) << ' ' << num(x[c.nearest_frame]) << ' '
          << num(c.nearest_f6) << ' ' << (picked ? 1 : 0) << "\n";
      }
      if (r.match.outside)
        f << num(x[r.match.closest_frame]) << ' ' << num(r.match.closest_f6) << ' '
          << num(x[r.match.closest_frame]) << ' ' << num(r.match.closest_f6) << " 1\n";
    }
    std::ostringstream setup;
    setup << "F6_exp = " << num(r.f6_exp.F6) << "\nF6_exp_cw = " << num(r.f6_exp.cw) << "\nF6_exp_bw = "
          << num(r.f6_exp.bw) << "\nF6_exp_core = " << num(r.f6_exp.core) << "\n";
    std::ostringstream body;
    body << "  set multiplot layout 1,2\n" << shading
         << "  set xlabel '" << xlabel << "'; set ylabel 'F_6'; set key bottom right; set grid\n"
         << "  set title 'F_6(t) and the matched state'\n"
         << "  plot '" << rec.name << ".dat' u 9:4 w lp pt 7 ps 0.5 lc rgb sim_colour t 'simulation', \\\n"
         << "       F6_exp w l dt 2 lw 2 lc rgb exp_colour t sprintf('experiment F_6 = %.4f', F6_exp), \\\n"
         << "       '" << rec.name << "_match.dat' u 1:($5==1?$2:NaN) w p pt 6 ps 2.5 lw 2 lc rgb '#D55E00' t 'matched (interpolated)', \\\n"
         << "       '' u 3:($5==1?$4:NaN) w p pt 2 ps 2 lw 2 lc rgb '#D55E00' t 'nearest stored frame'\n"
         << "  set title 'F_6(t) per region (dashed: experiment)'\n"
         << "  plot '" << rec.name << ".dat' u 9:5 w l lw 2 lc rgb '#D55E00' t 'CW', '' u 9:6 w l lw 2 lc rgb '#0072B2' t 'BW', \\\n"
         << "       '' u 9:7 w l lw 2 lc rgb '#009E73' t 'core', F6_exp_cw w l dt 2 lc rgb '#D55E00' notitle, \\\n"
         << "       F6_exp_bw w l dt 2 lc rgb '#0072B2' notitle, F6_exp_core w l dt 2 lc rgb '#009E73' notitle\n"
         << "  unset multiplot\n";
    w.script(rec, 1400, 560, setup.str(), body.str());
    figures_.push_back(rec);
  }

  // ---- 7: distances against time -------------------------------------------------------------
  {
    FigureRecord rec{"fig7_distance_time", "Distances between every simulation frame and the experiment, with the noise floors", {}, "", "", ""};
    {
      auto f = w.open(rec, rec.name + ".dat");
      f << "# frame x F6 W1_S6 KS_S6 KS_p JS_Q6W4 energy_Q6W4 W1_S6_null_q95 KS_S6_null_q95 W1_S6_p KS_S6_perm_p (x: "
        << xlabel << "; null_q95: 95th percentile of the permuted distance at the frame's sizes)\n";
      for (std::size_t k = 0; k < r.per_frame.size(); ++k) {
        const DistanceSet& d = r.per_frame[k];
        f << k << ' ' << num(x[k]) << ' ' << num(r.F6[k]) << ' ' << num(d.w1_s6) << ' ' << num(d.ks_s6) << ' '
          << num(d.ks_p) << ' ' << num(d.js_q6w4) << ' ' << num(d.energy_q6w4) << ' ' << num(d.w1_s6_null_q95) << ' '
          << num(d.ks_s6_null_q95) << ' ' << num(d.w1_s6_p) << ' ' << num(d.ks_s6_perm_p) << "\n";
      }
    }
    std::ostringstream setup;
    setup << "t_match = " << num(x_match) << "\n"
          << "nf_w1 = " << num(r.nf_w1_s6.mean) << "\nnf_ks = " << num(r.nf_ks_s6.mean) << "\nnf_js = "
          << num(r.nf_js_q6w4.mean) << "\nnf_e = " << num(r.nf_energy_q6w4.mean) << "\n";
    std::ostringstream body;
    const std::string d = "'" + rec.name + ".dat'";
    body << "  set multiplot layout 2,2\n" << shading << "  set grid; set xlabel '" << xlabel << "'; set key top right\n"
         << "  set arrow 1 from t_match, graph 0 to t_match, graph 1 nohead dt 3 lc rgb '#D55E00'\n"
         << "  set title 'W_1(S_6)'; plot " << d << " u 2:4 w lp pt 7 ps 0.4 lc rgb sim_colour t 'sim vs exp', '' u 2:9 w l dt 2 lw 2 lc rgb exp_colour t 'noise floor (permutation 95 %)'\n"
         << "  set title 'KS statistic (S_6)'; plot " << d << " u 2:5 w lp pt 7 ps 0.4 lc rgb sim_colour t 'sim vs exp', '' u 2:10 w l dt 2 lw 2 lc rgb exp_colour t 'noise floor (permutation 95 %)'\n"
         << "  set title 'Jensen-Shannon (W_4, Q_6)'; plot " << d << " u 2:7 w lp pt 7 ps 0.4 lc rgb sim_colour t 'sim vs exp', nf_js w l dt 2 lc rgb exp_colour t 'noise floor (split halves)'\n"
         << "  set title 'energy distance (W_4, Q_6)'; plot " << d << " u 2:8 w lp pt 7 ps 0.4 lc rgb sim_colour t 'sim vs exp (subsampled)', nf_e w l dt 2 lc rgb exp_colour t 'noise floor (split halves)'\n"
         << "  unset multiplot\n  unset arrow 1\n";
    w.script(rec, 1300, 900, setup.str(), body.str());
    figures_.push_back(rec);
  }

  for (std::size_t mi = 0; mi < r.matched.size(); ++mi) {
    const MatchedState& m = r.matched[mi];
    const SideFrame& S = sim.frames()[m.frame];
    const std::string sfx = matched_suffix(mi, r.matched.size());
    char lab[160];
    std::snprintf(lab, sizeof lab, "simulation frame %zu (%s, F_6 = %.4f)", m.frame, r.time_text(m.time).c_str(), m.F6);
    const std::string sim_label = lab;
    std::snprintf(lab, sizeof lab, "experiment (F_6 = %.4f)", r.f6_exp.F6);
    const std::string exp_label = lab;

    // ---- 2: S6 histograms --------------------------------------------------------------------
    {
      FigureRecord rec{"fig2_s6_hist" + sfx, "S6 distributions, experiment vs matched simulation (same bins)", {}, "", "", ""};
      const Hist1D he = histogram_1d(E.s6, -12.0, 12.0, r.options.s6_bins);
      const Hist1D hs = histogram_1d(S.s6, -12.0, 12.0, r.options.s6_bins);
      double ymax = 0;
      {
        auto f = w.open(rec, rec.name + ".dat");
        f << "# S6_bin_centre exp_density sim_density exp_count sim_count (bins of width " << num(he.width()) << ")\n";
        for (std::size_t k = 0; k < he.density.size(); ++k) {
          f << num(he.centre(k)) << ' ' << num(he.density[k]) << ' ' << num(hs.density[k]) << ' ' << num(he.count[k])
            << ' ' << num(hs.count[k]) << "\n";
          ymax = std::max({ymax, he.density[k], hs.density[k]});
        }
      }
      std::ostringstream setup;
      setup << "ymax = " << num(1.1 * std::max(ymax, 1e-12)) << "\nbw = " << num(he.width()) << "\n";
      const std::string d = "'" + rec.name + ".dat'";
      std::ostringstream body;
      body << "  set multiplot layout 1,3\n  set xrange [-12:12]; set yrange [0:ymax]; set xlabel 'S_6'; set ylabel 'probability density'\n"
           << "  set style fill transparent solid 0.45 noborder; set boxwidth bw; set grid\n"
           << "  set title 'overlaid'; plot " << d << " u 1:2 w histeps lw 2 lc rgb exp_colour t '" << exp_label
           << "', '' u 1:3 w histeps lw 2 lc rgb sim_colour t 'simulation'\n"
           << "  set title '" << exp_label << "'; plot " << d << " u 1:2 w boxes lc rgb exp_colour notitle\n"
           << "  set title '" << sim_label << "'; plot " << d << " u 1:3 w boxes lc rgb sim_colour notitle\n"
           << "  unset multiplot\n";
      w.script(rec, 1600, 520, setup.str(), body.str());
      figures_.push_back(rec);
    }

    // ---- 3: (W4, Q6) densities -----------------------------------------------------------------
    {
      FigureRecord rec{"fig3_q6w4_density" + sfx, "(W-hat4, Q6) densities side by side, FCC/HCP reference lines dashed, class windows outlined", {}, "", "", ""};
      const Grid2D ge = q6w4_density(E.w4, E.q6, {}, r.options.grid);
      const Grid2D gs = q6w4_density(S.w4, S.q6, {}, r.options.grid);
      double vmax = 0;
      for (int side = 0; side < 2; ++side) {
        const Grid2D& g = side ? gs : ge;
        auto f = w.open(rec, rec.name + (side ? "_sim.dat" : "_exp.dat"));
        f << "# W4 Q6 density (smoothed, unit integral; fixed grid " << g.nx << "x" << g.ny << ")\n";
        for (int iy = 0; iy < g.ny; ++iy) {
          for (int ix = 0; ix < g.nx; ++ix) {
            const double v = g.v[static_cast<std::size_t>(iy) * g.nx + ix];
            vmax = std::max(vmax, v);
            f << num(g.x(ix)) << ' ' << num(g.y(iy)) << ' ' << num(v) << "\n";
          }
          f << "\n";
        }
      }
      std::ostringstream setup;
      setup << "cbmax = " << num(std::max(vmax, 1e-12)) << "\n";
      const gx::ana::StructureClassOptions sco;
      // Reference lines (dashed) and class windows (ellipses of gx::ana::classify_structure; the
      // paper's Fig. 6 windows as rectangles).
      std::ostringstream deco;
      int obj = 1;
      for (const auto& ref : gx::ana::kStructureReferences) {
        const char* name = gx::ana::structure_class_name(ref.cls);
        const bool line = ref.cls == gx::ana::kClassFCC || ref.cls == gx::ana::kClassHCP;
        if (line) {
          deco << "  set arrow from first " << num(ref.w4) << ", graph 0 to first " << num(ref.w4)
               << ", graph 1 nohead dt 2 lw 1.5 lc rgb 'white' front\n"
               << "  set arrow from graph 0, first " << num(ref.q6) << " to graph 1, first " << num(ref.q6)
               << " nohead dt 2 lw 1.5 lc rgb 'white' front\n";
        }
        deco << "  set object " << obj++ << " ellipse center " << num(ref.w4) << "," << num(ref.q6) << " size "
             << num(2 * sco.w4_scale * sco.window) << "," << num(2 * sco.q6_scale * sco.window)
             << " front fs empty border lc rgb '#FF7F0E' lw 1.5\n"
             << "  set label '" << name << "' at " << num(ref.w4) << "," << num(ref.q6 + 0.015)
             << " center front noenhanced tc rgb 'white' font ',9'\n";
      }
      deco << "  set object " << obj++ << " rect from 0.08,0.465 to 0.20,0.505 front fs empty border lc rgb '#F0E442' lw 1.5 dt 3\n"
           << "  set object " << obj++ << " rect from -0.02,0.465 to 0.02,0.505 front fs empty border lc rgb '#F0E442' lw 1.5 dt 3\n"
           << "  set label 'distorted HCP' at 0.14,0.455 center front tc rgb '#F0E442' font ',8'\n"
           << "  set label 'rupture' at 0,0.455 center front tc rgb '#F0E442' font ',8'\n";
      std::ostringstream body;
      body << "  set multiplot layout 1,2\n"
           << "  set xrange [" << num(r.options.grid.w4_lo) << ":" << num(r.options.grid.w4_hi) << "]; set yrange ["
           << num(r.options.grid.q6_lo) << ":" << num(r.options.grid.q6_hi) << "]; set cbrange [0:cbmax]\n"
           << "  set xlabel '{/:Italic \\305\\264}_4'; set ylabel 'Q_6'; set cblabel 'density'\n"
           << "  unset key\n" << deco.str()
           << "  set title '" << exp_label << outside_window(E, r.options.grid) << "'; plot '" << rec.name << "_exp.dat' u 1:2:3 w image\n"
           << "  set title '" << sim_label << outside_window(S, r.options.grid) << "'; plot '" << rec.name << "_sim.dat' u 1:2:3 w image\n"
           << "  unset multiplot\n  unset arrow; unset object; unset label\n";
      w.script(rec, 1500, 640, setup.str(), body.str());
      figures_.push_back(rec);
    }

    const bool spatial = !exp.packings().empty() && !exp.packings().front().position.empty() &&
                         sim.packings().size() > m.frame && !sim.packings()[m.frame].position.empty();

    // ---- 4: coarse-grained S6 slices -----------------------------------------------------------
    {
      FigureRecord rec{"fig4_cg_s6_slices" + sfx, "Coarse-grained S6 central slices (xz, yz, xy), experiment | simulation, same colour scale", {}, "", "", ""};
      CgSlices ce, cs;
      if (spatial) {
        std::vector<double> s6e(exp.packings().front().size(), nan), s6s(sim.packings()[m.frame].size(), nan);
        for (std::size_t k = 0; k < E.source_index.size(); ++k) s6e[E.source_index[k]] = E.s6[k];
        for (std::size_t k = 0; k < S.source_index.size(); ++k) s6s[S.source_index[k]] = S.s6[k];
        ce = coarse_grained_s6(exp.packings().front(), s6e);
        cs = coarse_grained_s6(sim.packings()[m.frame], s6s);
      }
      if (!ce.available || !cs.available) {
        rec.note = "not available: " + (!spatial ? std::string("no positions") : (!ce.available ? ce.note : cs.note));
        warnings_.push_back("figure 4 (coarse-grained S6 slices) " + rec.note);
      } else {
        const char* planes[3] = {"xz", "yz", "xy"};
        for (int side = 0; side < 2; ++side)
          for (int pl = 0; pl < 3; ++pl) {
            const CgSlices& c = side ? cs : ce;
            const Grid2D& g = pl == 0 ? c.xz : (pl == 1 ? c.yz : c.xy);
            auto f = w.open(rec, rec.name + "_" + (side ? "sim_" : "exp_") + planes[pl] + ".dat");
            f << "# " << planes[pl][0] << "/d " << planes[pl][1] << "/d local_mean_S6 (central plane; NaN: empty)\n";
            for (int iy = 0; iy < g.ny; ++iy) {
              for (int ix = 0; ix < g.nx; ++ix) f << num(g.x(ix)) << ' ' << num(g.y(iy)) << ' ' << num(g.v[iy * g.nx + ix]) << "\n";
              f << "\n";
            }
          }
        std::ostringstream body;
        body << "  set multiplot layout 3,2\n  set cbrange [-2:12]; set cblabel 'S_6 (coarse-grained)'; unset key; set size ratio -1\n";
        for (int pl = 0; pl < 3; ++pl) {
          // Both sides of a row on the same axes: the union of their grids' extents.
          const Grid2D& a = pl == 0 ? ce.xz : (pl == 1 ? ce.yz : ce.xy);
          const Grid2D& b = pl == 0 ? cs.xz : (pl == 1 ? cs.yz : cs.xy);
          body << "  set xrange [" << num(std::min(a.x_lo, b.x_lo)) << ":" << num(std::max(a.x_hi, b.x_hi)) << "]; set yrange ["
               << num(std::min(a.y_lo, b.y_lo)) << ":" << num(std::max(a.y_hi, b.y_hi)) << "]\n";
          for (int side = 0; side < 2; ++side)
            body << "  set xlabel '" << planes[pl][0] << "/d'; set ylabel '" << planes[pl][1] << "/d'; set title '"
                 << (side ? "simulation " : "experiment ") << planes[pl] << "'; plot '" << rec.name << "_"
                 << (side ? "sim_" : "exp_") << planes[pl] << ".dat' u 1:2:3 w image\n";
        }
        body << "  unset multiplot\n";
        w.script(rec, 1200, 1500, "", body.str());
      }
      figures_.push_back(rec);
    }

    // ---- 5: structure-class side views --------------------------------------------------------
    {
      FigureRecord rec{"fig5_classes" + sfx, "Structure classes, side views (central slab |y - y_c| <= d/2): HCP, FCC, surface hexagon, BCC, other", {}, "", "", ""};
      if (!spatial) {
        rec.note = "not available: no positions";
      } else {
        double zmax = 0, xmax = 0;
        for (int side = 0; side < 2; ++side) {
          const SideView v = side ? side_view(sim.packings()[m.frame], S) : side_view(exp.packings().front(), E);
          auto f = w.open(rec, rec.name + (side ? "_sim.dat" : "_exp.dat"));
          f << "# x/d z/d class_bin (0 HCP, 1 FCC, 2 surface hexagon, 3 BCC, 4 other, -1 cut/excluded)\n";
          for (const auto& p : v.pts) {
            f << num(p[0]) << ' ' << num(p[1]) << ' ' << static_cast<int>(p[2]) << "\n";
            zmax = std::max(zmax, p[1]);
            xmax = std::max(xmax, std::fabs(p[0]));
          }
        }
        std::ostringstream setup;
        setup << "col(c) = c == 0 ? class_colour_0 : c == 1 ? class_colour_1 : c == 2 ? class_colour_2 : c == 3 ? class_colour_3 : c == 4 ? class_colour_4 : '#BBBBBB'\n"
              << "rgb(c) = int('0x' . col(c)[2:7])\n";
        std::ostringstream body;
        body << "  set multiplot layout 1,2\n  set size ratio -1; set xlabel 'x/d'; set ylabel 'z/d'\n"
             << "  set xrange [" << num(-xmax - 1) << ":" << num(xmax + 1) << "]; set yrange [" << num(-0.5) << ":"
             << num(zmax + 1) << "]\n  set key outside bottom horizontal\n"
             << "  set style fill solid 0.9 noborder\n";
        for (int side = 0; side < 2; ++side) {
          body << "  set title '" << (side ? sim_label : exp_label) << "'; plot '" << rec.name << (side ? "_sim.dat" : "_exp.dat")
               << "' u 1:2:(0.5):(rgb($3)) w circles lc rgb variable notitle";
          for (int c = 0; c < kNumClassBins; ++c)
            body << ", NaN w p pt 7 ps 2 lc rgb class_colour_" << c << " t '" << gp_text(class_bin_name(c)) << "'";
          body << "\n";
        }
        body << "  unset multiplot\n";
        w.script(rec, 1400, 900, setup.str(), body.str());
      }
      figures_.push_back(rec);
    }

    // ---- 6: Voronoi packing fraction histograms and radial density profiles -------------------
    {
      FigureRecord rec{"fig6_phi_profiles" + sfx, "Voronoi packing fraction histograms; radial density profiles", {}, "", "", ""};
      const bool phi_ok = r.phi_exp.available && m.phi_sim.available && !r.phi_exp.voronoi.empty() && !m.phi_sim.voronoi.empty();
      const bool rad_ok = r.radial_exp.available && m.radial_sim.available;
      if (!phi_ok && !rad_ok) {
        rec.note = "not available: " + (r.phi_exp.note.empty() ? m.phi_sim.note : r.phi_exp.note) +
                   (r.radial_exp.note.empty() ? "" : "; " + r.radial_exp.note);
      } else {
        double phi_lo = 0.5, phi_hi = 0.8;
        if (phi_ok) {
          // One range for both sides: the union of their values, so that no cell is dropped.
          double lo = 1.0, hi = 0.0;
          for (const auto* v : {&r.phi_exp.voronoi, &m.phi_sim.voronoi})
            for (double x : *v) lo = std::min(lo, x), hi = std::max(hi, x);
          const double pad = 0.02 * std::max(hi - lo, 1e-3);
          phi_lo = lo - pad, phi_hi = hi + pad;
          const Hist1D he = histogram_1d(r.phi_exp.voronoi, phi_lo, phi_hi, 60);
          const Hist1D hs = histogram_1d(m.phi_sim.voronoi, phi_lo, phi_hi, 60);
          auto f = w.open(rec, rec.name + "_voronoi.dat");
          f << "# phi_bin_centre exp_density sim_density (range: the union of both sides' cells, none dropped)\n";
          for (std::size_t k = 0; k < he.density.size(); ++k)
            f << num(he.centre(k)) << ' ' << num(he.density[k]) << ' ' << num(hs.density[k]) << "\n";
        } else {
          rec.note = "Voronoi histograms not available: " + (r.phi_exp.note.empty() ? m.phi_sim.note : r.phi_exp.note);
        }
        if (rad_ok) {
          for (int side = 0; side < 2; ++side) {
            const RadialProfile& p = side ? m.radial_sim : r.radial_exp;
            auto f = w.open(rec, rec.name + (side ? "_radial_sim.dat" : "_radial_exp.dat"));
            f << "# " << p.coordinate << " solid_fraction\n";
            for (std::size_t k = 0; k < p.r.size(); ++k) f << num(p.r[k]) << ' ' << num(p.density[k]) << "\n";
          }
        } else {
          rec.note += (rec.note.empty() ? "" : "; ") + std::string("radial profiles not available: ") + r.radial_exp.note;
        }
        std::ostringstream setup;
        setup << "gphi_exp = " << num(r.phi_exp.global) << "\ngphi_sim = " << num(m.phi_sim.global) << "\n"
              << "n_exp = " << r.phi_exp.voronoi.size() << "\nn_sim = " << m.phi_sim.voronoi.size() << "\n";
        std::ostringstream body;
        body << "  set multiplot layout 1,2\n  set grid\n";
        if (phi_ok)
          body << "  set title sprintf('Voronoi packing fraction (global: exp %.4f, sim %.4f)', gphi_exp, gphi_sim)\n"
               << "  set xlabel '{/Symbol f}_{Voronoi}'; set ylabel 'probability density'; set xrange [" << num(phi_lo) << ":"
               << num(phi_hi) << "]\n"
               << "  plot '" << rec.name << "_voronoi.dat' u 1:2 w histeps lw 2 lc rgb exp_colour t sprintf('experiment (%d cells)', n_exp), "
               << "'' u 1:3 w histeps lw 2 lc rgb sim_colour t sprintf('simulation (%d cells)', n_sim)\n";
        else
          body << "  set multiplot next\n";
        if (rad_ok)
          body << "  set title 'density profile'; set xlabel '" << r.radial_exp.coordinate << "'; set ylabel 'solid fraction'; set autoscale x\n"
               << "  plot '" << rec.name << "_radial_exp.dat' u 1:2 w l lw 2 lc rgb exp_colour t 'experiment', '"
               << rec.name << "_radial_sim.dat' u 1:2 w l lw 2 lc rgb sim_colour t 'simulation'\n";
        body << "  unset multiplot\n";
        w.script(rec, 1400, 560, setup.str(), body.str());
      }
      if (!rec.note.empty()) warnings_.push_back("figure 6: " + rec.note);
      figures_.push_back(rec);
    }
  }
  for (const auto& rec : figures_)
    if (rec.note.rfind("gnuplot failed", 0) == 0) warnings_.push_back(rec.name + ": " + rec.note);
}

}  // namespace gx::cmp
