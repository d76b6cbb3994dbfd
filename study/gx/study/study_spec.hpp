// A study file (docs/study.md): a base protocol (any demsim key, docs/demsim.md) and axes whose
// values multiply into runs, as the seed paper's matrix of four geometries x two amplitudes x three
// frictions. Expanding it gives every run's full demsim configuration and the settled bed it
// starts from, each named by a hash of its full protocol, so that a changed axis value adds new
// runs and never redoes finished ones.
//
// Shared initial states (paper Fig. 8: "the initial state was kept identical for both the
// frictionless and frictional scenarios"): with shared_initial_state (default) a run starts from
// the bed settled with its own values of every key except the vibration-stage keys
// (is_vibration_stage_key: vibration.*, material.friction, material.restitution, lid.*, relax.*,
// output.*, checkpoint.*, until_f6, contact.*), which take their base values while settling. So
// every amplitude and friction of one geometry and seed start from one bed, and a stiffness or
// seed axis gives each value its own bed. [study] vibration_stage_keys adds keys to that list
// (e.g. material.stiffness_scale: soft runs from a bed settled at the base stiffness). Without
// shared_initial_state every run settles its own bed.
#pragma once
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace gx::study {

using KeyValues = std::map<std::string, std::string>;

struct Axis {
  std::string key;                  // a demsim key ("preset", "material.friction", ...)
  std::vector<std::string> values;  // as text, numbers in their shortest round-trip form
};

struct BedSpec {
  std::string hash;   // 12 hex digits of the bed's configuration
  KeyValues config;   // the settling run (vibration.periods = 0)
};

struct RunSpec {
  std::string hash;      // 12 hex digits of the configuration and the bed
  std::string bed_hash;
  std::vector<std::pair<std::string, std::string>> axes;  // this run's value of each axis, in axis order
  KeyValues config;      // the effective demsim configuration of the vibration run
  std::string label() const;  // "friction=0 preset=D30 seed=1 amplitude_d=0.1" (axes in key order)
  std::string axis_value(const std::string& key) const;  // "" when key is not an axis
};

// Which axes the report lays out (docs/study.md "Report"); "" when the study has no such axis.
struct ReportSpec {
  std::string geometry_axis;   // rows of Figs. 1-7 (default: preset, a container key, particles.count,
                               // else the first axis that is not amplitude, friction or seed)
  std::string amplitude_axis;  // the two amplitudes (default: vibration.amplitude_d or .amplitude)
  std::string friction_axis;   // Fig. 8's lines (default: material.friction)
  std::vector<double> periods;            // columns of Figs. 2 and 5 (default: 6 evenly spaced)
  std::vector<std::string> fig5_values;   // geometries of Fig. 5 (default: first and last)
};

struct StudySpec {
  std::string path, name;
  bool shared_initial_state = true;
  std::vector<std::string> extra_vibration_keys;  // [study] vibration_stage_keys: more keys settled at base values
  KeyValues base;  // the base configuration (defaults + [base] + --set)
  std::vector<Axis> axes;
  ReportSpec report;
  std::vector<BedSpec> beds;  // distinct beds, in the order runs first need them
  std::vector<RunSpec> runs;  // the product of the axes, the first axis varying slowest
};

// Reads and expands a study file; `sets` ("key=value") override [base]. InputError(path, ...) for
// syntax errors, unknown keys, bad values, empty or duplicate axis values, a preset axis together
// with an explicit container size in [base]; UsageError for a bad --set.
StudySpec load_study(const std::string& path, const std::vector<std::string>& sets = {});

bool is_vibration_stage_key(const std::string& key);
// 12 hex digits of SHA-256 over "key=value\n" of every key in order (numbers canonical), then salt.
std::string config_hash(const KeyValues& config, const std::string& salt = "");
// The shortest text that reads back as the same double (0.1, not 0.10000000000000001).
std::string shortest_number(double v);
// A configuration as a demsim protocol file (dotted keys; text values quoted).
std::string protocol_toml(const KeyValues& config, const std::string& comment);

}  // namespace gx::study
