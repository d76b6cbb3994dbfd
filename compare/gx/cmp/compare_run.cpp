#include "gx/cmp/compare_run.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>

#include "gx/ana/histogram.hpp"
#include "gx/errors.hpp"

namespace gx::cmp {
namespace {

bool dimensionless(const std::string& unit) { return unit == "1" || unit == "d" || unit.empty(); }

std::vector<Point2> points(const SideFrame& f, const IndexList* idx) {
  std::vector<Point2> out;
  if (idx) {
    out.reserve(idx->size());
    for (auto i : *idx) out.push_back({f.w4[i], f.q6[i]});
  } else {
    out.reserve(f.size());
    for (std::size_t i = 0; i < f.size(); ++i) out.push_back({f.w4[i], f.q6[i]});
  }
  return out;
}

std::vector<double> pick(const std::vector<double>& v, const IndexList& idx) {
  std::vector<double> out(idx.size());
  for (std::size_t k = 0; k < idx.size(); ++k) out[k] = v[idx[k]];
  return out;
}

IndexList all_of(std::size_t n) {
  IndexList v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = i;
  return v;
}

// Vibration frequency from the run parameters: any key named "...frequency" (Hz).
double frequency_from(const std::map<std::string, std::string>& params) {
  for (const auto& [k, v] : params) {
    const std::string key = k.substr(k.rfind('.') == std::string::npos ? 0 : k.rfind('.') + 1);
    if (key == "frequency" || key == "frequency_hz" || key == "freq") {
      char* end = nullptr;
      const double f = std::strtod(v.c_str(), &end);
      if (end != v.c_str() && std::isfinite(f) && f > 0.0) return f;
    }
  }
  return 0.0;
}

RegionF6 region_f6(const SideFrame& f) { return {f.F6, f.F6_cw, f.F6_bw, f.F6_core}; }

double region_value(const SideFrame& f, MatchRegion r) {
  switch (r) {
    case MatchRegion::cw: return f.F6_cw;
    case MatchRegion::bw: return f.F6_bw;
    case MatchRegion::core: return f.F6_core;
    default: return f.F6;
  }
}

std::string fmt(const char* f, double a, double b = 0, double c = 0) {
  char buf[512];
  std::snprintf(buf, sizeof buf, f, a, b, c);
  return buf;
}

// A statistic on the pooled sample (A = 0..na-1, B = na..) as a two-sample statistic with B's
// indices counted from 0 (the bootstrap resamples each side separately).
Statistic separate(const Statistic& pooled, std::size_t na) {
  return [pooled, na](const IndexList& a, const IndexList& b) {
    IndexList bb(b);
    for (auto& v : bb) v += na;
    return pooled(a, bb);
  };
}

Assessed assess(std::size_t na, std::size_t nb, const Statistic& pooled, const BootstrapOptions& bo,
                const PermutationOptions& po, const Statistic* test_statistic = nullptr) {
  Assessed a;
  a.interval = bootstrap_interval(na, nb, separate(pooled, na), bo);
  a.test = permutation_test(na, nb, test_statistic ? *test_statistic : pooled, po);
  a.available = true;
  return a;
}

template <class T>
std::vector<T> concat(const std::vector<T>& a, const std::vector<T>& b) {
  std::vector<T> out(a);
  out.insert(out.end(), b.begin(), b.end());
  return out;
}

std::vector<Point2> points_of(const std::vector<double>& w4, const std::vector<double>& q6, const IndexList& idx) {
  std::vector<Point2> out;
  out.reserve(idx.size());
  for (auto i : idx) out.push_back({w4[i], q6[i]});
  return out;
}

std::vector<double> slice(const std::vector<double>& v, std::size_t a, std::size_t b) {
  return std::vector<double>(v.begin() + static_cast<long>(a), v.begin() + static_cast<long>(b) + 1);
}

// Stage and periods of every frame (stages.hpp).
StageTimeline stage_timeline(CompareResult& r, const std::vector<SideFrame>& frames, bool use_step) {
  TimeAxis axis;
  axis.t = r.time;
  axis.is_step = use_step;
  axis.timestep = r.options.timestep;
  std::vector<int> file_stages;
  for (const SideFrame& f : frames) {
    axis.step.push_back(f.step);
    file_stages.push_back(f.stage);
  }
  StageTimelineBuilder b(r.options.stage, r.options.vibration_start, r.frequency);
  b.compute(axis, file_stages);
  for (const auto& w : b.warnings()) r.warnings.push_back(w);
  return b.result();
}

std::string frame_where(const CompareResult& r, std::size_t k) {
  std::string s = "frame " + std::to_string(k) + " (" + stage_name(r.stages.stage[k]);
  if (std::isfinite(r.periods[k])) s += fmt(", %.1f periods", r.periods[k]);
  else s += ", " + r.time_text(r.time[k]);
  return s + fmt(", F6 = %.4f)", r.F6[k]);
}

// The sentence that explains a missing match in the window (exit 4 or the report's first lines).
std::string no_match_reason(const CompareResult& r, double target) {
  const StageTimeline& w = r.stages;
  const std::string stage = stage_choice_name(w.choice);
  std::string s = fmt("F6_exp = %.4f", target);
  if (w.empty) {
    s += " cannot be matched in the " + stage + " stage: the simulation has no " + stage + " frames";
  } else {
    s += " is not reached in the " + stage + " stage" + (w.choice == StageChoice::any ? "" : " (frames " +
         std::to_string(w.first) + "-" + std::to_string(w.last) + ")") +
         fmt(": F6 there spans [%.4f, %.4f]", r.match.f6_min, r.match.f6_max) + "; the closest " + stage +
         " frame is " + frame_where(r, r.match.closest_frame);
  }
  if (r.crossings_outside_stage > 0) {
    const Crossing* c = nullptr;
    for (const Crossing& x : r.match_all_frames.crossings)
      if (!c && (!w.in_window(x.frame_before) || !w.in_window(x.frame_after))) c = &x;
    const std::size_t k = w.in_window(c->frame_after) ? c->frame_before : c->frame_after;
    s += "; it is crossed only outside that stage (" + std::to_string(r.crossings_outside_stage) +
         " crossing(s), the first at " + frame_where(r, k) + "): --stage any matches there";
  } else if (w.choice != StageChoice::any) {
    s += "; no other stage reaches it either";
  }
  return s;
}

}  // namespace

void CompareRun::assess_distributions(MatchedState& m, const SideFrame& E, const SideFrame& S) const {
  const std::size_t na = E.size(), nb = S.size();
  const BootstrapOptions& bo = options_.bootstrap;
  PermutationOptions po = options_.permutation;
  const std::vector<double> s6 = concat(E.s6, S.s6), w4 = concat(E.w4, S.w4), q6 = concat(E.q6, S.q6);
  auto next = [&po]() {  // one seed per test: independent permutations
    PermutationOptions o = po;
    ++po.seed;
    return o;
  };
  const Statistic w1 = [&](const IndexList& a, const IndexList& b) { return wasserstein1(pick(s6, a), pick(s6, b)); };
  const Statistic ks = [&](const IndexList& a, const IndexList& b) { return ks_test(pick(s6, a), pick(s6, b)).statistic; };
  // Resamples repeat particles: each particle's kernel is computed once (Density2D::Kernel) and
  // added with its multiplicity, instead of evaluating erf per draw.
  const DensityGrid& g = options_.grid;
  const gx::ana::Density2D proto(g.w4_lo, g.w4_hi, g.nx, g.q6_lo, g.q6_hi, g.ny, g.h_w4, g.h_q6);
  std::vector<gx::ana::Density2D::Kernel> kernels(w4.size());
  for (std::size_t i = 0; i < w4.size(); ++i) kernels[i] = proto.kernel(w4[i], q6[i]);
  const Statistic js = [&](const IndexList& a, const IndexList& b) {
    auto density = [&](const IndexList& idx) {
      std::vector<uint32_t> count(w4.size(), 0);
      for (auto i : idx) ++count[i];
      gx::ana::Density2D d = proto;
      for (std::size_t i = 0; i < count.size(); ++i)
        if (count[i]) d.add(kernels[i], count[i]);
      return d.probability();
    };
    return js_divergence(density(a), density(b));
  };
  const Statistic en = [&](const IndexList& a, const IndexList& b) {
    return energy_distance(points_of(w4, q6, a), points_of(w4, q6, b), options_.energy_bootstrap);
  };
  Assessed x = assess(na, nb, w1, bo, next());
  m.w1_s6 = x.interval, m.p_w1_s6 = x.test;
  x = assess(na, nb, ks, bo, next());
  m.ks_s6 = x.interval, m.p_ks_s6 = x.test;
  x = assess(na, nb, js, bo, next());
  m.js_q6w4 = x.interval, m.p_js_q6w4 = x.test;
  {
    // The replicates subsample (energy_bootstrap); the plug-in is the full-size statistic, and the
    // replicates' bias and spread are scaled to the full sizes (bootstrap.hpp, subsample_ratio).
    const double mp = options_.energy_bootstrap.max_pairs, side = std::floor(std::sqrt(mp));
    const double ma = double(na) * double(nb) > mp ? std::min<double>(na, side) : na;
    const double mb = double(na) * double(nb) > mp ? std::min<double>(nb, side) : nb;
    BootstrapOptions ebo = bo;
    ebo.subsample_ratio = (1.0 / na + 1.0 / nb) / (1.0 / ma + 1.0 / mb);
    const EnergyOptions full{2.5e7, options_.energy.seed};  // exact up to 5000 x 5000 particles
    const Statistic en_full = separate(Statistic([&](const IndexList& a, const IndexList& b) {
      return energy_distance(points_of(w4, q6, a), points_of(w4, q6, b), full);
    }), na);
    m.energy_q6w4 = bootstrap_interval(na, nb, separate(en, na), ebo, &en_full);
    m.p_energy_q6w4 = permutation_test(na, nb, en, next());  // observed and permuted at the same sizes
    m.p_energy_q6w4.null_q95 *= ebo.subsample_ratio;        // the noise floor at the full sizes
    m.p_energy_q6w4.null_mean *= ebo.subsample_ratio;
  }
  // Class fractions: the signed difference f_sim - f_exp (not clipped), tested by |difference|.
  std::vector<int> bins;
  for (int32_t c : E.cls) bins.push_back(class_bin(c));
  for (int32_t c : S.cls) bins.push_back(class_bin(c));
  BootstrapOptions signed_bo = bo;
  signed_bo.nonnegative = false;
  for (int k = 0; k < kNumClassBins; ++k) {
    auto frac = [&bins, k](const IndexList& idx) {
      std::size_t c = 0;
      for (auto i : idx) c += bins[i] == k;
      return static_cast<double>(c) / static_cast<double>(idx.size());
    };
    const Statistic diff = [frac](const IndexList& a, const IndexList& b) { return frac(b) - frac(a); };
    const Statistic absdiff = [frac](const IndexList& a, const IndexList& b) { return std::fabs(frac(b) - frac(a)); };
    m.class_diff[k] = assess(na, nb, diff, signed_bo, next(), &absdiff);
  }
}

void CompareRun::find_best_fit(CompareResult& r, const SideFrame& E, const std::vector<SideFrame>& frames) const {
  const StageTimeline& w = r.stages;
  const std::size_t a = w.empty ? 0 : w.first, b = w.empty ? frames.size() - 1 : w.last;
  std::vector<std::vector<double>> s6;
  for (std::size_t k = a; k <= b; ++k) s6.push_back(frames[k].s6);
  BestFit fit(options_.best_fit);
  fit.compute(E.s6, s6);
  BestFitResult res = fit.result();
  res.best += a;
  for (auto& k : res.indistinguishable) k += a;
  std::vector<double> w1(frames.size(), std::nan("")), p(frames.size(), std::nan(""));
  for (std::size_t k = a; k <= b; ++k) w1[k] = res.w1[k - a], p[k] = res.p_value[k - a];
  res.w1 = std::move(w1);
  res.p_value = std::move(p);
  r.best_fit = std::move(res);
}

void CompareRun::assess_voronoi(MatchedState& m, const std::vector<double>& exp, const std::vector<double>& sim) const {
  const std::vector<double> phi = concat(exp, sim);
  PermutationOptions po = options_.permutation;
  po.seed += 101;
  const Statistic w1 = [&](const IndexList& a, const IndexList& b) { return wasserstein1(pick(phi, a), pick(phi, b)); };
  const Statistic ks = [&](const IndexList& a, const IndexList& b) { return ks_test(pick(phi, a), pick(phi, b)).statistic; };
  m.w1_phi = assess(exp.size(), sim.size(), w1, options_.bootstrap, po);
  po.seed += 1;
  m.ks_phi = assess(exp.size(), sim.size(), ks, options_.bootstrap, po);
}

void CompareRun::check_containers(CompareResult& r, const SideInfo& e, const SideInfo& s) const {
  using K = Container::Kind;
  const Container& a = e.geometry;
  const Container& b = s.geometry;
  std::string problem;
  // A dump's or a text file's box is the simulation domain, not a container: shapes are compared
  // only between files that declare their container (.h5).
  const bool declared = e.format == "h5md" && s.format == "h5md";
  if (declared && a.kind != b.kind && a.kind != K::none && b.kind != K::none) {
    problem = "different containers: the experiment's is " + e.container + ", the simulation's " + s.container;
  } else if (a.kind == K::cylinder && b.kind == K::cylinder && r.d_exp > 0 && r.d_sim > 0) {
    // In units of each side's particle diameter, so that units do not matter.
    const double ra = a.cylinder.radius / r.d_exp, rb = b.cylinder.radius / r.d_sim;
    const double rel = std::fabs(ra - rb) / std::min(ra, rb);
    if (rel > options_.container_tolerance)
      problem = fmt("different containers: cylinder radius %.4g d (experiment) against %.4g d (simulation), %.1f %% apart",
                    ra, rb, 100 * rel) + " (" + e.container + " vs " + s.container + ")";
  }
  if (problem.empty()) return;
  if (!options_.force) throw InputError(e.path + " and " + s.path, problem + "; pass --force to compare them anyway");
  r.warnings.insert(r.warnings.begin(), "FORCED: " + problem + " (--force)");
}

void CompareRun::match_global(CompareResult& r, const MatchOptions& mo, double target) const {
  const StageTimeline& w = r.stages;
  F6Matcher all(mo);
  all.compute(r.time, r.F6, target);
  r.match_all_frames = all.result();
  if (!w.empty) {
    F6Matcher in(mo);
    in.compute(slice(r.time, w.first, w.last), slice(r.F6, w.first, w.last), target);
    r.match = F6Matcher::shifted(in.result(), w.first);
  } else {
    r.match = r.match_all_frames;
    r.match.crossings.clear();
    r.match.picked.clear();
    r.match.outside = true;
  }
  for (const Crossing& c : r.match_all_frames.crossings)
    if (!w.in_window(c.frame_before) || !w.in_window(c.frame_after)) ++r.crossings_outside_stage;
  if (!r.match.outside) {
    for (std::size_t i : r.match.picked) {
      const Crossing& c = r.match.crossings[i];
      const int st = std::max(w.stage[c.frame_before], w.stage[c.frame_after]);
      if (st == 2 || (st == 0 && c.frame_before == c.frame_after))
        r.warnings.insert(r.warnings.begin(), std::string("the match is in the ") + stage_name(st) + " stage, not while vibrating: " +
                                                  frame_where(r, c.nearest_frame) + " (--stage " + stage_choice_name(w.choice) + ")");
    }
    return;
  }
  r.no_match_reason = no_match_reason(r, target);
  if (!options_.allow_outside) throw NoMatchError(r.no_match_reason + "; --allow-outside compares with the closest frame");
  r.warnings.insert(r.warnings.begin(), "NO MATCH: " + r.no_match_reason + "; comparing with the closest " +
                                            std::string(w.empty ? "" : stage_choice_name(w.choice)) +
                                            (w.empty ? "" : " ") + "frame instead (--allow-outside)");
}

MatchRegion parse_match_region(const std::string& text) {
  if (text == "none") return MatchRegion::none;
  if (text == "cw") return MatchRegion::cw;
  if (text == "bw") return MatchRegion::bw;
  if (text == "core") return MatchRegion::core;
  throw UsageError("--match-region must be none, cw, bw or core (got '" + text + "')");
}

const char* match_region_name(MatchRegion r) {
  switch (r) {
    case MatchRegion::none: return "none";
    case MatchRegion::cw: return "cw";
    case MatchRegion::bw: return "bw";
    case MatchRegion::core: return "core";
  }
  return "?";
}

const char* class_bin_name(int bin) {
  static const char* names[kNumClassBins] = {"HCP", "FCC", "surface hexagon", "BCC", "other"};
  return bin >= 0 && bin < kNumClassBins ? names[bin] : "?";
}

int class_bin(int32_t c) {
  if (c == gx::ana::kClassHCP) return 0;
  if (c == gx::ana::kClassFCC) return 1;
  if (c == gx::ana::kClassSurfaceHexagon) return 2;
  if (c == gx::ana::kClassBCC) return 3;
  return 4;
}

ClassFractions class_fractions(const std::vector<int32_t>& cls) {
  ClassFractions f{};
  if (cls.empty()) return f;
  for (int32_t c : cls) f[class_bin(c)] += 1.0;
  for (auto& v : f) v /= static_cast<double>(cls.size());
  return f;
}

DistanceSet CompareRun::distances(const SideFrame& exp, const SideFrame& sim, const CompareOptions& options,
                                  const EnergyOptions& energy) {
  DistanceSet d;
  d.w1_s6 = wasserstein1(exp.s6, sim.s6);
  const KsResult ks = ks_test(exp.s6, sim.s6);
  d.ks_s6 = ks.statistic;
  d.ks_p = ks.p_value;
  d.js_q6w4 = js_divergence(q6w4_density(exp.w4, exp.q6, {}, options.grid).v,
                            q6w4_density(sim.w4, sim.q6, {}, options.grid).v);
  d.energy_q6w4 = energy_distance(points(exp, nullptr), points(sim, nullptr), energy);
  return d;
}

void CompareRun::compute(const SideLoader& exp, const SideLoader& sim) {
  CompareResult r;
  r.options = options_;
  r.exp_info = exp.info();
  r.sim_info = sim.info();
  if (exp.frames().empty()) throw InputError(exp.info().path, "empty experiment (no frames)");
  if (sim.frames().empty()) throw InputError(sim.info().path, "empty trajectory (no frames)");
  if (exp.frames().size() > 1)
    r.warnings.push_back("the experiment file holds " + std::to_string(exp.frames().size()) +
                         " frames; the first is used");

  // Units and diameters.
  const std::string ue = r.exp_info.length_unit, us = r.sim_info.length_unit;
  r.d_exp = r.exp_info.mean_diameter;
  r.d_sim = r.sim_info.mean_diameter;
  // Lengths that cannot be compared without a scale are refused naming both files, unless
  // --units-d (each side in units of its particle diameter) or --force (the same, said first).
  const std::string both = exp.info().path + " and " + sim.info().path;
  const bool scale = options_.units_d || options_.force;
  auto refuse_or_force = [&](const std::string& problem) {
    if (!scale) throw InputError(both, problem + " (pass --units-d to compare both in units of their particle diameter)");
    if (!options_.units_d) r.warnings.insert(r.warnings.begin(), "FORCED: " + problem + "; compared in units of d (--force)");
  };
  if (dimensionless(ue) != dimensionless(us))
    refuse_or_force("mismatched units: the experiment is in '" + ue + "', the simulation in '" + us + "'");
  if (r.d_exp > 0 && r.d_sim > 0) {
    const double ratio = std::max(r.d_exp, r.d_sim) / std::min(r.d_exp, r.d_sim);
    if (ratio > options_.diameter_ratio_max)
      refuse_or_force(fmt("mismatched units: particle diameters differ by a factor %.4g (experiment d = %.6g, "
                          "simulation d = %.6g); check the length units",
                          ratio, r.d_exp, r.d_sim));
    if (ratio - 1.0 > options_.diameter_tolerance)
      r.warnings.push_back(fmt("particle diameters differ (experiment d = %.6g, simulation d = %.6g, ratio %.4f): "
                               "continuing in units of d",
                               r.d_exp, r.d_sim, ratio));
  }

  check_containers(r, exp.info(), sim.info());

  const SideFrame& E = exp.frames().front();
  r.f6_exp = region_f6(E);
  r.n_exp = E.size();
  r.classes_exp = class_fractions(E.cls);

  // F6(t) series.
  const auto& frames = sim.frames();
  const std::size_t T = frames.size();
  bool same_time = true, same_step = true;
  for (const SideFrame& f : frames) {
    same_time = same_time && f.time == frames.front().time;
    same_step = same_step && f.step == frames.front().step;
  }
  const bool use_dt = options_.timestep > 0.0;
  const bool use_step = !use_dt && same_time && !same_step && T > 1;
  if (use_dt) r.time_axis = "step * timestep";
  if (use_step) {
    r.time_axis = "step";
    r.warnings.push_back("the simulation's frames carry no times (all equal) but different steps: the step number is "
                         "used as the time axis (pass --timestep DT for seconds)");
  }
  for (const SideFrame& f : frames) {
    r.time.push_back(use_dt ? static_cast<double>(f.step) * options_.timestep
                            : (use_step ? static_cast<double>(f.step) : f.time));
    r.F6.push_back(f.F6);
    r.F6_cw.push_back(f.F6_cw);
    r.F6_bw.push_back(f.F6_bw);
    r.F6_core.push_back(f.F6_core);
  }
  MatchOptions mo = options_.match;
  if (!(mo.frequency > 0.0)) mo.frequency = frequency_from(sim.info().parameters);
  if (use_step) mo.frequency = 0.0;  // steps are not seconds: no period count
  r.frequency = mo.frequency;
  r.stages = stage_timeline(r, frames, use_step);
  r.periods = r.stages.periods;
  mo.time_origin = r.stages.vibration_start;
  match_global(r, mo, E.F6);
  // Optional region match (reported beside the global one; distributions use the global match).
  if (options_.match_region != MatchRegion::none) {
    RegionMatch rm;
    rm.region = options_.match_region;
    rm.target = region_value(E, rm.region);
    const std::string what = std::string("F6_") + match_region_name(rm.region);
    std::vector<double> series(T);
    for (std::size_t k = 0; k < T; ++k) series[k] = region_value(frames[k], rm.region);
    bool finite = std::isfinite(rm.target);
    for (double v : series) finite = finite && std::isfinite(v);
    if (!finite)
      throw InputError(std::isfinite(rm.target) ? sim.info().path : exp.info().path,
                       "region " + std::string(match_region_name(rm.region)) + " is empty in some frame; cannot match by " + what);
    F6Matcher rmatch(mo);
    const StageTimeline& w = r.stages;
    const std::size_t a = w.empty ? 0 : w.first, b = w.empty ? T - 1 : w.last;
    rmatch.compute(slice(r.time, a, b), slice(series, a, b), rm.target);
    rm.match = F6Matcher::shifted(rmatch.result(), a);
    if (rm.match.outside) {
      if (!options_.allow_outside) rmatch.require_inside(what);
      r.warnings.push_back(what + " of the experiment is outside the trajectory's range; closest frame " +
                           std::to_string(rm.match.closest_frame));
    }
    r.region_match = rm;
  }

  // Distance against time, every frame (subsampled energy distance, fixed seed).
  r.per_frame.assign(T, DistanceSet{});
  const std::vector<double> dens_exp = q6w4_density(E.w4, E.q6, {}, options_.grid).v;
  const std::vector<Point2> pts_exp = points(E, nullptr);
#pragma omp parallel for schedule(dynamic)
  for (long k = 0; k < static_cast<long>(T); ++k) {
    const SideFrame& S = frames[k];
    DistanceSet d;
    d.w1_s6 = wasserstein1(E.s6, S.s6);
    const KsResult ks = ks_test(E.s6, S.s6);
    d.ks_s6 = ks.statistic;
    d.ks_p = ks.p_value;
    d.js_q6w4 = js_divergence(dens_exp, q6w4_density(S.w4, S.q6, {}, options_.grid).v);
    d.energy_q6w4 = energy_distance(pts_exp, points(S, nullptr), options_.energy_per_frame);
    if (options_.per_frame_permutations > 0) {
      Permutation1D perm({options_.per_frame_permutations, options_.permutation.seed + 1000 + static_cast<uint64_t>(k)});
      perm.compute(E.s6, S.s6);
      d.w1_s6_p = perm.result().w1.p_value;
      d.w1_s6_null_q95 = perm.result().w1.null_q95;
      d.ks_s6_perm_p = perm.result().ks.p_value;
      d.ks_s6_null_q95 = perm.result().ks.null_q95;
    }
    r.per_frame[k] = d;
  }

  find_best_fit(r, E, frames);

  // Matched states.
  std::vector<Crossing> chosen;
  if (r.match.outside) {
    Crossing c;
    c.frame_before = c.frame_after = c.nearest_frame = r.match.closest_frame;
    c.time = r.time[c.nearest_frame];
    c.periods = r.stages.periods_at(c.time);
    c.nearest_f6 = r.match.closest_f6;
    c.f6_offset = c.nearest_f6 - E.F6;
    chosen.push_back(c);
  } else {
    for (auto i : r.match.picked) chosen.push_back(r.match.crossings[i]);
  }

  const bool spatial = options_.spatial && !exp.packings().empty() && !exp.packings().front().position.empty();
  if (spatial) {
    r.phi_exp = packing_fractions(exp.packings().front(), E.source_index);
    r.radial_exp = radial_density(exp.packings().front());
  }
  for (const Crossing& c : chosen) {
    MatchedState m;
    m.crossing = c;
    m.outside = r.match.outside;
    m.frame = c.nearest_frame;
    const SideFrame& S = frames[m.frame];
    m.time = r.time[m.frame];
    m.F6 = S.F6;
    m.d = distances(E, S, options_, options_.energy);
    m.classes_sim = class_fractions(S.cls);
    m.f6_sim = region_f6(S);
    assess_distributions(m, E, S);
    const bool sim_spatial = spatial && sim.packings().size() > m.frame && !sim.packings()[m.frame].position.empty();
    if (sim_spatial) {
      m.phi_sim = packing_fractions(sim.packings()[m.frame], S.source_index);
      m.radial_sim = radial_density(sim.packings()[m.frame]);
      if (r.phi_exp.available && m.phi_sim.available && !r.phi_exp.voronoi.empty() && !m.phi_sim.voronoi.empty()) {
        assess_voronoi(m, r.phi_exp.voronoi, m.phi_sim.voronoi);
        m.w1_phi_voronoi = m.w1_phi.interval.value;
        m.ks_phi_voronoi = m.ks_phi.interval.value;
      }
    }
    r.matched.push_back(std::move(m));
  }
  if (!r.matched.empty()) {
    const auto& set = r.best_fit.indistinguishable;
    r.equal_f6_agrees = std::find(set.begin(), set.end(), r.matched.front().frame) != set.end();
  }

  // Noise floor: the same distances between two random halves of the experiment.
  if (E.size() >= 4) {
    const int ns = options_.noise_splits;
    const uint64_t seed = options_.bootstrap.seed ^ 0x9e3779b97f4a7c15ULL;
    r.nf_w1_s6 = split_half_noise_floor(E.size(), [&](const IndexList& a, const IndexList& b) {
      return wasserstein1(pick(E.s6, a), pick(E.s6, b));
    }, ns, seed);
    r.nf_ks_s6 = split_half_noise_floor(E.size(), [&](const IndexList& a, const IndexList& b) {
      return ks_test(pick(E.s6, a), pick(E.s6, b)).statistic;
    }, ns, seed);
    r.nf_js_q6w4 = split_half_noise_floor(E.size(), [&](const IndexList& a, const IndexList& b) {
      return js_divergence(q6w4_density(E.w4, E.q6, a, options_.grid).v, q6w4_density(E.w4, E.q6, b, options_.grid).v);
    }, ns, seed);
    r.nf_energy_q6w4 = split_half_noise_floor(E.size(), [&](const IndexList& a, const IndexList& b) {
      return energy_distance(points(E, &a), points(E, &b), options_.energy_bootstrap);
    }, ns, seed);
  } else {
    r.warnings.push_back("fewer than 4 included experiment particles: no noise floor");
  }
  result_ = std::move(r);
}

std::string CompareResult::time_text(double t) const {
  char buf[64];
  if (time_axis == "step") std::snprintf(buf, sizeof buf, "step %.0f", t);
  else std::snprintf(buf, sizeof buf, "t = %.6g s", t);
  return buf;
}

}  // namespace gx::cmp
