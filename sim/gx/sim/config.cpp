#include "gx/sim/config.hpp"

#include <toml++/toml.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include "gx/errors.hpp"
#include "gx/sim/toml_file.hpp"

namespace gx::sim {

namespace {
enum class Type { real, integer, boolean, text };
struct Key {
  const char* name;
  Type type;
  const char* def;
  const char* help;
};
// Every parameter of a run (defaults: Table 1, D30, A = 0.1 d, mu = 0).
const Key kKeys[] = {
    {"preset", Type::text, "D30", "Table 1 geometry the defaults came from"},
    {"container.diameter", Type::real, "0.030", "cylinder inner diameter D (m)"},
    {"container.height", Type::real, "0.075", "nominal bed height H (m), informational"},
    {"particles.count", Type::integer, "5000", "N"},
    {"particles.diameter", Type::real, "0.0023", "d (m)"},
    {"particles.density", Type::real, "2230", "rho (kg/m^3)"},
    {"material.youngs_modulus", Type::real, "63e9", "E (Pa)"},
    {"material.stiffness_scale", Type::real, "1", "E used = youngs_modulus x stiffness_scale"},
    {"material.poisson_ratio", Type::real, "0.2", "nu"},
    {"material.restitution", Type::real, "0.6", "e"},
    {"material.friction", Type::real, "0.0", "mu"},
    {"contact.tangential_damping", Type::boolean, "true", "LIGGGHTS tangential_damping"},
    {"contact.limit_force", Type::boolean, "false", "LIGGGHTS limitForce"},
    {"gravity", Type::real, "9.8", "g (m/s^2)"},
    {"vibration.amplitude", Type::real, "0.00023", "A (m)"},
    {"vibration.amplitude_d", Type::real, "0", "A in particle diameters; > 0 overrides vibration.amplitude (A = this x d)"},
    {"vibration.frequency", Type::real, "50", "f (Hz)"},
    {"vibration.periods", Type::integer, "1000", "P"},
    {"lid.enabled", Type::boolean, "true", "free lid on the top layer while vibrating and relaxing"},
    {"lid.pressure", Type::real, "3", "lid weight / cross-section (Pa)"},
    {"time.dt", Type::real, "0", "time step (s); 0: rayleigh_fraction x Rayleigh time"},
    {"time.rayleigh_fraction", Type::real, "0.2", "dt / T_R when time.dt = 0"},
    {"time.max_overlap_fraction", Type::real, "0.01", "reject runs whose estimated overlap exceeds this x d"},
    {"neighbour.skin", Type::real, "0.1", "Verlet skin in particle diameters"},
    {"insert.packing_fraction", Type::real, "0.3", "packing fraction of the random insertion column"},
    {"settle.terminal_velocity", Type::real, "0.3", "viscous damping while settling: g / v_term (m/s); 0: none"},
    {"settle.rms_velocity", Type::real, "0.002", "settled when the rms velocity is below this (m/s)"},
    {"settle.max_time", Type::real, "5", "settling time limit (s)"},
    {"relax.rms_velocity", Type::real, "0.002", "relaxed when the rms velocity is below this (m/s)"},
    {"relax.max_time", Type::real, "2", "relaxation time limit (s)"},
    {"output.every_periods", Type::integer, "10", "frame interval (periods), taken at phase 0"},
    {"checkpoint.every_periods", Type::integer, "50", "checkpoint interval (periods)"},
    {"until_f6", Type::real, "-1", "stop vibrating when F6 >= this (checked every period); < 0: off"},
    {"seed", Type::integer, "1", "random seed of the insertion"},
    {"threads", Type::integer, "1", "OpenMP threads"},
};

const Key* find_key(const std::string& name) {
  for (const auto& k : kKeys)
    if (name == k.name) return &k;
  return nullptr;
}

bool parse_double(const std::string& s, double& out) {
  if (s.empty()) return false;
  char* end = nullptr;
  errno = 0;
  out = std::strtod(s.c_str(), &end);
  return end && *end == '\0' && errno == 0 && std::isfinite(out);
}
bool parse_int(const std::string& s, long long& out) {
  if (s.empty()) return false;
  char* end = nullptr;
  errno = 0;
  out = std::strtoll(s.c_str(), &end, 10);
  if (end && *end == '\0' && errno == 0) return true;
  double d;  // accept 5e3 and 5000.0 when integral
  if (parse_double(s, d) && std::floor(d) == d && std::fabs(d) < 9e15) {
    out = static_cast<long long>(d);
    return true;
  }
  return false;
}
bool parse_bool(const std::string& s, bool& out) {
  if (s == "true" || s == "1" || s == "on" || s == "yes") return out = true, true;
  if (s == "false" || s == "0" || s == "off" || s == "no") return out = false, true;
  return false;
}

struct Preset {
  const char* name;
  double diameter, height;
};
const Preset kPresets[] = {{"D30", 0.030, 0.075}, {"D40", 0.040, 0.060}, {"D50", 0.050, 0.025}, {"D60", 0.060, 0.019}};
}  // namespace

Config::Config() {
  for (const auto& k : kKeys) values_[k.name] = k.def;
}

std::vector<std::string> Config::known_keys() {
  std::vector<std::string> v;
  for (const auto& k : kKeys) v.push_back(k.name);
  return v;
}

void Config::apply_preset(const std::string& name) {
  for (const auto& p : kPresets)
    if (name == p.name) {
      values_["preset"] = p.name;
      std::ostringstream d, h;
      d.precision(17);
      h.precision(17);
      d << p.diameter;
      h << p.height;
      values_["container.diameter"] = d.str();
      values_["container.height"] = h.str();
      return;
    }
  throw UsageError("unknown preset '" + name + "' (known: D30, D40, D50, D60)");
}

void Config::set_value(const std::string& key, const std::string& value, const std::string& source) {
  auto fail = [&](const std::string& problem) {
    if (source.empty()) throw UsageError("--set " + key + ": " + problem);
    throw InputError(source, key + ": " + problem);
  };
  const Key* k = find_key(key);
  if (!k) fail("unknown key (see docs/demsim.md for the list)");
  double d;
  long long i;
  bool b;
  switch (k->type) {
    case Type::real:
      if (!parse_double(value, d)) fail("'" + value + "' is not a finite number");
      break;
    case Type::integer:
      if (!parse_int(value, i)) fail("'" + value + "' is not an integer");
      break;
    case Type::boolean:
      if (!parse_bool(value, b)) fail("'" + value + "' is not true/false");
      break;
    case Type::text:
      break;
  }
  if (key == "preset") {
    try {
      apply_preset(value);
    } catch (const UsageError& e) {
      fail(e.what());
    }
    return;
  }
  values_[key] = value;
}

void Config::set(const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) throw UsageError("--set expects key=value, got '" + assignment + "'");
  set_value(assignment.substr(0, eq), assignment.substr(eq + 1), "");
}

namespace {
void flatten(const toml::table& t, const std::string& prefix, std::vector<std::pair<std::string, std::string>>& out,
             const std::string& path) {
  for (const auto& [k, node] : t) {
    const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (const auto* sub = node.as_table()) {
      flatten(*sub, key, out, path);
    } else if (const auto* v = node.as_floating_point()) {
      std::ostringstream s;
      s.precision(17);
      s << v->get();
      out.emplace_back(key, s.str());
    } else if (const auto* v = node.as_integer()) {
      out.emplace_back(key, std::to_string(v->get()));
    } else if (const auto* v = node.as_boolean()) {
      out.emplace_back(key, v->get() ? "true" : "false");
    } else if (const auto* v = node.as_string()) {
      out.emplace_back(key, v->get());
    } else {
      throw InputError(path, key + ": unsupported value type (arrays and dates are not parameters)");
    }
  }
}
}  // namespace

toml::table read_toml_file(const std::string& path) {
  try {
    return toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    std::ostringstream s;
    s << e.description() << " (line " << e.source().begin.line << ")";
    throw InputError(path, s.str());
  }
}

void Config::load_toml(const std::string& path, const std::string& section) {
  const toml::table tbl = read_toml_file(path);
  std::vector<std::pair<std::string, std::string>> kv;
  if (section.empty()) {
    flatten(tbl, "", kv, path);
  } else if (const auto* sub = tbl[section].as_table()) {
    flatten(*sub, "", kv, path);
  } else if (tbl.contains(section)) {
    throw InputError(path, "[" + section + "] must be a table of protocol keys");
  }
  // The preset first, so that explicit keys of the file override it.
  for (const auto& [k, v] : kv)
    if (k == "preset") set_value(k, v, path);
  for (const auto& [k, v] : kv)
    if (k != "preset") set_value(k, v, path);
}

double Config::get_double(const std::string& key) const {
  double d = 0;
  if (!parse_double(get_string(key), d)) throw UsageError(key + ": not a number");
  if (!std::isfinite(d)) throw UsageError(key + ": not a finite number (" + get_string(key) + ")");
  return d;
}
long long Config::get_int(const std::string& key) const {
  long long i = 0;
  if (!parse_int(get_string(key), i)) throw UsageError(key + ": not an integer");
  return i;
}
bool Config::get_bool(const std::string& key) const {
  bool b = false;
  if (!parse_bool(get_string(key), b)) throw UsageError(key + ": not a boolean");
  return b;
}
std::string Config::get_string(const std::string& key) const {
  const auto it = values_.find(key);
  if (it == values_.end()) throw Error("internal: unknown configuration key " + key);
  return it->second;
}

}  // namespace gx::sim
