// The run configuration: a flat "section.key" -> value-text map with typed getters, filled from
// the defaults (Table 1, D30), a preset, a TOML protocol file and `--set key=value` overrides, in
// that order. Every key is known in advance: unknown keys or malformed values are rejected
// (TOML file: gx::InputError, exit 3; --set: gx::UsageError, exit 2). The same map is stored in
// sim.h5 (Trajectory::parameters) and in checkpoints. Lengths in m, SI throughout.
#pragma once
#include <map>
#include <string>
#include <vector>

namespace gx::sim {

class Config {
 public:
  Config();  // defaults: Table 1 with preset D30
  // Table 1 presets D30, D40, D50, D60 (container diameter and height); UsageError otherwise.
  void apply_preset(const std::string& name);
  // Reads a TOML file (or only its table `section`, e.g. a study file's [base]); InputError(path,
  // problem) for syntax errors, unknown keys, bad values. A missing section adds nothing.
  void load_toml(const std::string& path, const std::string& section = "");
  // "key=value"; UsageError for unknown keys or bad values.
  void set(const std::string& assignment);
  void set_value(const std::string& key, const std::string& value, const std::string& source);

  double get_double(const std::string& key) const;
  long long get_int(const std::string& key) const;
  bool get_bool(const std::string& key) const;
  std::string get_string(const std::string& key) const;
  const std::map<std::string, std::string>& values() const { return values_; }
  // Every key of v over the defaults (a checkpoint of an older version lacks the newer keys).
  void set_all(const std::map<std::string, std::string>& v) {
    values_ = Config().values_;
    for (const auto& [k, x] : v) values_[k] = x;
  }
  static std::vector<std::string> known_keys();

 private:
  std::map<std::string, std::string> values_;
};

}  // namespace gx::sim
