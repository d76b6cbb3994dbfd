#include "gx/cmp/report.hpp"
#include "gx/cmp/report_text.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "gx/errors.hpp"
#include "gx/version.hpp"

namespace gx::cmp {
namespace {

using nlohmann::json;

json num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

// A distance: value = the bias-corrected estimate, [ci_lo, ci_hi] its normal bootstrap interval
// (docs/compare.md), p_value and null_q95 from the permutation test at the actual sizes.
json interval_json(const Interval& iv, const PermutationTest* t = nullptr) {
  json j = {{"value", num(iv.estimate)}, {"plug_in", num(iv.value)}, {"ci_lo", num(iv.lo)}, {"ci_hi", num(iv.hi)},
            {"percentile_ci", {num(iv.pct_lo), num(iv.pct_hi)}}, {"se", num(iv.se)}, {"replicates", iv.replicates}};
  if (t) {
    j["p_value"] = num(t->p_value);
    j["null_q95"] = num(t->null_q95);
    j["permutations"] = t->permutations;
  }
  return j;
}
json assessed_json(const Assessed& a);
json class_diff_json(const MatchedState& m) {
  json j = json::object();
  for (int b = 0; b < kNumClassBins; ++b) j[class_bin_name(b)] = assessed_json(m.class_diff[b]);
  return j;
}
json assessed_json(const Assessed& a) { return a.available ? interval_json(a.interval, &a.test) : json(nullptr); }

json noise_json(const NoiseFloor& nf) {
  return {{"mean", num(nf.mean)}, {"sd", num(nf.sd)}, {"splits", nf.splits}, {"half_size", nf.half_size}};
}

json provenance_json(const Provenance& p) {
  return {{"tool", p.tool}, {"version", p.version}, {"command_line", p.command_line},
          {"input_path", p.input_path}, {"input_sha256", p.input_sha256}, {"created", p.created}};
}

json side_json(const SideInfo& s) {
  return {{"path", s.path}, {"format", s.format}, {"sha256", s.sha256}, {"frames", s.n_frames},
          {"particles", s.n_particles}, {"included_first_frame", s.n_included_first},
          {"mean_diameter", num(s.mean_diameter)}, {"length_unit", s.length_unit}, {"container", s.container},
          {"metrics", s.metrics_reused ? "stored (reused from the file)" : "computed (gx::ana::OrderAnalysis)"},
          {"provenance", provenance_json(s.provenance)}, {"parameters", s.parameters}};
}

json classes_json(const ClassFractions& c) {
  json j = json::object();
  for (int b = 0; b < kNumClassBins; ++b) j[class_bin_name(b)] = num(c[b]);
  return j;
}

json crossing_json(const Crossing& c) {
  return {{"time", num(c.time)}, {"periods", num(c.periods)}, {"frame_before", c.frame_before},
          {"frame_after", c.frame_after}, {"fraction", num(c.fraction)}, {"nearest_frame", c.nearest_frame},
          {"nearest_F6", num(c.nearest_f6)}, {"F6_offset", num(c.f6_offset)}, {"rising", c.rising}};
}

json match_json(const MatchResult& m, Pick pick) {
  json cr = json::array();
  for (const auto& c : m.crossings) cr.push_back(crossing_json(c));
  return {{"target", num(m.target)}, {"pick", pick_name(pick)}, {"outside", m.outside},
          {"F6_min", num(m.f6_min)}, {"F6_max", num(m.f6_max)}, {"closest_frame", m.closest_frame},
          {"closest_F6", num(m.closest_f6)}, {"crossings", cr}, {"picked", m.picked}};
}

double mean_of(const std::vector<double>& v) {
  if (v.empty()) return std::nan("");
  double s = 0;
  for (double x : v) s += x;
  return s / v.size();
}

// The bias-corrected estimate with its basic bootstrap interval (bootstrap.hpp).
std::string ci(const Interval& iv, const char* fmt) {
  if (!std::isfinite(iv.lo)) return f(fmt, iv.estimate);
  return f(fmt, iv.estimate) + " [" + f(fmt, iv.lo) + ", " + f(fmt, iv.hi) + "]";
}

std::string p_text(const PermutationTest& t) {
  if (!std::isfinite(t.p_value)) return "n/a";
  return (t.p_value <= 1.0 / (t.permutations + 1) + 1e-12 ? "< " + f("%.2g", 1.5 / (t.permutations + 1)) : f("%.3g", t.p_value));
}

Table distance_table(const CompareResult& r, const MatchedState& m) {
  (void)r;
  Table t{{"distance", "estimate [95 % CI]", "plug-in", "p (permutation)", "noise floor (null 95 %)", "note"}, {}};
  auto row = [&](const char* name, const Interval& iv, const PermutationTest& pt, const std::string& note) {
    t.rows.push_back({name, ci(iv, "%.4g"), f("%.4g", iv.value), p_text(pt), f("%.4g", pt.null_q95), note});
  };
  row("W1(S6)", m.w1_s6, m.p_w1_s6, "1-Wasserstein, units of S6");
  row("KS(S6)", m.ks_s6, m.p_ks_s6, "asymptotic KS p = " + f("%.3g", m.d.ks_p));
  row("JS(W4, Q6)", m.js_q6w4, m.p_js_q6w4, "base 2, smoothed densities, fixed grid");
  row("energy(W4, Q6)", m.energy_q6w4, m.p_energy_q6w4, "V-statistic (500-point subsamples in the resamples)");
  if (m.w1_phi.available) row("W1(phi_Voronoi)", m.w1_phi.interval, m.w1_phi.test, "Voronoi packing fraction");
  if (m.ks_phi.available) row("KS(phi_Voronoi)", m.ks_phi.interval, m.ks_phi.test, "Voronoi packing fraction");
  return t;
}

Table class_table(const CompareResult& r, const MatchedState& m) {
  Table t{{"class", "experiment", "simulation", "sim − exp [95 % CI]", "p (permutation)"}, {}};
  for (int b = 0; b < kNumClassBins; ++b) {
    const Assessed& a = m.class_diff[b];
    std::string d = f("%+.4f", m.classes_sim[b] - r.classes_exp[b]);
    if (a.available && std::isfinite(a.interval.lo)) d += " [" + f("%+.4f", a.interval.lo) + ", " + f("%+.4f", a.interval.hi) + "]";
    t.rows.push_back({class_bin_name(b), f("%.4f", r.classes_exp[b]), f("%.4f", m.classes_sim[b]), d,
                      a.available ? p_text(a.test) : "n/a"});
  }
  return t;
}

Table region_table(const CompareResult& r, const MatchedState& m) {
  Table t{{"F6", "experiment", "simulation", "sim − exp"}, {}};
  const double e[4] = {r.f6_exp.F6, r.f6_exp.cw, r.f6_exp.bw, r.f6_exp.core};
  const double s[4] = {m.f6_sim.F6, m.f6_sim.cw, m.f6_sim.bw, m.f6_sim.core};
  const char* names[4] = {"all", "CW", "BW", "core"};
  for (int i = 0; i < 4; ++i) t.rows.push_back({names[i], f("%.4f", e[i]), f("%.4f", s[i]), f("%+.4f", s[i] - e[i])});
  t.rows.push_back({"global packing fraction", f("%.4f", r.phi_exp.available ? r.phi_exp.global : std::nan("")),
                    f("%.4f", m.phi_sim.available ? m.phi_sim.global : std::nan("")),
                    f("%+.4f", (r.phi_exp.available && m.phi_sim.available) ? m.phi_sim.global - r.phi_exp.global : std::nan(""))});
  t.rows.push_back({"mean Voronoi packing fraction", f("%.4f", mean_of(r.phi_exp.voronoi)), f("%.4f", mean_of(m.phi_sim.voronoi)),
                    f("%+.4f", mean_of(m.phi_sim.voronoi) - mean_of(r.phi_exp.voronoi))});
  return t;
}

std::string match_sentence(const CompareResult& r, const MatchedState& m) {
  std::ostringstream o;
  char buf[512];
  if (m.outside) {
    std::snprintf(buf, sizeof buf, "**No matched state:** %s. The closest frame, %zu (%s, F6 = %.4f), is compared instead.",
                  r.no_match_reason.c_str(), m.frame, r.time_text(m.time).c_str(), m.F6);
  } else {
    std::snprintf(buf, sizeof buf,
                  "F6_sim(t) = F6_exp = %.4f at %s%s (between frames %zu and %zu, fraction %.3f, %s). Nearest "
                  "stored frame: %zu (%s, F6 = %.4f, %+.4f from F6_exp).",
                  r.f6_exp.F6, r.time_text(m.crossing.time).c_str(),
                  std::isfinite(m.crossing.periods) ? (" = " + f("%.1f", m.crossing.periods) + " vibration periods").c_str() : "",
                  m.crossing.frame_before, m.crossing.frame_after, m.crossing.fraction,
                  m.crossing.rising ? "rising" : "falling", m.frame, r.time_text(m.time).c_str(), m.F6, m.crossing.f6_offset);
  }
  o << buf;
  return o.str();
}

// The best fit by W1(S6) and the frames indistinguishable from it, beside the equal-F6 frame.
std::string best_fit_sentence(const CompareResult& r) {
  const BestFitResult& b = r.best_fit;
  if (b.w1.empty()) return "";
  auto where = [&](std::size_t k) {
    return "frame " + std::to_string(k) + (r.periods.empty() || !std::isfinite(r.periods[k]) ? "" : f(" (%.1f periods)", r.periods[k]));
  };
  std::string s = "Best fit by W1(S6) in the matching window: " + where(b.best) + f(", W1 = %.4g. ", b.w1[b.best]);
  if (b.replicates == 0) return s + "(No bootstrap: the set of indistinguishable frames is not computed.)";
  s += "Indistinguishable from it (paired bootstrap over the experiment's particles, B = " + std::to_string(b.replicates) +
       f(", p >= %.2g): ", r.options.best_fit.alpha);
  for (std::size_t i = 0; i < b.indistinguishable.size(); ++i) s += (i ? ", " : "") + std::to_string(b.indistinguishable[i]);
  s += " (" + std::to_string(b.indistinguishable.size()) + " frame(s)). ";
  if (!r.matched.empty()) {
    const std::size_t k = r.matched.front().frame;
    s += r.equal_f6_agrees ? "The equal-F6 frame " + std::to_string(k) + " is among them: F6 matching and the best fit agree."
                           : "The equal-F6 frame " + std::to_string(k) + f(" is NOT among them (p = %.3g): F6 matching and the best fit disagree.",
                                                                        b.p_value[k]);
  }
  return s;
}

// The report's first line: where the match is, or why there is none.
std::string headline(const CompareResult& r) {
  const StageTimeline& w = r.stages;
  if (!r.no_match_reason.empty()) return "NO MATCH: " + r.no_match_reason + ".";
  if (r.matched.empty()) return "";
  const MatchedState& m = r.matched.front();
  const int st = w.stage.empty() ? -1 : std::max(w.stage[m.crossing.frame_before], w.stage[m.crossing.frame_after]);
  std::string s = f("Matched at F6_exp = %.4f", r.f6_exp.F6);
  if (std::isfinite(m.crossing.periods)) s += f(" after %.1f vibration periods", m.crossing.periods);
  else s += " at " + r.time_text(m.crossing.time);
  s += std::string(" (") + (st < 0 ? "stage unknown" : std::string(stage_name(st == 0 ? 1 : st)) + " stage") +
       ", nearest stored frame " + std::to_string(m.frame) + ")";
  if (r.matched.size() > 1) s += "; " + std::to_string(r.matched.size()) + " matched states in all";
  return s + ". Matching window: " + stage_choice_name(w.choice) + " frames" +
         (w.empty ? std::string() : " " + std::to_string(w.first) + "-" + std::to_string(w.last)) + ".";
}

}  // namespace

std::string base64_encode(const std::string& in) {
  static const char* tbl = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const unsigned v = (static_cast<unsigned char>(in[i]) << 16) | (static_cast<unsigned char>(in[i + 1]) << 8) |
                       static_cast<unsigned char>(in[i + 2]);
    out += tbl[(v >> 18) & 63];
    out += tbl[(v >> 12) & 63];
    out += tbl[(v >> 6) & 63];
    out += tbl[v & 63];
  }
  if (i + 1 == in.size()) {
    const unsigned v = static_cast<unsigned char>(in[i]) << 16;
    out += tbl[(v >> 18) & 63];
    out += tbl[(v >> 12) & 63];
    out += "==";
  } else if (i + 2 == in.size()) {
    const unsigned v = (static_cast<unsigned char>(in[i]) << 16) | (static_cast<unsigned char>(in[i + 1]) << 8);
    out += tbl[(v >> 18) & 63];
    out += tbl[(v >> 12) & 63];
    out += tbl[(v >> 6) & 63];
    out += '=';
  }
  return out;
}

nlohmann::json report_json(const CompareResult& r, const std::vector<FigureRecord>& figures, const ReportContext& ctx) {
  json j;
  j["schema_version"] = kReportSchemaVersion;
  j["tool"] = "compare";
  j["granxtal_version"] = gx::version();
  j["command_line"] = ctx.command_line;
  j["created"] = ctx.created;
  j["inputs"] = {{"experiment", side_json(r.exp_info)}, {"simulation", side_json(r.sim_info)}};
  const CompareOptions& o = r.options;
  j["options"] = {{"pick", pick_name(o.match.pick)}, {"match_region", match_region_name(o.match_region)},
                  {"allow_outside", o.allow_outside}, {"units_d", o.units_d},
                  {"bootstrap_replicates", o.bootstrap.replicates}, {"bootstrap_level", o.bootstrap.level},
                  {"seed", o.bootstrap.seed}, {"noise_splits", o.noise_splits},
                  {"energy_max_pairs", o.energy.max_pairs}, {"energy_per_frame_max_pairs", o.energy_per_frame.max_pairs},
                  {"energy_bootstrap_max_pairs", o.energy_bootstrap.max_pairs},
                  {"density_grid", {{"w4", {o.grid.w4_lo, o.grid.w4_hi, o.grid.nx}}, {"q6", {o.grid.q6_lo, o.grid.q6_hi, o.grid.ny}},
                                    {"bandwidth", {o.grid.h_w4, o.grid.h_q6}}}},
                  {"s6_bins", o.s6_bins}, {"palette", palette_name(ctx.palette)}};
  j["units"] = {{"experiment_diameter", num(r.d_exp)}, {"simulation_diameter", num(r.d_sim)},
                {"lengths_in_figures", "units of each side's mean diameter d"}};
  j["warnings"] = ctx.warnings;
  j["experiment"] = {{"F6", num(r.f6_exp.F6)}, {"F6_cw", num(r.f6_exp.cw)}, {"F6_bw", num(r.f6_exp.bw)},
                     {"F6_core", num(r.f6_exp.core)}, {"n_included", r.n_exp}, {"classes", classes_json(r.classes_exp)},
                     {"packing_fraction_global", r.phi_exp.available ? num(r.phi_exp.global) : json(nullptr)},
                     {"voronoi", {{"n", r.phi_exp.voronoi.size()}, {"mean", num(mean_of(r.phi_exp.voronoi))},
                                  {"cells_dropped", r.phi_exp.n_cells_dropped}, {"note", r.phi_exp.note}}},
                     {"radial_profile", {{"coordinate", r.radial_exp.coordinate}, {"x", r.radial_exp.r},
                                         {"solid_fraction", r.radial_exp.density}, {"note", r.radial_exp.note}}}};
  j["frequency_hz"] = r.frequency > 0 ? json(r.frequency) : json(nullptr);
  j["time_axis"] = r.time_axis;
  j["headline"] = headline(r);
  {
    const StageTimeline& w = r.stages;
    j["stage"] = {{"choice", stage_choice_name(w.choice)}, {"source", w.source},
                  {"window", w.empty ? json(nullptr) : json::array({w.first, w.last})},
                  {"vibration_start", num(w.vibration_start)},
                  {"crossings_all_frames", r.match_all_frames.crossings.size()},
                  {"crossings_outside_stage", r.crossings_outside_stage},
                  {"no_match_reason", r.no_match_reason.empty() ? json(nullptr) : json(r.no_match_reason)}};
  }
  j["match"] = match_json(r.match, o.match.pick);
  if (r.region_match.region != MatchRegion::none)
    j["region_match"] = {{"region", match_region_name(r.region_match.region)}, {"target", num(r.region_match.target)},
                         {"match", match_json(r.region_match.match, o.match.pick)}};
  else
    j["region_match"] = nullptr;
  json ms = json::array();
  for (const auto& m : r.matched) {
    json cd = json::object();
    for (int b = 0; b < kNumClassBins; ++b) cd[class_bin_name(b)] = num(m.classes_sim[b] - r.classes_exp[b]);
    ms.push_back({{"frame", m.frame}, {"time", num(m.time)}, {"F6", num(m.F6)}, {"outside", m.outside},
                  {"stage", stage_name(r.stages.stage.empty() ? -1 : r.stages.stage[m.frame])},
                  {"periods", num(r.periods.empty() ? std::nan("") : r.periods[m.frame])},
                  {"crossing", crossing_json(m.crossing)},
                  {"distances", {{"w1_s6", interval_json(m.w1_s6, &m.p_w1_s6)},
                                 {"ks_s6", interval_json(m.ks_s6, &m.p_ks_s6)},
                                 {"ks_s6_p_value", num(m.d.ks_p)},
                                 {"js_q6w4", interval_json(m.js_q6w4, &m.p_js_q6w4)},
                                 {"energy_q6w4", interval_json(m.energy_q6w4, &m.p_energy_q6w4)},
                                 {"w1_phi_voronoi", num(m.w1_phi_voronoi)},
                                 {"ks_phi_voronoi", num(m.ks_phi_voronoi)},
                                 {"w1_phi_voronoi_assessed", assessed_json(m.w1_phi)},
                                 {"ks_phi_voronoi_assessed", assessed_json(m.ks_phi)},
                                 {"class_differences", class_diff_json(m)}}},
                  {"classes", classes_json(m.classes_sim)}, {"class_differences", cd},
                  {"F6_regions", {{"F6", num(m.f6_sim.F6)}, {"F6_cw", num(m.f6_sim.cw)}, {"F6_bw", num(m.f6_sim.bw)},
                                  {"F6_core", num(m.f6_sim.core)}}},
                  {"packing_fraction_global", m.phi_sim.available ? num(m.phi_sim.global) : json(nullptr)},
                  {"voronoi", {{"n", m.phi_sim.voronoi.size()}, {"mean", num(mean_of(m.phi_sim.voronoi))},
                               {"cells_dropped", m.phi_sim.n_cells_dropped}, {"note", m.phi_sim.note}}},
                  {"radial_profile", {{"coordinate", m.radial_sim.coordinate}, {"x", m.radial_sim.r},
                                      {"solid_fraction", m.radial_sim.density}, {"note", m.radial_sim.note}}}});
  }
  j["matched"] = ms;
  {
    const BestFitResult& b = r.best_fit;
    json ind = json::array();
    for (auto k : b.indistinguishable) ind.push_back(k);
    j["best_fit"] = {{"distance", "w1_s6"}, {"frame", b.best}, {"periods", num(r.periods.empty() ? std::nan("") : r.periods[b.best])},
                     {"w1_s6", num(b.w1[b.best])}, {"indistinguishable", ind}, {"alpha", r.options.best_fit.alpha},
                     {"replicates", b.replicates}, {"method", "paired bootstrap over the experiment's particles"},
                     {"equal_f6_frame_indistinguishable", r.matched.empty() ? json(nullptr) : json(r.equal_f6_agrees)}};
  }
  j["noise_floor"] = {{"w1_s6", noise_json(r.nf_w1_s6)}, {"ks_s6", noise_json(r.nf_ks_s6)},
                      {"js_q6w4", noise_json(r.nf_js_q6w4)}, {"energy_q6w4", noise_json(r.nf_energy_q6w4)}};
  json pf;
  auto col = [&](auto get) {
    json a = json::array();
    for (const auto& d : r.per_frame) a.push_back(num(get(d)));
    return a;
  };
  auto vec = [&](const std::vector<double>& v) {
    json a = json::array();
    for (double x : v) a.push_back(num(x));
    return a;
  };
  pf["time"] = vec(r.time);
  pf["F6"] = vec(r.F6);
  pf["periods"] = vec(r.periods);
  {
    json st = json::array();
    for (int v : r.stages.stage) st.push_back(stage_name(v));
    pf["stage"] = st;
  }
  pf["F6_cw"] = vec(r.F6_cw);
  pf["F6_bw"] = vec(r.F6_bw);
  pf["F6_core"] = vec(r.F6_core);
  pf["w1_s6"] = col([](const DistanceSet& d) { return d.w1_s6; });
  pf["ks_s6"] = col([](const DistanceSet& d) { return d.ks_s6; });
  pf["ks_s6_p_value"] = col([](const DistanceSet& d) { return d.ks_p; });
  pf["js_q6w4"] = col([](const DistanceSet& d) { return d.js_q6w4; });
  pf["energy_q6w4"] = col([](const DistanceSet& d) { return d.energy_q6w4; });
  pf["w1_s6_p_value"] = col([](const DistanceSet& d) { return d.w1_s6_p; });
  pf["w1_s6_null_q95"] = col([](const DistanceSet& d) { return d.w1_s6_null_q95; });
  pf["ks_s6_p_value_permutation"] = col([](const DistanceSet& d) { return d.ks_s6_perm_p; });
  pf["ks_s6_null_q95"] = col([](const DistanceSet& d) { return d.ks_s6_null_q95; });
  pf["permutations"] = r.options.per_frame_permutations;
  pf["best_fit_p_value"] = vec(r.best_fit.p_value);
  pf["energy_note"] = "per-frame energy distance: subsampled V-statistic (fixed seed), see options.energy_per_frame_max_pairs";
  j["per_frame"] = pf;
  json fig = json::array();
  for (const auto& fr : figures)
    fig.push_back({{"name", fr.name}, {"title", fr.title}, {"png", fr.png}, {"pdf", fr.pdf}, {"files", fr.files}, {"note", fr.note}});
  j["figures"] = fig;
  return j;
}

std::string report_markdown(const CompareResult& r, const std::vector<FigureRecord>& figures, const ReportContext& ctx) {
  std::ostringstream o;
  o << "# granxtal compare: experiment vs simulation at equal F6\n\n";
  o << "**" << headline(r) << "**\n\n";
  o << "Generated " << ctx.created << " by granxtal " << gx::version() << ".\n\n`" << ctx.command_line << "`\n\n";
  o << "## Inputs\n\n";
  Table in{{"", "experiment", "simulation"}, {}};
  const SideInfo& e = r.exp_info;
  const SideInfo& s = r.sim_info;
  in.rows.push_back({"file", e.path, s.path});
  in.rows.push_back({"format", e.format, s.format});
  in.rows.push_back({"SHA-256", e.sha256, s.sha256});
  in.rows.push_back({"frames", std::to_string(e.n_frames), std::to_string(s.n_frames)});
  in.rows.push_back({"particles (included)", std::to_string(e.n_particles) + " (" + std::to_string(e.n_included_first) + ")",
                     std::to_string(s.n_particles) + " (" + std::to_string(s.n_included_first) + ")"});
  in.rows.push_back({"mean diameter d", f("%.6g", r.d_exp), f("%.6g", r.d_sim)});
  in.rows.push_back({"length unit (source)", e.length_unit, s.length_unit});
  in.rows.push_back({"container", e.container, s.container});
  in.rows.push_back({"metrics", e.metrics_reused ? "stored" : "computed", s.metrics_reused ? "stored" : "computed"});
  in.rows.push_back({"written by", e.provenance.tool + " " + e.provenance.version, s.provenance.tool + " " + s.provenance.version});
  o << md_table(in) << "\n";
  if (!ctx.warnings.empty()) {
    o << "## Warnings\n\n";
    for (auto& w : ctx.warnings) o << "- " << w << "\n";
    o << "\n";
  }
  o << "## Match\n\n";
  o << best_fit_sentence(r) << "\n\n";
  o << "Pick rule: `" << pick_name(r.options.match.pick) << "`; " << r.match.crossings.size()
    << " crossing(s) of F6_exp = " << f("%.4f", r.f6_exp.F6) << " by F6_sim(t) (range " << f("%.4f", r.match.f6_min)
    << " to " << f("%.4f", r.match.f6_max) << ").";
  if (r.frequency > 0) o << " Vibration frequency " << f("%.6g", r.frequency) << " Hz.";
  o << "\n\n";
  if (!r.match.crossings.empty()) {
    Table ct{{"#", std::string("time (") + r.time_unit() + ")", "periods", "frames", "nearest frame", "F6 there", "offset", "picked"}, {}};
    for (std::size_t i = 0; i < r.match.crossings.size(); ++i) {
      const Crossing& c = r.match.crossings[i];
      const bool p = std::find(r.match.picked.begin(), r.match.picked.end(), i) != r.match.picked.end();
      ct.rows.push_back({std::to_string(i), f("%.6g", c.time), f("%.1f", c.periods),
                         std::to_string(c.frame_before) + "–" + std::to_string(c.frame_after), std::to_string(c.nearest_frame),
                         f("%.4f", c.nearest_f6), f("%+.4f", c.f6_offset), p ? "yes" : ""});
    }
    o << md_table(ct) << "\n";
  }
  if (r.region_match.region != MatchRegion::none) {
    const auto& rm = r.region_match;
    o << "Region match (" << match_region_name(rm.region) << "): F6_" << match_region_name(rm.region) << "_exp = "
      << f("%.4f", rm.target) << "; ";
    if (rm.match.outside)
      o << "outside the trajectory's range (closest frame " << rm.match.closest_frame << ").\n\n";
    else {
      o << rm.match.crossings.size() << " crossing(s); first at " << r.time_text(rm.match.crossings.front().time)
        << " (nearest frame " << rm.match.crossings.front().nearest_frame << ").\n\n";
    }
  }
  for (std::size_t mi = 0; mi < r.matched.size(); ++mi) {
    const MatchedState& m = r.matched[mi];
    o << "## Matched state" << (r.matched.size() > 1 ? " " + std::to_string(mi) : "") << "\n\n";
    o << match_sentence(r, m) << "\n\n";
    o << "### Distances (matched frame vs experiment)\n\n" << md_table(distance_table(r, m)) << "\n";
    o << "Estimates are bias-corrected (2 D − mean of the bootstrap replicates D*; plug-in distances are biased "
      << "upwards at finite n) with the basic bootstrap interval [2 D − q97.5(D*), 2 D − q2.5(D*)], both clipped at 0; "
      << "B = " << r.options.bootstrap.replicates << " resamples over particles, level " << f("%.2f", r.options.bootstrap.level)
      << ". p: permutation test of \"same distribution\" (the pooled particles relabelled at random at the actual sizes, P = "
      << r.options.permutation.permutations << "); noise floor: the 95th percentile of the permuted distances, what two "
      << "samples of these sizes from one distribution give. A distance below its noise floor is not evidence of a "
      << "difference. Coverage of the intervals, measured by simulation: docs/compare.md.\n\n";
    o << "### Structure classes\n\n" << md_table(class_table(r, m)) << "\n";
    o << "### F6 per region and packing fractions\n\n" << md_table(region_table(r, m)) << "\n";
  }
  o << "## Figures\n\nEvery figure has its data (`.dat`) and gnuplot script (`.gp`) beside it; edit the script and "
       "run `gnuplot NAME.gp` in this folder to restyle.\n\n";
  for (const auto& fr : figures) {
    o << "### " << fr.name << "\n\n" << fr.title << "\n\n";
    if (!fr.png.empty()) o << "![" << fr.name << "](" << fr.png << ")\n\n";
    if (!fr.pdf.empty()) o << "PDF: [" << fr.pdf << "](" << fr.pdf << ")  \n";
    o << "Files: ";
    for (std::size_t i = 0; i < fr.files.size(); ++i) o << (i ? ", " : "") << "`" << fr.files[i] << "`";
    o << "\n\n";
    if (!fr.note.empty()) o << "*Note:* " << fr.note << "\n\n";
  }
  o << "## Per-frame distances\n\nThe distance of every frame to the experiment is in `report.json` (`per_frame`) and "
       "`fig7_distance_time.dat`.\n";
  return o.str();
}

std::string report_html(const CompareResult& r, const std::vector<FigureRecord>& figures, const ReportContext& ctx,
                        const std::string& dir) {
  std::ostringstream o;
  o << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>granxtal compare</title>\n<style>"
       "body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222}"
       "table{border-collapse:collapse;margin:0.5em 0}td,th{border:1px solid #bbb;padding:3px 8px;text-align:left}"
       "th{background:#eee}img{max-width:100%;border:1px solid #ddd}.warn{color:#a40}code{background:#f4f4f4}"
       "</style></head><body>\n";
  o << "<h1>granxtal compare: experiment vs simulation at equal F6</h1>\n<p class=\"headline\"><strong>"
    << html_escape(headline(r)) << "</strong></p>\n<p>Generated " << html_escape(ctx.created)
    << " by granxtal " << gx::version() << ".<br><code>" << html_escape(ctx.command_line) << "</code></p>\n";
  Table in{{"", "experiment", "simulation"}, {}};
  in.rows.push_back({"file", r.exp_info.path, r.sim_info.path});
  in.rows.push_back({"SHA-256", r.exp_info.sha256, r.sim_info.sha256});
  in.rows.push_back({"frames", std::to_string(r.exp_info.n_frames), std::to_string(r.sim_info.n_frames)});
  in.rows.push_back({"particles", std::to_string(r.exp_info.n_particles), std::to_string(r.sim_info.n_particles)});
  in.rows.push_back({"mean diameter d", f("%.6g", r.d_exp), f("%.6g", r.d_sim)});
  in.rows.push_back({"container", r.exp_info.container, r.sim_info.container});
  in.rows.push_back({"metrics", r.exp_info.metrics_reused ? "stored" : "computed", r.sim_info.metrics_reused ? "stored" : "computed"});
  o << "<h2>Inputs</h2>\n" << html_table(in);
  o << "<p>" << html_escape(best_fit_sentence(r)) << "</p>\n";
  if (!ctx.warnings.empty()) {
    o << "<h2>Warnings</h2><ul>";
    for (auto& w : ctx.warnings) o << "<li class=\"warn\">" << html_escape(w) << "</li>";
    o << "</ul>\n";
  }
  for (std::size_t mi = 0; mi < r.matched.size(); ++mi) {
    const MatchedState& m = r.matched[mi];
    std::string sentence = match_sentence(r, m);
    for (std::size_t p; (p = sentence.find("**")) != std::string::npos;) sentence.erase(p, 2);
    o << "<h2>Matched state" << (r.matched.size() > 1 ? " " + std::to_string(mi) : "") << "</h2>\n<p>"
      << html_escape(sentence) << "</p>\n";
    o << "<h3>Distances</h3>\n" << html_table(distance_table(r, m));
    o << "<p>Bias-corrected estimates with 95 % basic bootstrap intervals over particles (B = " << r.options.bootstrap.replicates
      << "); p and noise floor from a permutation test at the actual sample sizes (P = " << r.options.permutation.permutations
      << "; noise floor = the 95th percentile of the permuted distances).</p>\n";
    o << "<h3>Structure classes</h3>\n" << html_table(class_table(r, m));
    o << "<h3>F6 per region and packing fractions</h3>\n" << html_table(region_table(r, m));
  }
  o << "<h2>Figures</h2>\n";
  for (const auto& fr : figures) {
    o << "<h3>" << html_escape(fr.name) << "</h3>\n<p>" << html_escape(fr.title) << "</p>\n";
    if (!fr.png.empty()) {
      const std::string bytes = read_file(dir + "/" + fr.png);
      if (!bytes.empty()) o << "<img alt=\"" << html_escape(fr.name) << "\" src=\"data:image/png;base64," << base64_encode(bytes) << "\">\n";
    }
    if (!fr.note.empty()) o << "<p class=\"warn\">" << html_escape(fr.note) << "</p>\n";
  }
  o << "</body></html>\n";
  return o.str();
}

void write_reports(const CompareResult& r, const std::vector<FigureRecord>& figures, const ReportContext& ctx,
                   const std::string& dir) {
  write_text(dir + "/report.json", report_json(r, figures, ctx).dump(2) + "\n");
  write_text(dir + "/report.md", report_markdown(r, figures, ctx));
  write_text(dir + "/report.html", report_html(r, figures, ctx, dir));
}

std::string summary_text(const CompareResult& r) {
  std::ostringstream o;
  char buf[512];
  std::snprintf(buf, sizeof buf, "experiment  %s: F6_exp = %.4f (%zu particles included)\n", r.exp_info.path.c_str(),
                r.f6_exp.F6, r.n_exp);
  o << buf;
  std::snprintf(buf, sizeof buf, "simulation  %s: %zu frames, F6 %.4f .. %.4f\n", r.sim_info.path.c_str(),
                r.sim_info.n_frames, r.match.f6_min, r.match.f6_max);
  o << buf;
  o << "crossings   " << r.match.crossings.size() << " (pick " << pick_name(r.options.match.pick) << ")\n";
  if (!r.best_fit.w1.empty()) {
    std::snprintf(buf, sizeof buf, "best fit    frame %zu by W1(S6) = %.4g; %zu frame(s) indistinguishable from it%s\n",
                  r.best_fit.best, r.best_fit.w1[r.best_fit.best], r.best_fit.indistinguishable.size(),
                  r.matched.empty() || r.best_fit.replicates == 0 ? "" : (r.equal_f6_agrees ? ", the equal-F6 frame among them" : ", NOT the equal-F6 frame"));
    o << buf;
  }
  for (const auto& m : r.matched) {
    if (m.outside)
      std::snprintf(buf, sizeof buf, "NO MATCH    %s; compared with frame %zu (%s, F6_sim = %.4f)\n",
                    r.no_match_reason.c_str(), m.frame, r.time_text(m.time).c_str(), m.F6);
    else
      std::snprintf(buf, sizeof buf, "matched     %s%s, frame %zu (%s), F6_sim = %.4f (%+.4f)\n",
                    r.time_text(m.crossing.time).c_str(),
                    std::isfinite(m.crossing.periods) ? (" (" + f("%.1f", m.crossing.periods) + " periods)").c_str() : "",
                    m.frame, r.time_text(m.time).c_str(), m.F6, m.crossing.f6_offset);
    o << buf;
    auto line = [&](const char* name, const Interval& iv, const PermutationTest& pt) {
      std::snprintf(buf, sizeof buf, "  %-16s %10.4g  [%.4g, %.4g]   p %-8s noise floor %.4g\n", name, iv.estimate, iv.lo,
                    iv.hi, p_text(pt).c_str(), pt.null_q95);
      o << buf;
    };
    line("W1(S6)", m.w1_s6, m.p_w1_s6);
    line("KS(S6)", m.ks_s6, m.p_ks_s6);
    line("JS(W4,Q6)", m.js_q6w4, m.p_js_q6w4);
    line("energy(W4,Q6)", m.energy_q6w4, m.p_energy_q6w4);
    std::snprintf(buf, sizeof buf, "  classes exp/sim  HCP %.3f/%.3f  FCC %.3f/%.3f  SH %.3f/%.3f  other %.3f/%.3f\n",
                  r.classes_exp[0], m.classes_sim[0], r.classes_exp[1], m.classes_sim[1], r.classes_exp[2], m.classes_sim[2],
                  r.classes_exp[4], m.classes_sim[4]);
    o << buf;
  }
  return o.str();
}

}  // namespace gx::cmp
