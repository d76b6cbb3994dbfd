// Extended XYZ reader (formats.hpp: read_extxyz). Format: line 1 N; line 2 key=value pairs
// (values may be "quoted"): Lattice="ax ay az bx by bz cx cy cz" (rows = cell vectors),
// Origin="x y z", pbc="T T F", Properties=name:type:count:..., global diameter=/radius=, time=,
// step=; then N atom lines. Several frames may follow each other.
// Only orthogonal (diagonal) lattices are supported: the metrics use an axis-aligned Box.
#include <algorithm>
#include <array>
#include <cctype>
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

using text::to_lower;

struct Property {
  std::string name;      // lower case, for matching
  std::string original;  // as written, for field names
  char type = 'R';   // S R I L
  int count = 1;
  int column = 0;    // first column
};

// key=value pairs of the comment line; keys lower case; bare words map to "T".
std::map<std::string, std::string> parse_comment(const std::string& line, const std::string& where,
                                                 const std::string& path) {
  std::map<std::string, std::string> kv;
  std::size_t i = 0;
  const std::size_t n = line.size();
  auto skip_ws = [&] {
    while (i < n && (line[i] == ' ' || line[i] == '\t')) ++i;
  };
  auto read_token = [&](bool stop_at_eq) {
    std::string tok;
    if (i < n && (line[i] == '"' || line[i] == '\'')) {
      char q = line[i++];
      std::size_t end = line.find(q, i);
      if (end == std::string::npos) throw InputError(path, where + "unterminated quote in the comment line");
      tok = line.substr(i, end - i);
      i = end + 1;
      return tok;
    }
    while (i < n && line[i] != ' ' && line[i] != '\t' && !(stop_at_eq && line[i] == '=')) tok += line[i++];
    return tok;
  };
  for (;;) {
    skip_ws();
    if (i >= n) break;
    std::string key = read_token(true);
    skip_ws();
    if (i < n && line[i] == '=') {
      ++i;
      skip_ws();
      kv[to_lower(key)] = read_token(false);
    } else {
      kv[to_lower(key)] = "T";
    }
  }
  return kv;
}

std::vector<double> parse_numbers(const std::string& text, std::size_t expected, const std::string& key,
                                  const std::string& where, const std::string& path) {
  std::vector<double> out;
  for (auto tok : text::split_ws(text)) {
    double v;
    if (!text::parse_double(tok, v))
      throw InputError(path, where + key + " holds a non-number '" + std::string(tok) + "'");
    out.push_back(v);
  }
  if (out.size() != expected)
    throw InputError(path, where + key + " must hold " + std::to_string(expected) + " numbers, found " +
                               std::to_string(out.size()));
  return out;
}

bool parse_bool(std::string_view tok, bool& value) {
  std::string t = to_lower(tok);
  if (t == "t" || t == "true" || t == "1") return value = true, true;
  if (t == "f" || t == "false" || t == "0") return value = false, true;
  return false;
}

std::vector<Property> parse_properties(const std::string& spec, const std::string& where, const std::string& path) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  for (;;) {
    std::size_t pos = spec.find(':', start);
    parts.push_back(spec.substr(start, pos == std::string::npos ? std::string::npos : pos - start));
    if (pos == std::string::npos) break;
    start = pos + 1;
  }
  if (parts.size() % 3 != 0)
    throw InputError(path, where + "Properties must be name:type:count triplets, got '" + spec + "'");
  std::vector<Property> props;
  int column = 0;
  for (std::size_t k = 0; k < parts.size(); k += 3) {
    Property p;
    p.name = to_lower(parts[k]);
    p.original = parts[k];
    std::string type = to_lower(parts[k + 1]);
    int64_t count = 0;
    if (type.size() != 1 || std::string("sril").find(type[0]) == std::string::npos)
      throw InputError(path, where + "Properties: unknown type '" + parts[k + 1] + "' of '" + parts[k] + "'");
    if (!text::parse_int64(parts[k + 2], count) || count < 1 || count > 1000)
      throw InputError(path, where + "Properties: bad count '" + parts[k + 2] + "' of '" + parts[k] + "'");
    p.type = static_cast<char>(std::toupper(type[0]));
    p.count = static_cast<int>(count);
    p.column = column;
    column += p.count;
    props.push_back(p);
  }
  return props;
}

const Property* find_prop(const std::vector<Property>& props, std::initializer_list<const char*> names) {
  for (const char* n : names)
    for (const auto& p : props)
      if (p.name == n) return &p;
  return nullptr;
}

}  // namespace

Trajectory read_extxyz(const std::string& path, const ReadOptions& options) {
  const double scale = metres_per_unit(options.length_unit);
  text::LineReader in(path);
  const Provenance prov = detail::input_provenance(path);
  Trajectory traj;
  std::string line;
  while (in.next(line)) {
    if (text::trim(line).empty()) continue;  // blank lines between/after frames
    const std::size_t frame_index = traj.frames.size();
    const std::string where = "frame " + std::to_string(frame_index) + " (line " + std::to_string(in.line_number()) + "): ";
    int64_t n = 0;
    if (!text::parse_int64(text::trim(line), n) || n < 0)
      throw InputError(path, where + "expected the number of atoms, found '" + std::string(text::trim(line)).substr(0, 40) + "'");
    if (n == 0) throw InputError(path, where + "the frame holds no atoms");
    if (!in.next(line)) throw InputError(path, where + "truncated: the comment line is missing");
    auto kv = parse_comment(line, where, path);

    Packing p;
    p.length_unit = options.length_unit;
    p.provenance = prov;
    p.step = static_cast<int64_t>(frame_index);
    if (auto it = kv.find("step"); it != kv.end()) {
      if (!text::parse_int64(it->second, p.step)) throw InputError(path, where + "step is not an integer");
    } else if (auto it2 = kv.find("timestep"); it2 != kv.end()) {
      if (!text::parse_int64(it2->second, p.step)) throw InputError(path, where + "Timestep is not an integer");
    }
    if (auto it = kv.find("time"); it != kv.end())
      if (!text::parse_double(it->second, p.time)) throw InputError(path, where + "time is not a number");

    // Cell and periodicity.
    std::array<bool, 3> pbc{false, false, false};
    const bool has_lattice = kv.count("lattice") > 0;
    if (has_lattice) pbc = {true, true, true};  // extended XYZ default when a Lattice is given
    if (auto it = kv.find("pbc"); it != kv.end()) {
      auto toks = text::split_ws(it->second);
      if (toks.size() != 3) throw InputError(path, where + "pbc must hold 3 flags, got '" + it->second + "'");
      for (int a = 0; a < 3; ++a)
        if (!parse_bool(toks[a], pbc[a])) throw InputError(path, where + "pbc flag '" + std::string(toks[a]) + "' is not T or F");
    }
    if (has_lattice) {
      auto L = parse_numbers(kv["lattice"], 9, "Lattice", where, path);
      double dmax = std::max({std::abs(L[0]), std::abs(L[4]), std::abs(L[8])});
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c)
          if (r != c && !(std::abs(L[3 * r + c]) <= 1e-12 * dmax))
            throw InputError(path, where + "non-orthogonal Lattice (off-diagonal element " + text::format_double(L[3 * r + c]) +
                                       "): triclinic cells are unsupported, only diagonal lattices");
      Vec3 origin = Vec3::Zero();
      if (kv.count("origin")) {
        auto o = parse_numbers(kv["origin"], 3, "Origin", where, path);
        origin = Vec3(o[0], o[1], o[2]);
      }
      Vec3 diag(L[0], L[4], L[8]);
      for (int a = 0; a < 3; ++a)
        if (!(diag[a] > 0 && std::isfinite(diag[a])))
          throw InputError(path, where + "Lattice edge " + text::format_double(diag[a]) + " is not > 0");
      p.container = Container::make_box(origin * scale, (origin + diag) * scale, pbc);
    } else if (pbc[0] || pbc[1] || pbc[2]) {
      throw InputError(path, where + "pbc has periodic axes but no Lattice gives the cell");
    }

    auto props = parse_properties(kv.count("properties") ? kv["properties"] : "species:S:1:pos:R:3", where, path);
    int ncols = 0;
    for (const auto& pr : props) ncols = std::max(ncols, pr.column + pr.count);
    const Property* pos = find_prop(props, {"pos", "positions"});
    if (!pos || pos->count != 3 || pos->type != 'R') throw InputError(path, where + "Properties has no pos:R:3 column");
    const Property* vel = find_prop(props, {"velo", "vel", "velocities"});
    if (vel && (vel->count != 3 || vel->type != 'R')) throw InputError(path, where + "velocity property must be R:3");
    const Property* idp = find_prop(props, {"id"});
    if (idp && (idp->count != 1 || idp->type != 'I')) throw InputError(path, where + "id property must be I:1");
    const Property* rad = find_prop(props, {"radius", "radii"});
    const Property* dia = find_prop(props, {"diameter", "diam"});
    const Property* radius_prop = rad ? rad : dia;
    if (radius_prop && (radius_prop->count != 1 || radius_prop->type != 'R'))
      throw InputError(path, where + radius_prop->name + " property must be R:1");
    const double radius_factor = rad ? 1.0 : 0.5;
    double global_radius = 0;
    if (!radius_prop) {
      double v = 0;
      if (auto it = kv.find("radius"); it != kv.end()) {
        if (!text::parse_double(it->second, v)) throw InputError(path, where + "radius is not a number");
        global_radius = v * scale;
      } else if (auto it2 = kv.find("diameter"); it2 != kv.end()) {
        if (!text::parse_double(it2->second, v)) throw InputError(path, where + "diameter is not a number");
        global_radius = 0.5 * v * scale;
      } else if (options.default_radius > 0) {
        global_radius = detail::default_radius_m(options);
      } else {
        throw InputError(path, where + "no radius: neither a radius/diameter property nor a global radius=/diameter= "
                                       "(give a default radius, e.g. --radius)");
      }
    }
    const Property* flags = find_prop(props, {"flags"});
    if (flags && (flags->count != 1 || flags->type != 'I')) flags = nullptr;
    std::vector<const Property*> extra;
    for (const auto& pr : props) {
      if (&pr == pos || &pr == vel || &pr == idp || &pr == radius_prop || &pr == flags) continue;
      if (pr.name == "radius" || pr.name == "radii" || pr.name == "diameter" || pr.name == "diam") continue;
      if (pr.count == 1 && (pr.type == 'R' || pr.type == 'I')) extra.push_back(&pr);
    }

    // Every atom line holds ncols numbers of at least 2 bytes each ("0 "): a larger count is a
    // truncated or corrupt file, refused before allocating for it.
    if (static_cast<std::uintmax_t>(n) > in.file_size() / (2u * static_cast<unsigned>(ncols)))
      throw InputError(path, where + "truncated: " + std::to_string(n) + " atoms declared, more than the file holds");
    const std::size_t N = static_cast<std::size_t>(n);
    p.position.resize(N);
    p.radius.resize(N);
    p.id.resize(N);
    if (vel) p.velocity.resize(N);
    if (flags) p.flags.resize(N);
    for (const Property* e : extra) {
      if (e->type == 'R') p.fields[e->original].resize(N);
      else p.int_fields[e->original].resize(N);
    }
    for (std::size_t i = 0; i < N; ++i) {
      if (!in.next(line))
        throw InputError(path, where + "truncated: " + std::to_string(N) + " atoms declared, the file ends after " +
                                   std::to_string(i));
      auto tok = text::split_ws(line);
      if (tok.size() != static_cast<std::size_t>(ncols))
        throw InputError(path, "line " + std::to_string(in.line_number()) + ": expected " + std::to_string(ncols) +
                                   " columns, found " + std::to_string(tok.size()));
      auto num = [&](int col) {
        double v;
        if (!text::parse_double(tok[static_cast<std::size_t>(col)], v))
          throw InputError(path, "line " + std::to_string(in.line_number()) + ": column " + std::to_string(col + 1) +
                                     " is not a number: '" + std::string(tok[static_cast<std::size_t>(col)]) + "'");
        return v;
      };
      auto integer = [&](int col) {
        int64_t v;
        if (!text::parse_int64(tok[static_cast<std::size_t>(col)], v))
          throw InputError(path, "line " + std::to_string(in.line_number()) + ": column " + std::to_string(col + 1) +
                                     " is not an integer: '" + std::string(tok[static_cast<std::size_t>(col)]) + "'");
        return v;
      };
      p.position[i] = Vec3(num(pos->column), num(pos->column + 1), num(pos->column + 2)) * scale;
      if (vel) p.velocity[i] = Vec3(num(vel->column), num(vel->column + 1), num(vel->column + 2)) * scale;
      p.id[i] = idp ? integer(idp->column) : static_cast<int64_t>(i);
      p.radius[i] = radius_prop ? num(radius_prop->column) * radius_factor * scale : global_radius;
      if (flags) p.flags[i] = static_cast<uint32_t>(integer(flags->column));
      for (const Property* e : extra) {
        if (e->type == 'R') {
          p.fields[e->original][i] = num(e->column);
        } else {
          int64_t v = integer(e->column);
          if (v < std::numeric_limits<int32_t>::min() || v > std::numeric_limits<int32_t>::max())
            throw InputError(path, "line " + std::to_string(in.line_number()) + ": " + e->name + " out of int32 range");
          p.int_fields[e->original][i] = static_cast<int32_t>(v);
        }
      }
    }
    // One layout for the whole trajectory: the same velocities and fields in every frame.
    if (!traj.frames.empty()) {
      const Packing& f0 = traj.frames.front();
      auto same_keys = [](const auto& a, const auto& b) {
        if (a.size() != b.size()) return false;
        for (auto ia = a.begin(), ib = b.begin(); ia != a.end(); ++ia, ++ib)
          if (ia->first != ib->first) return false;
        return true;
      };
      if (f0.has_velocity() != p.has_velocity() || f0.flags.empty() != p.flags.empty() ||
          !same_keys(f0.fields, p.fields) || !same_keys(f0.int_fields, p.int_fields))
        throw InputError(path, where + "the Properties columns differ from those of frame 0");
    }
    traj.frames.push_back(std::move(p));
  }
  if (traj.frames.empty()) throw InputError(path, "empty file: no extended XYZ frame");
  detail::finish_trajectory(traj, options, path);
  return traj;
}

}  // namespace gx
