// LAMMPS / LIGGGHTS text dumps (formats.hpp: read_lammps_dump, write_lammps_dump).
// A frame is a sequence of items: ITEM: TIMESTEP, [ITEM: TIME], [ITEM: UNITS], ITEM: NUMBER OF
// ATOMS, ITEM: BOX BOUNDS [xy xz yz] bx by bz (pp = periodic, f/s/m = not), ITEM: ATOMS columns.
// Columns by name: positions x y z > xu yu zu > xs ys zs > xsu ysu zsu (scaled ones unscaled with
// the bounds), radius or diameter, vx vy vz, id (rows sorted by id; 1..N when absent), flags; any
// other numeric column becomes a field (integer columns int_fields, e.g. type).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <map>
#include <numeric>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include "gx/errors.hpp"
#include "gx/formats.hpp"
#include "gx/reader_common.hpp"
#include "gx/text_scan.hpp"

namespace gx {
namespace {

namespace fs = std::filesystem;

struct Column {
  std::vector<double> values;
  bool all_integer = true;
};

// One frame as read, before the integer/real typing of the extra columns (decided over all frames).
struct RawFrame {
  Packing packing;
  std::map<std::string, Column> extra;  // column name as written -> values (sorted by id)
  std::set<std::string> columns;        // every column of ITEM: ATOMS
  std::string file;
};

const std::set<std::string>& reserved_columns() {
  static const std::set<std::string> r{"id", "x", "y", "z", "xu", "yu", "zu", "xs", "ys", "zs", "xsu", "ysu",
                                       "zsu", "radius", "diameter", "vx", "vy", "vz", "flags"};
  return r;
}

struct Header {
  bool has_step = false, has_n = false, has_box = false;
  int64_t step = 0;
  double time = 0;
  int64_t n = 0;
  Vec3 lo = Vec3::Zero(), hi = Vec3::Zero();
  std::array<bool, 3> periodic{false, false, false};
};

void read_box(text::LineReader& in, const std::string& item, Header& h) {
  const std::string& path = in.path();
  const std::string where = "line " + std::to_string(in.line_number()) + ": ";
  auto toks = text::split_ws(item);  // after "BOX BOUNDS"
  bool triclinic = false;
  std::vector<std::string> flags;
  for (auto t : toks) {
    std::string s = text::to_lower(t);
    if (s == "xy" || s == "xz" || s == "yz") {
      triclinic = true;
    } else if (s == "abc" || s == "origin") {
      throw InputError(path, where + "general triclinic boxes are unsupported (only orthogonal boxes)");
    } else {
      flags.push_back(s);
    }
  }
  if (!flags.empty() && flags.size() != 3)
    throw InputError(path, where + "BOX BOUNDS needs 3 boundary flags (e.g. pp pp ff), found " + std::to_string(flags.size()));
  for (int a = 0; a < 3; ++a) h.periodic[a] = !flags.empty() && flags[a] == "pp";
  std::string line;
  for (int a = 0; a < 3; ++a) {
    if (!in.next(line)) throw InputError(path, "truncated: the file ends inside BOX BOUNDS");
    auto v = text::split_ws(line);
    std::size_t need = triclinic ? 3 : 2;
    double lo, hi, tilt = 0;
    if (v.size() != need || !text::parse_double(v[0], lo) || !text::parse_double(v[1], hi) ||
        (triclinic && !text::parse_double(v[2], tilt)))
      throw InputError(path, "line " + std::to_string(in.line_number()) + ": expected " + std::to_string(need) +
                                 " numbers of BOX BOUNDS, found '" + line + "'");
    if (tilt != 0)
      throw InputError(path, "line " + std::to_string(in.line_number()) +
                                 ": triclinic box (non-zero tilt): only orthogonal boxes are supported");
    h.lo[a] = lo;
    h.hi[a] = hi;
  }
  h.has_box = true;
}

// Reads every frame of one dump file and appends them to `out`.
void read_dump_file(const std::string& path, const ReadOptions& options, std::vector<RawFrame>& out) {
  const double scale = metres_per_unit(options.length_unit);
  const double default_r = detail::default_radius_m(options);
  text::LineReader in(path);
  const Provenance prov = detail::input_provenance(path);
  Header h;
  std::string line;
  std::size_t frames_here = 0;
  bool pending = false;  // items read since the last ATOMS
  while (in.next(line)) {
    std::string_view t = text::trim(line);
    if (t.empty()) continue;
    const std::string where = "line " + std::to_string(in.line_number()) + ": ";
    if (t.substr(0, 5) != "ITEM:")
      throw InputError(path, where + "expected 'ITEM:', found '" + std::string(t.substr(0, 40)) + "'");
    std::string item(text::trim(t.substr(5)));
    pending = true;
    auto next_value = [&](const char* what) {
      if (!in.next(line)) throw InputError(path, std::string("truncated: the file ends after ITEM: ") + what);
      return std::string(text::trim(line));
    };
    if (item == "TIMESTEP") {
      std::string v = next_value("TIMESTEP");
      if (!text::parse_int64(v, h.step)) throw InputError(path, where + "TIMESTEP is not an integer: '" + v + "'");
      h.has_step = true;
    } else if (item == "TIME") {
      std::string v = next_value("TIME");
      if (!text::parse_double(v, h.time)) throw InputError(path, where + "TIME is not a number: '" + v + "'");
    } else if (item == "UNITS") {
      next_value("UNITS");
    } else if (item == "NUMBER OF ATOMS") {
      std::string v = next_value("NUMBER OF ATOMS");
      if (!text::parse_int64(v, h.n) || h.n < 0)
        throw InputError(path, where + "NUMBER OF ATOMS is not a count: '" + v + "'");
      h.has_n = true;
    } else if (item.rfind("BOX BOUNDS", 0) == 0) {
      read_box(in, item.substr(10), h);
    } else if (item.rfind("ATOMS", 0) == 0) {
      if (!h.has_step) throw InputError(path, where + "ITEM: ATOMS without a preceding ITEM: TIMESTEP");
      if (!h.has_n) throw InputError(path, where + "ITEM: ATOMS without a preceding ITEM: NUMBER OF ATOMS");
      if (h.n == 0) throw InputError(path, where + "step " + std::to_string(h.step) + " holds no atoms");
      const std::string step_txt = "step " + std::to_string(h.step) + ": ";
      std::vector<std::string> names;
      const std::string column_text = item.substr(5);  // split_ws returns views into it
      for (auto c : text::split_ws(column_text)) names.emplace_back(c);
      if (names.empty()) throw InputError(path, where + "ITEM: ATOMS names no columns");
      std::map<std::string, int> col;
      for (std::size_t k = 0; k < names.size(); ++k) {
        if (col.count(names[k])) throw InputError(path, where + "column '" + names[k] + "' appears twice");
        col[names[k]] = static_cast<int>(k);
      }
      auto has = [&](std::initializer_list<const char*> ns) {
        for (const char* n : ns)
          if (!col.count(n)) return false;
        return true;
      };
      int pos_kind = -1;  // 0 x, 1 xu, 2 xs, 3 xsu
      std::array<int, 3> pc{};
      const char* sets[4][3] = {{"x", "y", "z"}, {"xu", "yu", "zu"}, {"xs", "ys", "zs"}, {"xsu", "ysu", "zsu"}};
      for (int k = 0; k < 4 && pos_kind < 0; ++k)
        if (has({sets[k][0], sets[k][1], sets[k][2]})) {
          pos_kind = k;
          for (int a = 0; a < 3; ++a) pc[a] = col[sets[k][a]];
        }
      if (pos_kind < 0)
        throw InputError(path, where + "missing position columns: ITEM: ATOMS needs x y z (or xu yu zu, xs ys zs)");
      if (pos_kind >= 2 && !h.has_box)
        throw InputError(path, where + "scaled positions (xs ys zs) but no ITEM: BOX BOUNDS to unscale them");
      int rc = -1;
      double rfac = 1.0;
      if (col.count("radius")) {
        rc = col["radius"];
      } else if (col.count("diameter")) {
        rc = col["diameter"];
        rfac = 0.5;
      } else if (!(default_r > 0)) {
        throw InputError(path, where + "missing column radius (or diameter), and no default radius was given");
      }
      const bool has_v = has({"vx", "vy", "vz"});
      if (!has_v && (col.count("vx") || col.count("vy") || col.count("vz")))
        throw InputError(path, where + "velocity columns vx vy vz must come together");
      const int idc = col.count("id") ? col["id"] : -1;
      const int fc = col.count("flags") ? col["flags"] : -1;
      std::vector<int> extra_cols;
      for (std::size_t k = 0; k < names.size(); ++k)
        if (!reserved_columns().count(names[k])) extra_cols.push_back(static_cast<int>(k));

      // Every atom line holds one token of at least 2 bytes per column: a larger count is a
      // truncated or corrupt file, refused before allocating for it.
      if (static_cast<std::uintmax_t>(h.n) > in.file_size() / (2u * names.size()))
        throw InputError(path, step_txt + "truncated: " + std::to_string(h.n) + " atoms declared, more than the file holds");
      const std::size_t N = static_cast<std::size_t>(h.n);
      RawFrame rf;
      rf.file = path;
      rf.columns.insert(names.begin(), names.end());
      Packing& p = rf.packing;
      p.step = h.step;
      p.time = h.time;
      p.length_unit = options.length_unit;
      p.provenance = prov;
      if (h.has_box) p.container = Container::make_box(h.lo * scale, h.hi * scale, h.periodic);
      p.position.resize(N);
      p.radius.resize(N);
      p.id.resize(N);
      if (has_v) p.velocity.resize(N);
      if (fc >= 0) p.flags.resize(N);
      std::vector<Column*> extra_ptr;
      for (int k : extra_cols) {
        Column& c = rf.extra[names[static_cast<std::size_t>(k)]];
        c.values.resize(N);
        extra_ptr.push_back(&c);
      }
      const Vec3 edge = h.hi - h.lo;
      for (std::size_t i = 0; i < N; ++i) {
        if (!in.next(line))
          throw InputError(path, step_txt + "truncated: " + std::to_string(N) + " atoms declared, the file ends after " +
                                     std::to_string(i));
        auto tok = text::split_ws(line);
        if (!tok.empty() && tok[0] == "ITEM:")
          throw InputError(path, step_txt + "truncated: " + std::to_string(N) + " atoms declared, only " +
                                     std::to_string(i) + " atom lines before line " + std::to_string(in.line_number()));
        if (tok.size() != names.size())
          throw InputError(path, "line " + std::to_string(in.line_number()) + ": expected " + std::to_string(names.size()) +
                                     " columns, found " + std::to_string(tok.size()));
        auto num = [&](int c) {
          double v;
          if (!text::parse_double(tok[static_cast<std::size_t>(c)], v))
            throw InputError(path, "line " + std::to_string(in.line_number()) + ": column " + names[static_cast<std::size_t>(c)] +
                                       " is not a number: '" + std::string(tok[static_cast<std::size_t>(c)]) + "'");
          return v;
        };
        auto integer = [&](int c) {
          int64_t v;
          if (!text::parse_int64(tok[static_cast<std::size_t>(c)], v)) {
            // LAMMPS may print integer-valued per-atom quantities as reals ("3.0"): accept exact integers.
            double d = num(c);
            if (!(std::floor(d) == d && std::abs(d) < 9.0e15))
              throw InputError(path, "line " + std::to_string(in.line_number()) + ": column " + names[static_cast<std::size_t>(c)] +
                                         " is not an integer: '" + std::string(tok[static_cast<std::size_t>(c)]) + "'");
            v = static_cast<int64_t>(d);
          }
          return v;
        };
        Vec3 x(num(pc[0]), num(pc[1]), num(pc[2]));
        if (pos_kind >= 2) x = h.lo + x.cwiseProduct(edge);
        p.position[i] = x * scale;
        p.radius[i] = rc >= 0 ? num(rc) * rfac * scale : default_r;
        if (has_v) p.velocity[i] = Vec3(num(col["vx"]), num(col["vy"]), num(col["vz"])) * scale;
        p.id[i] = idc >= 0 ? integer(idc) : static_cast<int64_t>(i + 1);
        if (fc >= 0) {
          int64_t f = integer(fc);
          if (f < 0 || f > std::numeric_limits<uint32_t>::max())
            throw InputError(path, "line " + std::to_string(in.line_number()) + ": flags out of range");
          p.flags[i] = static_cast<uint32_t>(f);
        }
        for (std::size_t e = 0; e < extra_cols.size(); ++e) {
          std::string_view tk = tok[static_cast<std::size_t>(extra_cols[e])];
          extra_ptr[e]->values[i] = num(extra_cols[e]);
          if (extra_ptr[e]->all_integer && !text::is_integer_literal(tk)) extra_ptr[e]->all_integer = false;
        }
      }
      // Rows sorted by id: LAMMPS writes them in processor order.
      if (idc >= 0 && !std::is_sorted(p.id.begin(), p.id.end())) {
        std::vector<std::size_t> order(N);
        std::iota(order.begin(), order.end(), std::size_t{0});
        std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return p.id[a] < p.id[b]; });
        auto permute = [&](auto& v) {
          if (v.empty()) return;
          auto copy = v;
          for (std::size_t k = 0; k < N; ++k) v[k] = copy[order[k]];
        };
        permute(p.position);
        permute(p.radius);
        permute(p.id);
        permute(p.velocity);
        permute(p.flags);
        for (auto& [name, c] : rf.extra) permute(c.values);
      }
      try {
        validate_packing(p, path);
      } catch (const InputError& e) {
        throw InputError(path, step_txt + e.problem());
      }
      out.push_back(std::move(rf));
      ++frames_here;
      h = Header{};
      pending = false;
    } else {
      throw InputError(path, where + "unsupported item 'ITEM: " + item + "' (not a per-atom dump?)");
    }
  }
  if (pending) throw InputError(path, "truncated: the file ends before the ITEM: ATOMS of its last frame");
  if (frames_here == 0) throw InputError(path, "empty file: no dump frame");
}

bool is_pattern(const std::string& path) {
  if (path.find_first_of("*?%") == std::string::npos) return false;
  std::error_code ec;
  return !fs::exists(path, ec);
}

// Files matching a printf-like ("dump.%d", "dump.%08d") or glob ("dump.*") pattern in the file name.
std::vector<std::string> expand_pattern(const std::string& pattern) {
  fs::path p(pattern);
  std::string dir = p.parent_path().string();
  std::string name = p.filename().string();
  if (dir.find_first_of("*?%") != std::string::npos)
    throw InputError(pattern, "wildcards are allowed in the file name only, not in folders");
  std::string rx;
  for (std::size_t i = 0; i < name.size(); ++i) {
    char c = name[i];
    if (c == '*') {
      rx += ".*";
    } else if (c == '?') {
      rx += ".";
    } else if (c == '%') {
      std::size_t j = i + 1;
      while (j < name.size() && std::isdigit(static_cast<unsigned char>(name[j]))) ++j;
      while (j < name.size() && name[j] == 'l') ++j;
      if (j >= name.size() || (name[j] != 'd' && name[j] != 'u' && name[j] != 'i'))
        throw InputError(pattern, "unsupported printf conversion in the pattern (use %d or %0Nd)");
      rx += "[+-]?[0-9]+";
      i = j;
    } else {
      if (std::string("\\^$.|+()[]{}").find(c) != std::string::npos) rx += '\\';
      rx += c;
    }
  }
  std::regex re(rx);
  std::vector<std::string> files;
  std::error_code ec;
  fs::path d = dir.empty() ? fs::path(".") : fs::path(dir);
  for (fs::directory_iterator it(d, ec), end; !ec && it != end; it.increment(ec)) {
    if (!it->is_regular_file()) continue;
    std::string fn = it->path().filename().string();
    if (fn.find(".tmp.") != std::string::npos) continue;  // our own half-written temporaries
    if (std::regex_match(fn, re)) files.push_back(dir.empty() ? fn : (fs::path(dir) / fn).string());
  }
  if (ec) throw InputError(pattern, "cannot list folder " + d.string() + ": " + ec.message());
  if (files.empty()) throw InputError(pattern, "no file matches the pattern");
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace

std::vector<std::string> expand_file_pattern(const std::string& path_or_pattern) {
  return is_pattern(path_or_pattern) ? expand_pattern(path_or_pattern) : std::vector<std::string>{path_or_pattern};
}

Trajectory read_lammps_dump(const std::string& path_or_pattern, const ReadOptions& options) {
  if (is_pattern(path_or_pattern)) return read_lammps_dump_files(expand_pattern(path_or_pattern), options, path_or_pattern);
  return read_lammps_dump_files({path_or_pattern}, options, path_or_pattern);
}

Trajectory read_lammps_dump_files(const std::vector<std::string>& files, const ReadOptions& options,
                                  const std::string& source) {
  if (files.empty()) throw InputError(source, "no dump file given");
  std::vector<RawFrame> raw;
  const bool pattern = files.size() > 1;
  if (pattern) {
    for (const auto& f : files) read_dump_file(f, options, raw);
    // One file per step: order by step, and refuse a step held twice (a stray copy matched the glob).
    std::stable_sort(raw.begin(), raw.end(),
                     [](const RawFrame& a, const RawFrame& b) { return a.packing.step < b.packing.step; });
    for (std::size_t k = 1; k < raw.size(); ++k)
      if (raw[k].packing.step == raw[k - 1].packing.step)
        throw InputError(raw[k].file, "step " + std::to_string(raw[k].packing.step) + " is also in " + raw[k - 1].file);
  } else {
    read_dump_file(files.front(), options, raw);
  }
  if (raw.empty()) throw InputError(source, "holds no frame");

  // N and ids equal in every frame, naming the file at fault.
  const Packing& first = raw.front().packing;
  for (std::size_t k = 1; k < raw.size(); ++k) {
    const Packing& p = raw[k].packing;
    const std::string at = "step " + std::to_string(p.step) + ": ";
    const std::string ref = " at step " + std::to_string(first.step) + (pattern ? " in " + raw.front().file : "");
    if (p.size() != first.size())
      throw InputError(raw[k].file, at + "N changed: " + std::to_string(p.size()) + " atoms, " +
                                        std::to_string(first.size()) + ref);
    // The same columns in every frame, so that every frame has the same velocities and fields.
    if (raw[k].columns != raw.front().columns)
      throw InputError(raw[k].file, at + "the ITEM: ATOMS columns differ from those at step " + std::to_string(first.step) +
                                        (pattern ? " in " + raw.front().file : ""));
    if (p.id != first.id) {
      std::size_t i = 0;
      while (p.id[i] == first.id[i]) ++i;
      throw InputError(raw[k].file, at + "ids changed: the " + std::to_string(i) + "-th smallest id is " +
                                        std::to_string(p.id[i]) + ", it was " + std::to_string(first.id[i]) + ref);
    }
  }

  // Extra columns: integer in every frame -> int_fields, otherwise real fields.
  std::map<std::string, bool> integer;
  for (const auto& rf : raw)
    for (const auto& [name, c] : rf.extra) {
      auto it = integer.find(name);
      if (it == integer.end()) integer[name] = c.all_integer;
      else it->second = it->second && c.all_integer;
    }
  Trajectory traj;
  traj.frames.reserve(raw.size());
  for (auto& rf : raw) {
    Packing& p = rf.packing;
    for (auto& [name, c] : rf.extra) {
      bool as_int = integer[name];
      if (as_int)
        for (double v : c.values)
          if (v < std::numeric_limits<int32_t>::min() || v > std::numeric_limits<int32_t>::max()) as_int = false;
      if (as_int) {
        std::vector<int32_t> iv(c.values.size());
        for (std::size_t i = 0; i < iv.size(); ++i) iv[i] = static_cast<int32_t>(c.values[i]);
        p.int_fields[name] = std::move(iv);
      } else {
        p.fields[name] = std::move(c.values);
      }
    }
    traj.frames.push_back(std::move(p));
  }
  detail::finish_trajectory(traj, options, source, /*validate=*/false);
  return traj;
}

int64_t lammps_id_offset(const Packing& frame) {
  int64_t lo = std::numeric_limits<int64_t>::max();
  for (int64_t id : frame.id) lo = std::min(lo, id);
  return frame.id.empty() || lo >= 1 ? 0 : 1 - lo;
}

void write_lammps_dump(const std::string& path, const Trajectory& trajectory, const DumpWriteOptions& options) {
  if (trajectory.frames.empty()) throw Error("write_lammps_dump: no frames to write to " + path);
  const Packing& f0 = trajectory.frames.front();
  for (const auto& [name, v] : f0.fields)
    if (name.empty() || name.find_first_of(" \t\n\r") != std::string::npos || reserved_columns().count(name) || name == "type")
      throw Error("write_lammps_dump: field name '" + name + "' cannot be a dump column");
  for (const auto& [name, v] : f0.int_fields)
    if (name.empty() || name.find_first_of(" \t\n\r") != std::string::npos || reserved_columns().count(name) ||
        f0.fields.count(name))
      throw Error("write_lammps_dump: field name '" + name + "' cannot be a dump column");
  const bool with_v = f0.has_velocity();
  const bool with_flags = !f0.flags.empty();
  const bool with_time = options.time && std::any_of(trajectory.frames.begin(), trajectory.frames.end(),
                                                     [](const Packing& p) { return p.time != 0; });
  const int64_t id_offset = lammps_id_offset(f0);
  std::string header = "ITEM: ATOMS id type x y z radius";
  if (with_v) header += " vx vy vz";
  if (with_flags) header += " flags";
  for (const auto& [name, v] : f0.fields) header += " " + name;
  for (const auto& [name, v] : f0.int_fields)
    if (name != "type") header += " " + name;
  header += "\n";

  text::TextOut out(path);
  std::string s;
  for (std::size_t k = 0; k < trajectory.frames.size(); ++k) {
    const Packing& p = trajectory.frames[k];
    const std::size_t n = p.size();
    auto lacks = [&](const std::string& what) {
      throw Error("write_lammps_dump: frame " + std::to_string(k) + " lacks " + what + " that frame 0 has (" + path + ")");
    };
    if (with_v && p.velocity.size() != n) lacks("velocities");
    if (with_flags && p.flags.size() != n) lacks("flags");
    for (const auto& [name, v] : f0.fields)
      if (!p.fields.count(name) || p.fields.at(name).size() != n) lacks("field " + name);
    for (const auto& [name, v] : f0.int_fields)
      if (!p.int_fields.count(name) || p.int_fields.at(name).size() != n) lacks("field " + name);
    if (p.radius.size() != n || p.id.size() != n) lacks("radii or ids");

    // Box: the container's, else a box around the container and the data so that OVITO shows it.
    const Box bounds = frame_bounds(p);
    const Vec3& lo = bounds.lo;
    const Vec3& hi = bounds.hi;
    const std::array<bool, 3>& periodic = bounds.periodic;
    s.clear();
    using text::format_double;
    if (with_time) s += "ITEM: TIME\n" + format_double(p.time) + "\n";
    s += "ITEM: TIMESTEP\n" + std::to_string(p.step) + "\nITEM: NUMBER OF ATOMS\n" + std::to_string(n) +
         "\nITEM: BOX BOUNDS";
    for (int a = 0; a < 3; ++a) s += periodic[a] ? " pp" : " ff";
    s += "\n";
    for (int a = 0; a < 3; ++a) s += format_double(lo[a]) + " " + format_double(hi[a]) + "\n";
    s += header;
    out << s;
    const std::vector<int32_t>* type = p.int_fields.count("type") ? &p.int_fields.at("type") : nullptr;
    std::vector<const std::vector<double>*> fl;
    for (const auto& [name, v] : f0.fields) fl.push_back(&p.fields.at(name));
    std::vector<const std::vector<int32_t>*> il;
    for (const auto& [name, v] : f0.int_fields)
      if (name != "type") il.push_back(&p.int_fields.at(name));
    for (std::size_t i = 0; i < n; ++i) {
      s.clear();
      s += std::to_string(p.id[i] + id_offset);
      s += ' ';
      s += type ? std::to_string((*type)[i]) : std::string("1");
      for (int a = 0; a < 3; ++a) s += ' ' + format_double(p.position[i][a]);
      s += ' ' + format_double(p.radius[i]);
      if (with_v)
        for (int a = 0; a < 3; ++a) s += ' ' + format_double(p.velocity[i][a]);
      if (with_flags) s += ' ' + std::to_string(p.flags[i]);
      for (auto* v : fl) s += ' ' + format_double((*v)[i]);
      for (auto* v : il) s += ' ' + std::to_string((*v)[i]);
      s += '\n';
      out << s;
    }
  }
  out.commit();
}

}  // namespace gx
