// CSV of sphere centres (formats.hpp: read_centres_csv, write_centres_csv). A header line names
// the columns (case-insensitive): x,y,z required; r/radius or d/diameter; optional id (else the
// 0-based row index), vx,vy,vz, flags; every other column becomes a field (integer columns
// int_fields). Lines starting with '#' before the header are comments. Lengths are in
// ReadOptions::length_unit and converted to metres.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "gx/errors.hpp"
#include "gx/formats.hpp"
#include "gx/reader_common.hpp"
#include "gx/text_scan.hpp"

namespace gx {
namespace {

std::string unquote(std::string_view s) {
  if (s.size() >= 2 && ((s.front() == '"' && s.back() == '"') || (s.front() == '\'' && s.back() == '\'')))
    s = s.substr(1, s.size() - 2);
  return std::string(text::trim(s));
}

}  // namespace

Trajectory read_centres_csv(const std::string& path, const ReadOptions& options) {
  const double scale = metres_per_unit(options.length_unit);
  const double default_r = detail::default_radius_m(options);
  text::LineReader in(path);
  std::string line;
  bool have_header = false;
  while (in.next(line)) {
    std::string_view t = text::trim(line);
    if (t.empty() || t.front() == '#') continue;
    have_header = true;
    break;
  }
  if (!have_header) throw InputError(path, "empty file: no CSV header");
  std::vector<std::string> names, lower;
  for (auto c : text::split_delim(line, ',')) {
    names.push_back(unquote(c));
    lower.push_back(text::to_lower(names.back()));
  }
  {
    bool numeric = true;
    for (const auto& n : names) {
      double v;
      numeric = numeric && text::parse_double(n, v);
    }
    if (numeric)
      throw InputError(path, "line " + std::to_string(in.line_number()) +
                                 ": no header: the first line must name the columns (x,y,z,r,...)");
  }
  std::map<std::string, int> col;
  for (std::size_t k = 0; k < lower.size(); ++k) {
    if (lower[k].empty()) throw InputError(path, "header: column " + std::to_string(k + 1) + " has no name");
    if (col.count(lower[k])) throw InputError(path, "header: column '" + names[k] + "' appears twice");
    col[lower[k]] = static_cast<int>(k);
  }
  auto find = [&](std::initializer_list<const char*> ns) {
    for (const char* n : ns)
      if (col.count(n)) return col[n];
    return -1;
  };
  int xc = find({"x"}), yc = find({"y"}), zc = find({"z"});
  for (auto [c, n] : {std::pair{xc, "x"}, std::pair{yc, "y"}, std::pair{zc, "z"}})
    if (c < 0) throw InputError(path, std::string("missing column ") + n + " (the header needs x,y,z)");
  int rc = find({"r", "radius"});
  double rfac = 1.0;
  if (rc < 0) {
    rc = find({"d", "diameter"});
    rfac = 0.5;
  }
  if (rc < 0 && !(default_r > 0))
    throw InputError(path, "missing column r (or radius, d, diameter), and no default radius was given");
  int idc = find({"id"});
  int vxc = find({"vx"}), vyc = find({"vy"}), vzc = find({"vz"});
  const bool has_v = vxc >= 0 && vyc >= 0 && vzc >= 0;
  if (!has_v && (vxc >= 0 || vyc >= 0 || vzc >= 0))
    throw InputError(path, "velocity columns vx,vy,vz must come together");
  int fc = find({"flags"});
  // Every column with a known meaning (also an unused alias such as radius beside r) is not a field.
  static const char* known[] = {"x", "y", "z", "r", "radius", "d", "diameter", "id", "vx", "vy", "vz", "flags"};
  std::vector<int> extra;
  for (int k = 0; k < static_cast<int>(names.size()); ++k)
    if (std::none_of(std::begin(known), std::end(known), [&](const char* n) { return lower[static_cast<std::size_t>(k)] == n; }))
      extra.push_back(k);
  std::vector<std::vector<double>> extra_values(extra.size());
  std::vector<bool> extra_int(extra.size(), true);

  Packing p;
  p.length_unit = options.length_unit;
  p.provenance = detail::input_provenance(path);
  while (in.next(line)) {
    std::string_view t = text::trim(line);
    if (t.empty()) continue;
    auto tok = text::split_delim(t, ',');
    const std::string where = "line " + std::to_string(in.line_number()) + ": ";
    if (tok.size() != names.size())
      throw InputError(path, where + "expected " + std::to_string(names.size()) + " values, found " + std::to_string(tok.size()));
    auto num = [&](int c) {
      double v;
      if (!text::parse_double(tok[static_cast<std::size_t>(c)], v))
        throw InputError(path, where + "column " + names[static_cast<std::size_t>(c)] + " is not a number: '" +
                                   std::string(tok[static_cast<std::size_t>(c)]) + "'");
      return v;
    };
    auto integer = [&](int c) {
      int64_t v;
      if (!text::parse_int64(tok[static_cast<std::size_t>(c)], v))
        throw InputError(path, where + "column " + names[static_cast<std::size_t>(c)] + " is not an integer: '" +
                                   std::string(tok[static_cast<std::size_t>(c)]) + "'");
      return v;
    };
    const std::size_t row = p.position.size();
    p.position.push_back(Vec3(num(xc), num(yc), num(zc)) * scale);
    p.radius.push_back(rc >= 0 ? num(rc) * rfac * scale : default_r);
    p.id.push_back(idc >= 0 ? integer(idc) : static_cast<int64_t>(row));
    if (has_v) p.velocity.push_back(Vec3(num(vxc), num(vyc), num(vzc)) * scale);
    if (fc >= 0) {
      int64_t f = integer(fc);
      if (f < 0 || f > std::numeric_limits<uint32_t>::max()) throw InputError(path, where + "flags out of range");
      p.flags.push_back(static_cast<uint32_t>(f));
    }
    for (std::size_t e = 0; e < extra.size(); ++e) {
      extra_values[e].push_back(num(extra[e]));
      if (extra_int[e] && !text::is_integer_literal(tok[static_cast<std::size_t>(extra[e])])) extra_int[e] = false;
    }
  }
  if (p.position.empty()) throw InputError(path, "no particles: the file has a header but no rows");
  for (std::size_t e = 0; e < extra.size(); ++e) {
    const std::string& name = names[static_cast<std::size_t>(extra[e])];
    bool as_int = extra_int[e];
    for (double v : extra_values[e])
      if (v < std::numeric_limits<int32_t>::min() || v > std::numeric_limits<int32_t>::max()) as_int = false;
    if (as_int) {
      std::vector<int32_t> iv(extra_values[e].begin(), extra_values[e].end());
      p.int_fields[name] = std::move(iv);
    } else {
      p.fields[name] = std::move(extra_values[e]);
    }
  }
  Trajectory traj;
  traj.frames.push_back(std::move(p));
  detail::finish_trajectory(traj, options, path);
  return traj;
}

void write_centres_csv(const std::string& path, const Packing& frame, double unit_scale) {
  if (!(unit_scale > 0 && std::isfinite(unit_scale)))
    throw UsageError("write_centres_csv: unit scale must be > 0");
  const std::size_t n = frame.size();
  if (frame.radius.size() != n || frame.id.size() != n)
    throw Error("write_centres_csv: radius/id sizes differ from N (" + path + ")");
  auto check_name = [&](const std::string& name) {
    static const char* reserved[] = {"id", "x", "y", "z", "r", "radius", "d", "diameter", "vx", "vy", "vz", "flags"};
    std::string l = text::to_lower(name);
    for (const char* r : reserved)
      if (l == r) throw Error("write_centres_csv: field name '" + name + "' clashes with a CSV column");
    if (name.empty() || name.find_first_of(",\"'\n\r") != std::string::npos || text::trim(name) != name)
      throw Error("write_centres_csv: field name '" + name + "' cannot be a CSV column");
  };
  for (const auto& [name, v] : frame.fields) {
    check_name(name);
    if (v.size() != n) throw Error("write_centres_csv: field " + name + " has the wrong size");
  }
  for (const auto& [name, v] : frame.int_fields) {
    check_name(name);
    if (v.size() != n) throw Error("write_centres_csv: field " + name + " has the wrong size");
  }
  const bool with_v = frame.velocity.size() == n && n > 0;
  const bool with_flags = frame.flags.size() == n && n > 0;
  using text::format_double;
  text::TextOut out(path);
  std::string s = "id,x,y,z,r";
  if (with_v) s += ",vx,vy,vz";
  if (with_flags) s += ",flags";
  for (const auto& [name, v] : frame.fields) s += "," + name;
  for (const auto& [name, v] : frame.int_fields) s += "," + name;
  s += "\n";
  out << s;
  for (std::size_t i = 0; i < n; ++i) {
    s = std::to_string(frame.id[i]);
    for (int a = 0; a < 3; ++a) s += "," + format_double(frame.position[i][a] / unit_scale);
    s += "," + format_double(frame.radius[i] / unit_scale);
    if (with_v)
      for (int a = 0; a < 3; ++a) s += "," + format_double(frame.velocity[i][a] / unit_scale);
    if (with_flags) s += "," + std::to_string(frame.flags[i]);
    for (const auto& [name, v] : frame.fields) s += "," + format_double(v[i]);
    for (const auto& [name, v] : frame.int_fields) s += "," + std::to_string(v[i]);
    s += "\n";
    out << s;
  }
  out.commit();
}

}  // namespace gx
