#include "gx/study/study_data.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>

#include "gx/ana/order_analysis.hpp"
#include "gx/errors.hpp"
#include "gx/h5md.hpp"
#include "gx/study/run_status.hpp"

namespace gx::study {

namespace fs = std::filesystem;

int Series::last_vibrating() const {
  for (int k = int(size()) - 1; k >= 0; --k)
    if (stage[k] == 0 || stage[k] == 1) return k;
  return -1;
}
int Series::relaxed() const {
  for (int k = int(size()) - 1; k >= 0; --k)
    if (stage[k] == 2) return k;
  return -1;
}
int Series::settled() const {
  for (int k = 0; k < int(size()); ++k)
    if (stage[k] == 0) return k;
  return -1;
}
int Series::nearest(double p) const {
  int best = -1;
  for (int k = 0; k < int(size()); ++k)
    if ((stage[k] == 0 || stage[k] == 1) && (best < 0 || std::abs(periods[k] - p) < std::abs(periods[best] - p)))
      best = k;
  return best;
}

namespace {

double obs(const Packing& f, const char* name) {
  const auto it = f.observables.find(name);
  return it == f.observables.end() ? std::nan("") : it->second;
}

void add_frame_series(Series& s, const Packing& f) {
  s.periods.push_back(obs(f, "periods"));
  s.time.push_back(f.time);
  const double st = obs(f, "stage");
  s.stage.push_back(std::isfinite(st) ? int(st) : -1);
  s.F6.push_back(obs(f, "F6"));
  s.F6_cw.push_back(obs(f, "F6_cw"));
  s.F6_bw.push_back(obs(f, "F6_bw"));
  s.F6_core.push_back(obs(f, "F6_core"));
  s.gamma.push_back(obs(f, "packing_fraction"));
  s.GT_mean.push_back(obs(f, "GT_mean"));
  s.GT_HC.push_back(obs(f, "GT_HC"));
  s.GT_MO.push_back(obs(f, "GT_MO"));
  s.GT_LL.push_back(obs(f, "GT_LL"));
  double phi = 0, n_phi = 0, n_dist = 0, n_rup = 0;
  const auto phi_it = f.fields.find("phi_voronoi");
  const auto reg = f.int_fields.find("region");
  const auto f6c = f.int_fields.find("fig6_class");
  for (std::size_t i = 0; i < f.size(); ++i) {
    if (phi_it != f.fields.end() && std::isfinite(phi_it->second[i])) phi += phi_it->second[i], ++n_phi;
    if (reg != f.int_fields.end() && f6c != f.int_fields.end() && (reg->second[i] & ana::kRegionCW)) {
      n_dist += f6c->second[i] == ana::kClassDistortedHCP;
      n_rup += f6c->second[i] == ana::kClassRupture;
    }
  }
  s.phi_voronoi_mean.push_back(n_phi > 0 ? phi / n_phi : std::nan(""));
  s.n_distorted_cw.push_back(n_dist);
  s.n_rupture_cw.push_back(n_rup);
}

// The frames the figures draw: the settled and relaxed states, the last vibrating frame and the
// frames nearest to the report's periods.
std::set<int> frames_needed(const Series& s, const std::vector<double>& periods) {
  std::set<int> keep = {s.settled(), s.relaxed(), s.last_vibrating()};
  for (double p : periods) keep.insert(s.nearest(p));
  keep.erase(-1);
  return keep;
}

RunData load_run(const fs::path& root, const std::string& hash, const nlohmann::json& e,
                 const std::vector<double>& periods) {
  RunData r;
  r.hash = hash;
  r.label = e.at("label");
  for (const auto& [k, v] : e.at("axes").items()) r.axes[k] = v.get<std::string>();
  r.sim_path = (root / "runs" / hash / "sim.h5").string();
  r.done = fs::exists(r.sim_path);
  if (!r.done) return r;
  Trajectory t = read_h5md(r.sim_path);
  for (const auto& f : t.frames) add_frame_series(r.series, f);
  for (int k : frames_needed(r.series, periods)) r.frames[k] = std::move(t.frames[k]);
  if (!r.frames.empty()) {
    const Packing& f = r.frames.begin()->second;
    double sum = 0;
    for (double x : f.radius) sum += 2 * x;
    r.diameter = f.size() ? sum / f.size() : 0;
    r.container_radius = f.container.cylinder.radius;
  }
  return r;
}

// Default columns of Figs. 2 and 5: six evenly spaced periods from 0 to the longest run.
std::vector<double> default_periods(long long max_periods) {
  std::vector<double> p;
  for (int i = 0; i <= 5; ++i) p.push_back(std::round(max_periods * i / 5.0));
  p.erase(std::unique(p.begin(), p.end()), p.end());
  return p;
}

}  // namespace

void StudyData::load(const std::string& dir) {
  const fs::path root(dir);
  const nlohmann::json plan = read_plan(dir);
  try {
    load_plan(root, plan);
  } catch (const nlohmann::json::exception& e) {
    throw InputError((root / "study.json").string(), std::string("not a gx-study plan: ") + e.what());
  }
}

void StudyData::load_plan(const std::filesystem::path& root, const nlohmann::json& plan) {
  name = plan.value("study", std::string("study"));
  for (const auto& a : plan.at("axes")) {
    axis_order_.push_back(a.at("key"));
    axis_values_[a.at("key")] = a.at("values").get<std::vector<std::string>>();
  }
  const auto& rep = plan.at("report");
  geometry_axis = rep.at("geometry_axis");
  amplitude_axis = rep.at("amplitude_axis");
  friction_axis = rep.at("friction_axis");
  periods = rep.at("periods").get<std::vector<double>>();
  fig5 = rep.at("fig5").get<std::vector<std::string>>();
  long long max_p = 0;
  for (const auto& [h, e] : plan.at("runs").items()) max_p = std::max(max_p, e.at("periods").get<long long>());
  if (periods.empty()) periods = default_periods(max_p);
  for (const std::string* a : {&geometry_axis, &amplitude_axis, &friction_axis})
    if (!a->empty() && !axis_values_.count(*a))
      throw InputError((root / "study.json").string(), "report axis " + *a + " is not an axis");
  if (fig5.empty() && !geometry_axis.empty()) {
    const auto& g = axis_values_.at(geometry_axis);
    fig5 = {g.front()};
    if (g.size() > 1) fig5.push_back(g.back());
  } else if (fig5.empty()) {
    fig5 = {""};  // no geometry axis: one row
  }
  for (const auto& h : plan.at("run_order"))
    runs_.push_back(load_run(root, h.get<std::string>(), plan.at("runs").at(h.get<std::string>()), periods));
}

const std::vector<std::string>& StudyData::values(const std::string& axis) const {
  static const std::vector<std::string> none = {""};
  const auto it = axis_values_.find(axis);
  return it == axis_values_.end() ? none : it->second;
}

const RunData* StudyData::pick(const std::map<std::string, std::string>& fixed) const {
  for (const auto& r : runs_) {
    bool ok = true;
    for (const auto& key : axis_order_) {
      const auto f = fixed.find(key);
      const std::string want = f != fixed.end() ? f->second : axis_values_.at(key).front();
      if (want.empty() && f != fixed.end()) continue;
      const auto have = r.axes.find(key);
      ok = ok && have != r.axes.end() && have->second == want;
    }
    if (ok) return r.done ? &r : nullptr;
  }
  return nullptr;
}

const Packing* StudyData::frame(const RunData& r, double p) const {
  const int k = p < 0 ? r.series.relaxed() : r.series.nearest(p);
  const auto it = r.frames.find(k);
  return it == r.frames.end() ? nullptr : &it->second;
}

}  // namespace gx::study
