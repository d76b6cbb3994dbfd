#include "gx/cmp/multi_compare.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <ostream>

#include "gx/errors.hpp"

namespace gx::cmp {
namespace {

double parameter(const SideInfo& s, const std::string& key) {
  auto it = s.parameters.find(key);
  if (it == s.parameters.end()) return std::nan("");
  char* end = nullptr;
  const double v = std::strtod(it->second.c_str(), &end);
  return end != it->second.c_str() ? v : std::nan("");
}

}  // namespace

const std::vector<std::string>& ranked_distances() {
  static const std::vector<std::string> names = {"w1_s6", "ks_s6", "js_q6w4", "energy_q6w4"};
  return names;
}

const Interval& distance_interval(const MatchedState& m, const std::string& name) {
  if (name == "w1_s6") return m.w1_s6;
  if (name == "ks_s6") return m.ks_s6;
  if (name == "js_q6w4") return m.js_q6w4;
  if (name == "energy_q6w4") return m.energy_q6w4;
  throw Error("unknown distance " + name);
}

const PermutationTest& distance_test(const MatchedState& m, const std::string& name) {
  if (name == "w1_s6") return m.p_w1_s6;
  if (name == "ks_s6") return m.p_ks_s6;
  if (name == "js_q6w4") return m.p_js_q6w4;
  if (name == "energy_q6w4") return m.p_energy_q6w4;
  throw Error("unknown distance " + name);
}

std::string protocol_label(const SideInfo& sim, double periods) {
  const double mu = parameter(sim, "material.friction"), a = parameter(sim, "vibration.amplitude"),
               d = parameter(sim, "particles.diameter");
  std::string s;
  char buf[96];
  if (std::isfinite(mu)) std::snprintf(buf, sizeof buf, "mu %.2g", mu), s += buf;
  if (std::isfinite(a) && std::isfinite(d) && d > 0)
    std::snprintf(buf, sizeof buf, "%sA %.2gd", s.empty() ? "" : ", ", a / d), s += buf;
  if (s.empty()) s = std::filesystem::path(sim.path).filename().string();
  if (std::isfinite(periods)) std::snprintf(buf, sizeof buf, ", %.0f periods", periods), s += buf;
  return s;
}

void MultiCompare::compute(const std::vector<const SideLoader*>& exps, const std::vector<const SideLoader*>& sims,
                           std::ostream* progress) {
  if (exps.empty() || sims.empty()) throw Error("compare: no experiment or no simulation");
  pairs_.clear();
  for (std::size_t e = 0; e < exps.size(); ++e)
    for (std::size_t s = 0; s < sims.size(); ++s) {
      PairResult p;
      p.exp = e;
      p.sim = s;
      CompareRun run(options_);
      try {
        run.compute(*exps[e], *sims[s]);
        p.result = run.result();
        p.compared = true;
        p.matched = p.result.no_match_reason.empty();
        if (!p.matched) p.no_match_reason = p.result.no_match_reason;
      } catch (const NoMatchError& ex) {
        p.no_match_reason = ex.what();
      }
      if (progress)
        *progress << "compare: pair " << pairs_.size() + 1 << "/" << exps.size() * sims.size() << ": "
                  << exps[e]->info().path << " vs " << sims[s]->info().path << ": "
                  << (p.matched ? "matched" : (p.compared ? "closest frame (no match)" : "no match")) << "\n";
      pairs_.push_back(std::move(p));
    }
  rank(exps, sims);
}

void MultiCompare::rank(const std::vector<const SideLoader*>& exps, const std::vector<const SideLoader*>& sims) {
  rankings_.clear();
  std::size_t n_exp = 0;
  for (const auto& p : pairs_) n_exp = std::max(n_exp, p.exp + 1);
  for (std::size_t e = 0; e < n_exp; ++e) {
    ExperimentRanking r;
    r.exp = e;
    for (std::size_t i = 0; i < pairs_.size(); ++i)
      if (pairs_[i].exp == e && pairs_[i].compared && !pairs_[i].result.matched.empty()) r.pairs.push_back(i);
    for (const auto& name : ranked_distances()) {
      std::vector<std::size_t> o = r.pairs;
      std::stable_sort(o.begin(), o.end(), [&](std::size_t a, std::size_t b) {
        return distance_interval(pairs_[a].result.matched.front(), name).estimate <
               distance_interval(pairs_[b].result.matched.front(), name).estimate;
      });
      r.order[name] = o;
    }
    if (!r.pairs.empty()) {
      // The experiment against each simulation's (first) matched frame.
      std::vector<std::vector<double>> s6;
      for (std::size_t i : r.pairs) {
        const PairResult& p = pairs_[i];
        s6.push_back(sims[p.sim]->frames()[p.result.matched.front().frame].s6);
      }
      BestFit fit(options_.best_fit);
      fit.compute(exps[e]->frames().front().s6, s6);
      r.best = fit.result();
    }
    rankings_.push_back(std::move(r));
  }
}

bool MultiCompare::all_matched() const {
  return std::all_of(pairs_.begin(), pairs_.end(), [](const PairResult& p) { return p.matched; });
}

}  // namespace gx::cmp
