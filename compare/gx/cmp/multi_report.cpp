#include "gx/cmp/multi_report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "gx/cmp/ana_bridge.hpp"
#include "gx/cmp/figures.hpp"
#include "gx/cmp/report_text.hpp"
#include "gx/errors.hpp"
#include "gx/version.hpp"

namespace gx::cmp {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

json num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

// A file's name without folders and extension, reduced to [A-Za-z0-9._-] for folder names.
std::string stem(const std::string& path) {
  std::string s = fs::path(path).stem().string();
  for (char& c : s)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '.' && c != '_' && c != '-') c = '_';
  return s.empty() ? "input" : s;
}

std::string pair_folder(std::size_t i, const std::string& exp, const std::string& sim) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "%02zu_", i);
  return std::string("pairs/") + buf + stem(exp) + "__" + stem(sim);
}

// Okabe-Ito (2008) line colours for the simulated states (colour-blind safe), the experiment black.
const char* state_colour(std::size_t i) {
  static const char* c[] = {"#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#F0E442"};
  return c[i % 7];
}

std::string gp_quote(std::string s) {
  std::string o;
  for (char c : s) {
    if (c == '\'') o += "''";
    else o += c;
  }
  return o;
}

const MatchedState& state(const MultiCompare& mc, std::size_t pair) { return mc.pairs()[pair].result.matched.front(); }

std::string label_of(const MultiCompare& mc, const std::vector<const SideLoader*>& sims, std::size_t pair) {
  const PairResult& p = mc.pairs()[pair];
  const MatchedState& m = p.result.matched.front();
  const double periods = p.result.periods.empty() ? std::nan("") : p.result.periods[m.frame];
  return protocol_label(sims[p.sim]->info(), periods);
}

// The paper's Fig. 9/10 layout for one experiment (see multi_report.hpp).
FigureRecord fig9(GnuplotWriter& w, const MultiCompare& mc, const ExperimentRanking& rk,
                  const std::vector<const SideLoader*>& exps, const std::vector<const SideLoader*>& sims,
                  const CompareOptions& o) {
  const SideFrame& E = exps[rk.exp]->frames().front();
  const std::string name = "fig9_" + stem(exps[rk.exp]->info().path);
  FigureRecord rec{name, "S6 distributions and (W-hat4, Q6) densities of " + exps[rk.exp]->info().path +
                             " and of every matched simulated state (one colour scale)", {}, "", "", ""};
  std::vector<const SideFrame*> states{&E};
  std::vector<const Packing*> packings{exps[rk.exp]->packings().empty() ? nullptr : &exps[rk.exp]->packings().front()};
  std::vector<std::string> labels{"experiment (F_6 = " + f("%.3f", E.F6) + ")"};
  for (std::size_t i : rk.pairs) {
    const PairResult& p = mc.pairs()[i];
    const std::size_t k = state(mc, i).frame;
    states.push_back(&sims[p.sim]->frames()[k]);
    packings.push_back(sims[p.sim]->packings().size() > k ? &sims[p.sim]->packings()[k] : nullptr);
    labels.push_back(label_of(mc, sims, i));
  }
  // Packings coloured by structure class: the central slab of each state (a third row).
  bool views = true;
  for (const Packing* pk : packings) views = views && pk && !pk->position.empty();
  double xmax = 0, zmax = 0;
  if (views)
    for (std::size_t s = 0; s < states.size(); ++s) {
      auto out = w.open(rec, name + "_v" + std::to_string(s) + ".dat");
      out << "# x/d z/d class_bin (0 HCP, 1 FCC, 2 surface hexagon, 3 BCC, 4 other, -1 cut) of the central slab\n";
      for (const auto& p : side_view(*packings[s], *states[s]).pts) {
        out << gp_num(p[0]) << ' ' << gp_num(p[1]) << ' ' << static_cast<int>(p[2]) << "\n";
        xmax = std::max(xmax, std::fabs(p[0]));
        zmax = std::max(zmax, p[1]);
      }
    }
  // S6: one histogram table, the same bins for every state; the axis spans the union of the data.
  double s6_lo = 12.0, s6_hi = -12.0;
  for (const SideFrame* st : states)
    for (double v : st->s6) s6_lo = std::min(s6_lo, v), s6_hi = std::max(s6_hi, v);
  const double bw = 24.0 / o.s6_bins;
  s6_lo = std::max(-12.0, std::floor(s6_lo / bw) * bw - bw);
  s6_hi = std::min(12.0, std::ceil(s6_hi / bw) * bw + bw);
  {
    std::vector<Hist1D> h;
    for (const SideFrame* s : states) h.push_back(histogram_1d(s->s6, -12.0, 12.0, o.s6_bins));
    auto out = w.open(rec, name + "_s6.dat");
    out << "# S6_bin_centre density_experiment density_state1 ... (states in the order of the legend)\n";
    for (std::size_t k = 0; k < h.front().density.size(); ++k) {
      out << gp_num(h.front().centre(k));
      for (const Hist1D& x : h) out << ' ' << gp_num(x.density[k]);
      out << "\n";
    }
  }
  // (W-hat4, Q6): one file per state, one colour scale.
  double vmax = 0;
  for (std::size_t s = 0; s < states.size(); ++s) {
    const Grid2D g = q6w4_density(states[s]->w4, states[s]->q6, {}, o.grid);
    auto out = w.open(rec, name + "_d" + std::to_string(s) + ".dat");
    out << "# W4 Q6 density (" << labels[s] << ")\n";
    for (int iy = 0; iy < g.ny; ++iy) {
      for (int ix = 0; ix < g.nx; ++ix) {
        const double v = g.v[static_cast<std::size_t>(iy) * g.nx + ix];
        vmax = std::max(vmax, v);
        out << gp_num(g.x(ix)) << ' ' << gp_num(g.y(iy)) << ' ' << gp_num(v) << "\n";
      }
      out << "\n";
    }
  }
  const std::size_t n = states.size();
  std::ostringstream setup, body;
  setup << "cbmax = " << gp_num(std::max(vmax, 1e-12)) << "\n"
        << "col(c) = c == 0 ? class_colour_0 : c == 1 ? class_colour_1 : c == 2 ? class_colour_2 : c == 3 ? class_colour_3 : c == 4 ? class_colour_4 : '#BBBBBB'\n"
        << "rgb(c) = int('0x' . col(c)[2:7])\n";
  // Rows: S6 (top), (W-hat4, Q6) densities, packings by class (when positions are known).
  const double row = views ? 1.0 / 3.0 : 0.5, y_dens = views ? row : 0.0;
  body << "  set multiplot\n"
       << "  set origin 0," << gp_num(1 - row) << "; set size 1," << gp_num(row) << "; set grid; set key top left font ',9'\n"
       << "  set xlabel 'S_6'; set ylabel 'probability density'; set xrange [" << gp_num(s6_lo) << ":" << gp_num(s6_hi)
       << "]; set yrange [0:*]\n"
       << "  set title 'S_6 distributions: experiment and matched simulated states'\n"
       << "  plot '" << name << "_s6.dat' u 1:2 w steps lw 2.5 lc rgb '#000000' t '" << gp_quote(labels[0]) << "'";
  for (std::size_t s = 1; s < n; ++s)
    body << ", \\\n       '' u 1:" << s + 2 << " w steps lw 1.8 lc rgb '" << state_colour(s - 1) << "' t '"
         << gp_text(labels[s]) << "'";
  body << "\n  unset grid; unset key; set xrange [" << gp_num(o.grid.w4_lo) << ":" << gp_num(o.grid.w4_hi)
       << "]; set yrange [" << gp_num(o.grid.q6_lo) << ":" << gp_num(o.grid.q6_hi) << "]; set cbrange [0:cbmax]\n"
       << "  set xlabel 'W_4 (hat)'; set ylabel 'Q_6'; unset colorbox; set lmargin 8; set rmargin 9\n";
  for (std::size_t s = 0; s < n; ++s) {
    if (s + 1 == n) body << "  set colorbox; set cblabel 'density (one scale)'\n";
    body << "  set origin " << gp_num(static_cast<double>(s) / n) << "," << gp_num(y_dens) << "; set size " << gp_num(1.0 / n)
         << "," << gp_num(row) << "\n"
         << "  set title '" << (s == 0 ? gp_quote(labels[s]) : gp_text(labels[s])) << "' font ',9'\n"
         << "  plot '" << name << "_d" << s << ".dat' u 1:2:3 w image\n";
  }
  if (views) {
    body << "  unset colorbox; set size noratio; set xlabel 'x/d'; set ylabel 'z/d'; set style fill solid 0.9 noborder\n"
         << "  set xrange [" << gp_num(-xmax - 1) << ":" << gp_num(xmax + 1) << "]; set yrange [-0.5:" << gp_num(zmax + 1) << "]\n";
    for (std::size_t s = 0; s < n; ++s) {
      body << "  set origin " << gp_num(static_cast<double>(s) / n) << ",0; set size " << gp_num(1.0 / n) << "," << gp_num(row) << "\n"
           << "  set title 'structure classes, central slab' font ',9'\n";
      if (s + 1 == n) {
        body << "  set key outside right top vertical font ',8'\n  plot '" << name << "_v" << s
             << ".dat' u 1:2:(0.5):(rgb($3)) w circles lc rgb variable notitle";
        for (int c = 0; c < kNumClassBins; ++c)
          body << ", NaN w p pt 7 ps 1.5 lc rgb class_colour_" << c << " t '" << gp_text(class_bin_name(c)) << "'";
        body << "\n";
      } else {
        body << "  unset key; plot '" << name << "_v" << s << ".dat' u 1:2:(0.5):(rgb($3)) w circles lc rgb variable notitle\n";
      }
    }
  }
  body << "  unset multiplot\n";
  w.script(rec, static_cast<int>(std::max<std::size_t>(1200, 340 * n)), views ? 1350 : 950, setup.str(), body.str());
  return rec;
}

json ranking_json(const MultiCompare& mc, const ExperimentRanking& rk, const std::vector<const SideLoader*>& exps,
                  const std::vector<const SideLoader*>& sims, const std::vector<std::string>& folders) {
  json by = json::object();
  for (const auto& name : ranked_distances()) {
    json rows = json::array();
    for (std::size_t i : rk.order.at(name)) {
      const Interval& iv = distance_interval(state(mc, i), name);
      const PermutationTest& t = distance_test(state(mc, i), name);
      rows.push_back({{"sim", sims[mc.pairs()[i].sim]->info().path}, {"label", label_of(mc, sims, i)},
                      {"value", num(iv.estimate)}, {"ci_lo", num(iv.lo)}, {"ci_hi", num(iv.hi)},
                      {"p_value", num(t.p_value)}, {"null_q95", num(t.null_q95)}, {"folder", folders[i]}});
    }
    by[name] = rows;
  }
  json ind = json::array(), p = json::object();
  for (std::size_t k = 0; k < rk.pairs.size(); ++k) {
    const std::string sim = sims[mc.pairs()[rk.pairs[k]].sim]->info().path;
    p[sim] = num(rk.best.p_value.empty() ? std::nan("") : rk.best.p_value[k]);
    if (std::find(rk.best.indistinguishable.begin(), rk.best.indistinguishable.end(), k) != rk.best.indistinguishable.end())
      ind.push_back(sim);
  }
  json unmatched = json::array();
  for (const PairResult& pr : mc.pairs())
    if (pr.exp == rk.exp && !pr.matched) unmatched.push_back({{"sim", sims[pr.sim]->info().path}, {"reason", pr.no_match_reason}});
  json j = {{"exp", exps[rk.exp]->info().path}, {"F6_exp", num(exps[rk.exp]->frames().front().F6)}, {"by", by},
            {"unmatched", unmatched}};
  if (!rk.pairs.empty())
    j["best_fit"] = {{"distance", "w1_s6"}, {"sim", sims[mc.pairs()[rk.pairs[rk.best.best]].sim]->info().path},
                     {"indistinguishable", ind}, {"p_values", p}, {"replicates", rk.best.replicates},
                     {"method", "paired bootstrap over the experiment's particles"}};
  return j;
}

Table ranking_table(const MultiCompare& mc, const ExperimentRanking& rk, const std::vector<const SideLoader*>& sims) {
  Table t{{"rank", "simulation", "state", "W1(S6) [95 % CI], p", "KS(S6)", "JS(W4, Q6)", "energy(W4, Q6)",
           "indistinguishable from the best (p)"}, {}};
  const auto& order = rk.order.at("w1_s6");
  for (std::size_t r = 0; r < order.size(); ++r) {
    const std::size_t i = order[r];
    const MatchedState& m = state(mc, i);
    auto cell = [&](const std::string& name) {
      const Interval& iv = distance_interval(m, name);
      return f("%.4g", iv.estimate) + " [" + f("%.4g", iv.lo) + ", " + f("%.4g", iv.hi) + "], p " +
             f("%.3g", distance_test(m, name).p_value);
    };
    const std::size_t k = static_cast<std::size_t>(std::find(rk.pairs.begin(), rk.pairs.end(), i) - rk.pairs.begin());
    const bool in = std::find(rk.best.indistinguishable.begin(), rk.best.indistinguishable.end(), k) != rk.best.indistinguishable.end();
    t.rows.push_back({std::to_string(r + 1), sims[mc.pairs()[i].sim]->info().path, label_of(mc, sims, i), cell("w1_s6"),
                      cell("ks_s6"), cell("js_q6w4"), cell("energy_q6w4"),
                      std::string(in ? "yes" : "no") + " (" + f("%.3g", rk.best.p_value.empty() ? std::nan("") : rk.best.p_value[k]) + ")"});
  }
  return t;
}

std::string headline(const MultiCompare& mc, std::size_t n_exp, std::size_t n_sim) {
  std::size_t matched = 0;
  for (const auto& p : mc.pairs()) matched += p.matched;
  return std::to_string(n_exp) + " experiment(s) x " + std::to_string(n_sim) + " simulation(s): " +
         std::to_string(matched) + " of " + std::to_string(mc.pairs().size()) + " pairs matched at equal F6" +
         (matched == mc.pairs().size() ? "." : "; the others are listed with their reason.");
}

// One pair's own folder (single-pair report and figures) and its object for report.json.
json write_pair(const PairResult& p, std::size_t i, const std::vector<const SideLoader*>& exps,
                const std::vector<const SideLoader*>& sims, const FigureOptions& fo, const ReportContext& ctx,
                const std::string& dir, std::string& folder) {
  const std::string& ep = exps[p.exp]->info().path;
  const std::string& sp = sims[p.sim]->info().path;
  if (!p.compared) return {{"exp", ep}, {"sim", sp}, {"compared", false}, {"no_match_reason", p.no_match_reason}};
  folder = pair_folder(i, ep, sp);
  const std::string sub = dir + "/" + folder;
  fs::create_directories(sub);
  FigureWriter fw(fo);
  fw.write(p.result, *exps[p.exp], *sims[p.sim], sub);
  ReportContext c = ctx;
  c.warnings = p.result.warnings;
  for (const auto& x : fw.warnings()) c.warnings.push_back(x);
  write_reports(p.result, fw.figures(), c, sub);
  json jp = report_json(p.result, fw.figures(), c);
  jp["exp"] = ep;
  jp["sim"] = sp;
  jp["compared"] = true;
  jp["folder"] = folder;
  return jp;
}

}  // namespace

void write_multi_outputs(const MultiCompare& mc, const std::vector<const SideLoader*>& exps,
                         const std::vector<const SideLoader*>& sims, const FigureOptions& fo, ReportContext ctx,
                         const std::string& dir) {
  // 1. Every compared pair: the single-pair outputs in its own folder. Pairs are independent, so
  // their figures render in parallel (gnuplot processes, one per thread).
  const std::size_t np = mc.pairs().size();
  std::vector<std::string> folders(np);
  std::vector<json> pair_json(np);
  std::vector<std::string> errors(np);
#pragma omp parallel for schedule(dynamic)
  for (long li = 0; li < static_cast<long>(np); ++li) {
    const std::size_t i = static_cast<std::size_t>(li);
    try {
      pair_json[i] = write_pair(mc.pairs()[i], i, exps, sims, fo, ctx, dir, folders[i]);
    } catch (const std::exception& e) {
      errors[i] = e.what();
    }
  }
  for (const auto& e : errors)
    if (!e.empty()) throw Error(e);
  json pairs = json::array();
  for (auto& j : pair_json) pairs.push_back(std::move(j));
  // 2. Per experiment: the ranking and the Fig. 9/10 panels.
  Terminals term;
  if (fo.render) term = probe_terminals(fo.gnuplot);
  GnuplotWriter w(dir, term, fo, colours_for(fo.palette));
  const CompareOptions o = mc.pairs().front().result.options;
  json rankings = json::array();
  std::vector<FigureRecord> figs;
  for (const ExperimentRanking& rk : mc.rankings()) {
    rankings.push_back(ranking_json(mc, rk, exps, sims, folders));
    if (!rk.pairs.empty()) figs.push_back(fig9(w, mc, rk, exps, sims, o));
    if (!figs.empty() && !figs.back().note.empty()) ctx.warnings.push_back(figs.back().name + ": " + figs.back().note);
  }
  // 3. The reports.
  json j;
  j["schema_version"] = kReportSchemaVersion;
  j["granxtal_version"] = gx::version();
  j["command_line"] = ctx.command_line;
  j["created"] = ctx.created;
  j["headline"] = headline(mc, exps.size(), sims.size());
  j["warnings"] = ctx.warnings;
  j["pairs"] = pairs;
  j["ranking"] = rankings;
  json jf = json::array();
  for (const auto& fr : figs) jf.push_back({{"name", fr.name}, {"title", fr.title}, {"png", fr.png}, {"pdf", fr.pdf}, {"files", fr.files}, {"note", fr.note}});
  j["figures"] = jf;
  write_text(dir + "/report.json", j.dump(2) + "\n");

  std::ostringstream md, html;
  md << "# granxtal compare: " << exps.size() << " experiment(s) against " << sims.size() << " simulation(s)\n\n**"
     << headline(mc, exps.size(), sims.size()) << "**\n\nGenerated " << ctx.created << " by granxtal " << gx::version()
     << ".\n\n`" << ctx.command_line << "`\n\n";
  html << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>granxtal compare</title>\n<style>"
          "body{font-family:sans-serif;max-width:1300px;margin:2em auto;padding:0 1em;color:#222}"
          "table{border-collapse:collapse;margin:0.5em 0}td,th{border:1px solid #bbb;padding:3px 8px;text-align:left}"
          "th{background:#eee}img{max-width:100%;border:1px solid #ddd}.warn{color:#a40}</style></head><body>\n"
       << "<h1>granxtal compare: " << exps.size() << " experiment(s) against " << sims.size() << " simulation(s)</h1>\n"
       << "<p><strong>" << html_escape(headline(mc, exps.size(), sims.size())) << "</strong></p>\n<p><code>"
       << html_escape(ctx.command_line) << "</code></p>\n";
  if (!ctx.warnings.empty()) {
    md << "## Warnings\n\n";
    html << "<h2>Warnings</h2><ul>";
    for (const auto& x : ctx.warnings) md << "- " << x << "\n", html << "<li class=\"warn\">" << html_escape(x) << "</li>";
    md << "\n";
    html << "</ul>\n";
  }
  std::size_t fi = 0;
  for (const ExperimentRanking& rk : mc.rankings()) {
    const std::string& ep = exps[rk.exp]->info().path;
    md << "## " << ep << " (F6_exp = " << f("%.4f", exps[rk.exp]->frames().front().F6) << ")\n\n";
    html << "<h2>" << html_escape(ep) << "</h2>\n";
    if (!rk.pairs.empty()) {
      const Table t = ranking_table(mc, rk, sims);
      md << "Simulations ranked by W1(S6) at their matched state (bias-corrected estimate, 95 % interval, permutation "
            "p); the last column: paired bootstrap against the best (docs/compare.md).\n\n"
         << md_table(t) << "\n";
      html << html_table(t);
      const FigureRecord& fr = figs[fi++];
      if (!fr.png.empty()) {
        md << "![" << fr.title << "](" << fr.png << ")\n\n";
        const std::string bytes = read_file(dir + "/" + fr.png);
        if (!bytes.empty()) html << "<img alt=\"" << html_escape(fr.name) << "\" src=\"data:image/png;base64," << base64_encode(bytes) << "\">\n";
      }
    }
    for (const PairResult& p : mc.pairs())
      if (p.exp == rk.exp && !p.matched) {
        md << "- no match with " << sims[p.sim]->info().path << ": " << p.no_match_reason << "\n";
        html << "<p class=\"warn\">no match with " << html_escape(sims[p.sim]->info().path) << ": " << html_escape(p.no_match_reason) << "</p>\n";
      }
    md << "\nPair reports: ";
    for (std::size_t i = 0; i < mc.pairs().size(); ++i)
      if (mc.pairs()[i].exp == rk.exp && !folders[i].empty()) md << "[" << folders[i] << "](" << folders[i] << "/report.md) ";
    md << "\n\n";
  }
  html << "</body></html>\n";
  write_text(dir + "/report.md", md.str());
  write_text(dir + "/report.html", html.str());
}

std::string multi_summary_text(const MultiCompare& mc, const std::vector<const SideLoader*>& exps,
                               const std::vector<const SideLoader*>& sims) {
  std::ostringstream o;
  o << headline(mc, exps.size(), sims.size()) << "\n";
  for (const ExperimentRanking& rk : mc.rankings()) {
    o << "experiment  " << exps[rk.exp]->info().path << ": F6_exp = " << f("%.4f", exps[rk.exp]->frames().front().F6) << "\n";
    const auto& order = rk.order.at("w1_s6");
    for (std::size_t r = 0; r < order.size(); ++r) {
      const std::size_t i = order[r];
      const Interval& iv = state(mc, i).w1_s6;
      const std::size_t k = static_cast<std::size_t>(std::find(rk.pairs.begin(), rk.pairs.end(), i) - rk.pairs.begin());
      const bool in = std::find(rk.best.indistinguishable.begin(), rk.best.indistinguishable.end(), k) != rk.best.indistinguishable.end();
      char buf[512];
      std::snprintf(buf, sizeof buf, "  %zu. %-40s W1(S6) %.4g [%.4g, %.4g]  %s  %s\n", r + 1,
                    sims[mc.pairs()[i].sim]->info().path.c_str(), iv.estimate, iv.lo, iv.hi,
                    label_of(mc, sims, i).c_str(), in ? "(indistinguishable from the best)" : "");
      o << buf;
    }
    for (const PairResult& p : mc.pairs())
      if (p.exp == rk.exp && !p.matched) o << "  no match: " << sims[p.sim]->info().path << "\n";
  }
  return o.str();
}

}  // namespace gx::cmp
