#include "gx/study/study_plan.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "gx/atomic_file.hpp"
#include "gx/errors.hpp"
#include "gx/sim/config.hpp"
#include "gx/sim/protocol.hpp"

namespace gx::study {

namespace fs = std::filesystem;

Resources estimate_resources(const KeyValues& config) {
  sim::Config c;
  c.set_all(config);
  const sim::RunSettings s = sim::derive_settings(c);
  Resources r;
  r.periods = s.periods;
  r.count = s.count;
  r.threads = s.system.threads;
  const double dt = s.system.dt;
  const double settle_s = std::min(s.settle_max_time, 1.5), relax_s = std::min(s.relax_max_time, 0.5);
  const double steps = settle_s / dt + double(s.periods) * double(s.steps_per_period) + relax_s / dt;
  const double rate = (s.system.material.friction > 0 ? 0.8e7 : 1.5e7) * r.threads;
  const double minutes = double(s.count) * steps / rate / 60.0;
  r.runtime_min = std::max(10, static_cast<int>(std::ceil(2.0 * minutes)));
  r.mem_mb = 512 + static_cast<int>(std::ceil(double(s.count) * 0.02));  // 20 kB per sphere, generous
  return r;
}

namespace {

// analyze_runtime_min: one frame's analysis (Snakemake sums it over a run's frames in one Slurm
// job): 1 min + 1 min per 1e5 spheres, generous (5000 spheres with Voronoi cells: 0.2 s here).
nlohmann::json resources_json(const Resources& r) {
  return {{"threads", r.threads}, {"runtime_min", r.runtime_min}, {"mem_mb", r.mem_mb},
          {"analyze_runtime_min", 1 + static_cast<int>(r.count / 100000)}};
}

// Writes path only when its content differs (keeps the modification time of an unchanged file).
void write_if_changed(const fs::path& path, const std::string& text) {
  std::ifstream in(path, std::ios::binary);
  if (in) {
    std::ostringstream old;
    old << in.rdbuf();
    if (old.str() == text) return;
  }
  write_whole_file(path.string(), text);
}

void make_dir(const fs::path& p) {
  std::error_code ec;
  fs::create_directories(p, ec);
  if (ec) throw Error("cannot create " + p.string() + ": " + ec.message());
}

}  // namespace

nlohmann::json plan_json(const StudySpec& s, const std::string& bin_dir) {
  nlohmann::json j;
  j["schema_version"] = 1;
  j["study"] = s.name;
  j["bin"] = bin_dir;
  j["shared_initial_state"] = s.shared_initial_state;
  j["axes"] = nlohmann::json::array();
  for (const auto& a : s.axes) j["axes"].push_back({{"key", a.key}, {"values", a.values}});
  j["report"] = {{"geometry_axis", s.report.geometry_axis}, {"amplitude_axis", s.report.amplitude_axis},
                 {"friction_axis", s.report.friction_axis}, {"periods", s.report.periods},
                 {"fig5", s.report.fig5_values}};
  j["beds"] = nlohmann::json::object();
  for (const auto& b : s.beds) j["beds"][b.hash] = resources_json(estimate_resources(b.config));
  j["runs"] = nlohmann::json::object();
  j["run_order"] = nlohmann::json::array();
  for (const auto& r : s.runs) {
    const Resources res = estimate_resources(r.config);
    nlohmann::json e = resources_json(res);
    e["bed"] = r.bed_hash;
    e["label"] = r.label();
    e["axes"] = nlohmann::json::object();
    for (const auto& [k, v] : r.axes) e["axes"][k] = v;
    e["periods"] = res.periods;
    j["runs"][r.hash] = e;
    j["run_order"].push_back(r.hash);
  }
  return j;
}

void write_plan(const StudySpec& s, const std::string& dir, const std::string& bin_dir, const std::string& plan_file) {
  const fs::path root(dir);
  make_dir(root);
  for (const auto& b : s.beds) {
    make_dir(root / "beds" / b.hash);
    write_if_changed(root / "beds" / b.hash / "protocol.toml",
                     protocol_toml(b.config, "gx-study: settled bed " + b.hash + " of " + s.path));
  }
  for (const auto& r : s.runs) {
    const fs::path d = root / "runs" / r.hash;
    make_dir(d);
    write_if_changed(d / "protocol.toml", protocol_toml(r.config, "gx-study: run " + r.label() + " of " + s.path));
    nlohmann::json rj = {{"hash", r.hash}, {"bed", r.bed_hash}, {"label", r.label()}};
    rj["axes"] = nlohmann::json::object();
    for (const auto& [k, v] : r.axes) rj["axes"][k] = v;
    write_if_changed(d / "run.json", rj.dump(2) + "\n");
  }
  if (plan_file == "study.json") {
    std::ifstream in(s.path, std::ios::binary);
    std::ostringstream text;
    text << in.rdbuf();
    write_if_changed(root / "study.toml", text.str());
  }
  write_if_changed(root / plan_file, plan_json(s, bin_dir).dump(2) + "\n");
}

}  // namespace gx::study
