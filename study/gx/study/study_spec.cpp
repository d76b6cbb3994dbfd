#include "gx/study/study_spec.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <set>
#include <sstream>

#include "gx/errors.hpp"
#include "gx/sha256.hpp"
#include "gx/sim/config.hpp"
#include "gx/sim/protocol.hpp"
#include "gx/sim/toml_file.hpp"

namespace gx::study {

std::string shortest_number(double v) {
  char buf[40];
  if (v == std::floor(v) && std::abs(v) < 1e15) {  // integral: as an integer (1000, not 1e+03)
    std::snprintf(buf, sizeof buf, "%.0f", v);
    return buf;
  }
  for (int prec = 1; prec <= 17; ++prec) {
    std::snprintf(buf, sizeof buf, "%.*g", prec, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

namespace {

bool parse_number(const std::string& s, double& v) {
  if (s.empty()) return false;
  char* end = nullptr;
  v = std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size();
}

std::string canonical(const std::string& value) {
  double v;
  return parse_number(value, v) ? shortest_number(v) : value;
}

std::string node_text(const toml::node& n, const std::string& path, const std::string& key) {
  if (const auto* v = n.as_floating_point()) return shortest_number(v->get());
  if (const auto* v = n.as_integer()) return std::to_string(v->get());
  if (const auto* v = n.as_boolean()) return v->get() ? "true" : "false";
  if (const auto* v = n.as_string()) return v->get();
  throw InputError(path, key + ": a value must be a number, a boolean or a string");
}

// [axes]: dotted keys are nested tables in TOML; every leaf must be a non-empty array.
void read_axes(const toml::table& t, const std::string& prefix, const std::string& path, std::vector<Axis>& out) {
  for (const auto& [k, node] : t) {
    const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (const auto* sub = node.as_table()) {
      read_axes(*sub, key, path, out);
      continue;
    }
    const auto* arr = node.as_array();
    if (!arr || arr->empty()) throw InputError(path, "[axes] " + key + ": must be a non-empty array of values");
    Axis a;
    a.key = key;
    std::set<std::string> seen;
    for (const auto& v : *arr) {
      std::string text = node_text(v, path, "[axes] " + key);
      if (!seen.insert(canonical(text)).second) throw InputError(path, "[axes] " + key + ": value " + text + " twice");
      a.values.push_back(text);
    }
    out.push_back(std::move(a));
  }
}

void check_known(const toml::table& t, const std::string& section, const std::set<std::string>& known,
                 const std::string& path) {
  for (const auto& [k, node] : t)
    if (!known.count(std::string(k.str())))
      throw InputError(path, "[" + section + "] " + std::string(k.str()) + ": unknown key (docs/study.md)");
}

std::string string_or(const toml::table& t, const char* key, const std::string& def, const std::string& path) {
  const auto* n = t.get(key);
  if (!n) return def;
  if (!n->is_string()) throw InputError(path, std::string(key) + ": must be a string");
  return n->as_string()->get();
}

const Axis* find_axis(const std::vector<Axis>& axes, const std::string& key) {
  for (const auto& a : axes)
    if (a.key == key) return &a;
  return nullptr;
}

ReportSpec read_report(const toml::table* t, const std::vector<Axis>& axes, const std::string& path) {
  ReportSpec r;
  auto present = [&](const std::string& k) { return find_axis(axes, k) ? k : std::string(); };
  r.geometry_axis = present("preset");
  if (r.geometry_axis.empty())
    for (const auto& a : axes)
      if (a.key.rfind("container.", 0) == 0 || a.key == "particles.count") {
        r.geometry_axis = a.key;
        break;
      }
  r.amplitude_axis = present("vibration.amplitude_d");
  if (r.amplitude_axis.empty()) r.amplitude_axis = present("vibration.amplitude");
  r.friction_axis = present("material.friction");
  if (r.geometry_axis.empty())
    for (const auto& a : axes)
      if (a.key != r.amplitude_axis && a.key != r.friction_axis && a.key != "seed") {
        r.geometry_axis = a.key;
        break;
      }
  if (!t) return r;
  check_known(*t, "report", {"geometry_axis", "amplitude_axis", "friction_axis", "periods", "fig5"}, path);
  for (auto* field : {&r.geometry_axis, &r.amplitude_axis, &r.friction_axis}) {
    const char* key = field == &r.geometry_axis ? "geometry_axis" : field == &r.amplitude_axis ? "amplitude_axis"
                                                                                              : "friction_axis";
    *field = string_or(*t, key, *field, path);
    if (!field->empty() && !find_axis(axes, *field))
      throw InputError(path, std::string("[report] ") + key + " = \"" + *field + "\" is not an axis");
  }
  if (t->contains("periods") && !(*t)["periods"].is_array())
    throw InputError(path, "[report] periods: must be an array of numbers");
  if (t->contains("fig5") && !(*t)["fig5"].is_array()) throw InputError(path, "[report] fig5: must be an array");
  if (!r.geometry_axis.empty() && (r.geometry_axis == r.amplitude_axis || r.geometry_axis == r.friction_axis))
    throw InputError(path, "[report] the geometry, amplitude and friction axes must differ");
  if (!r.amplitude_axis.empty() && r.amplitude_axis == r.friction_axis)
    throw InputError(path, "[report] the amplitude and friction axes must differ");
  if (const auto* arr = (*t)["periods"].as_array())
    for (const auto& v : *arr) {
      double x;
      if (!parse_number(node_text(v, path, "[report] periods"), x) || x < 0)
        throw InputError(path, "[report] periods: values must be numbers >= 0");
      r.periods.push_back(x);
    }
  if (const auto* arr = (*t)["fig5"].as_array())
    for (const auto& v : *arr) {
      r.fig5_values.push_back(node_text(v, path, "[report] fig5"));
      const Axis* g = find_axis(axes, r.geometry_axis);
      if (!g || std::find(g->values.begin(), g->values.end(), r.fig5_values.back()) == g->values.end())
        throw InputError(path, "[report] fig5: " + r.fig5_values.back() + " is not a value of the geometry axis");
    }
  return r;
}

// base + one run's axis values; the preset first, as a demsim protocol file applies it.
sim::Config run_config(const StudySpec& s, const std::vector<std::pair<std::string, std::string>>& axis_values) {
  sim::Config c;
  c.set_all(s.base);
  for (const auto& [k, v] : axis_values)
    if (k == "preset") c.set_value(k, v, s.path);
  for (const auto& [k, v] : axis_values)
    if (k != "preset") c.set_value(k, v, s.path);
  return c;
}

// The settling run of a run: its own values except the vibration-stage keys (base values), and no
// vibration.
KeyValues bed_config(const StudySpec& s, const KeyValues& run) {
  KeyValues bed = run;
  if (s.shared_initial_state)
    for (auto& [k, v] : bed)
      if (is_vibration_stage_key(k) ||
          std::find(s.extra_vibration_keys.begin(), s.extra_vibration_keys.end(), k) != s.extra_vibration_keys.end())
        v = s.base.at(k);
  bed["vibration.periods"] = "0";
  return bed;
}

// Every run and bed must be a protocol demsim accepts: refused here, naming the run, not by a job.
void validate(const StudySpec& s, const RunSpec& r, const sim::Config& cfg, const KeyValues& bed) {
  try {
    sim::derive_settings(cfg);
    sim::Config b;
    b.set_all(bed);
    sim::derive_settings(b);
  } catch (const UsageError& e) {
    throw InputError(s.path, "run " + r.label() + ": " + e.what());
  }
}

void expand(StudySpec& s) {
  std::vector<std::size_t> idx(s.axes.size(), 0);
  std::set<std::string> beds;
  while (true) {
    std::vector<std::pair<std::string, std::string>> values;
    for (std::size_t a = 0; a < s.axes.size(); ++a) values.emplace_back(s.axes[a].key, s.axes[a].values[idx[a]]);
    RunSpec r;
    r.axes = values;
    const sim::Config cfg = run_config(s, values);
    r.config = cfg.values();
    const KeyValues bed = bed_config(s, r.config);
    validate(s, r, cfg, bed);
    r.bed_hash = config_hash(bed);
    r.hash = config_hash(r.config, "bed=" + r.bed_hash);
    if (beds.insert(r.bed_hash).second) s.beds.push_back({r.bed_hash, bed});
    s.runs.push_back(std::move(r));
    std::size_t a = s.axes.size();
    while (a > 0 && ++idx[a - 1] == s.axes[a - 1].values.size()) idx[--a] = 0;
    if (a == 0) break;
  }
}

}  // namespace

bool is_vibration_stage_key(const std::string& key) {
  for (const char* prefix : {"vibration.", "lid.", "relax.", "output.", "checkpoint.", "contact."})
    if (key.rfind(prefix, 0) == 0) return true;
  return key == "material.friction" || key == "material.restitution" || key == "until_f6";
}

std::string config_hash(const KeyValues& config, const std::string& salt) {
  std::string text;
  for (const auto& [k, v] : config) text += k + "=" + canonical(v) + "\n";
  text += salt;
  return sha256_hex(text).substr(0, 12);
}

std::string RunSpec::label() const {
  std::string out;
  for (const auto& [k, v] : axes) {
    const auto dot = k.rfind('.');
    out += (out.empty() ? "" : " ") + (dot == std::string::npos ? k : k.substr(dot + 1)) + "=" + v;
  }
  return out.empty() ? "base" : out;
}

std::string RunSpec::axis_value(const std::string& key) const {
  for (const auto& [k, v] : axes)
    if (k == key) return v;
  return "";
}

std::string protocol_toml(const KeyValues& config, const std::string& comment) {
  std::ostringstream o;
  o << "# " << comment << "\n";
  for (const auto& [k, v] : config) {
    double x;
    if (parse_number(v, x))
      o << k << " = " << shortest_number(x) << "\n";  // TOML has no "3." or ".5"
    else if (v == "true" || v == "false")
      o << k << " = " << v << "\n";
    else
      o << k << " = \"" << v << "\"\n";
  }
  return o.str();
}

StudySpec load_study(const std::string& path, const std::vector<std::string>& sets) {
  const toml::table tbl = sim::read_toml_file(path);
  check_known(tbl, "top level", {"study", "base", "axes", "report"}, path);
  StudySpec s;
  s.path = path;
  if (const auto* st = tbl["study"].as_table()) {
    check_known(*st, "study", {"name", "shared_initial_state", "vibration_stage_keys"}, path);
    if (const auto* arr = (*st)["vibration_stage_keys"].as_array())
      for (const auto& v : *arr) {
        const std::string k = node_text(v, path, "[study] vibration_stage_keys");
        const auto known = sim::Config::known_keys();
        if (std::find(known.begin(), known.end(), k) == known.end())
          throw InputError(path, "[study] vibration_stage_keys: " + k + " is not a demsim key");
        s.extra_vibration_keys.push_back(k);
      }
    s.name = string_or(*st, "name", "", path);
    if (const auto* b = st->get("shared_initial_state")) {
      if (!b->is_boolean()) throw InputError(path, "[study] shared_initial_state: must be true or false");
      s.shared_initial_state = b->as_boolean()->get();
    }
  }
  if (s.name.empty()) s.name = "study";
  sim::Config base;
  base.load_toml(path, "base");
  for (const auto& a : sets) base.set(a);
  s.base = base.values();
  if (const auto* ax = tbl["axes"].as_table()) read_axes(*ax, "", path, s.axes);
  const auto known = sim::Config::known_keys();
  for (const auto& a : s.axes)
    if (std::find(known.begin(), known.end(), a.key) == known.end())
      throw InputError(path, "[axes] " + a.key + ": unknown key (see docs/demsim.md for the list)");
  if (find_axis(s.axes, "preset"))
    if (const auto* b = tbl["base"].as_table())
      for (const char* k : {"diameter", "height"})
        if (b->at_path(std::string("container.") + k))
          throw InputError(path, std::string("[base] container.") + k +
                                     " and a preset axis: the preset sets the container (remove one)");
  s.report = read_report(tbl["report"].as_table(), s.axes, path);
  expand(s);
  return s;
}

}  // namespace gx::study
