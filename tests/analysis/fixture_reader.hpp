// Minimal readers for the order-metric fixtures (tests/data/orientorder): the extended
// XYZ files (Lattice, Origin, pbc; species pos velo) and the per-particle reference CSVs. Local to
// the tests on purpose: the metric tests must not depend on the production reader.
#pragma once
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "gx/packing.hpp"

namespace gx::test {

inline std::string fixture_path(const std::string& name) {
  return std::string(GX_TEST_DATA_DIR) + "/orientorder/" + name;
}

// Quoted value of key="..." in an extxyz comment line.
inline std::string xyz_key(const std::string& line, const std::string& key) {
  const auto p = line.find(key + "=\"");
  if (p == std::string::npos) return {};
  const auto b = p + key.size() + 2;
  return line.substr(b, line.find('"', b) - b);
}

// Packing with positions, velocities, radius 0.5 (d = 1), ids 0..N-1, and a box container
// (periodic per pbc) spanning Lattice from Origin.
inline Packing read_fixture_xyz(const std::string& name) {
  std::ifstream in(fixture_path(name));
  if (!in) throw std::runtime_error("cannot open fixture " + name);
  std::string line;
  std::getline(in, line);
  const std::size_t n = std::stoul(line);
  std::getline(in, line);
  std::istringstream lat(xyz_key(line, "Lattice")), org(xyz_key(line, "Origin")), pbc(xyz_key(line, "pbc"));
  double L[9];
  for (double& v : L) lat >> v;
  Vec3 o;
  org >> o[0] >> o[1] >> o[2];
  std::array<bool, 3> per{};
  for (int a = 0; a < 3; ++a) {
    std::string t;
    pbc >> t;
    per[a] = t == "T";
  }
  Packing p;
  p.container = Container::make_box(o, o + Vec3(L[0], L[4], L[8]), per);
  for (std::size_t i = 0; i < n; ++i) {
    std::getline(in, line);
    std::istringstream s(line);
    std::string sp;
    Vec3 r, v;
    s >> sp >> r[0] >> r[1] >> r[2] >> v[0] >> v[1] >> v[2];
    if (!s) throw std::runtime_error("bad line in " + name);
    p.position.push_back(r);
    p.velocity.push_back(v);
    p.radius.push_back(0.5);
    p.id.push_back(static_cast<int64_t>(i));
  }
  return p;
}

// CSV with a header: columns by name; every value kept as text.
struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  int col(const std::string& name) const {
    for (std::size_t c = 0; c < header.size(); ++c)
      if (header[c] == name) return static_cast<int>(c);
    throw std::runtime_error("no column " + name);
  }
  double num(std::size_t r, const std::string& name) const { return std::stod(rows[r][col(name)]); }
};

inline std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  bool quoted = false;
  for (char ch : line) {
    if (ch == '"') quoted = !quoted;
    else if (ch == ',' && !quoted) {
      out.push_back(cur);
      cur.clear();
    } else cur += ch;
  }
  out.push_back(cur);
  return out;
}

inline Csv read_csv(const std::string& name) {
  std::ifstream in(fixture_path(name));
  if (!in) throw std::runtime_error("cannot open fixture " + name);
  Csv c;
  std::string line;
  std::getline(in, line);
  c.header = split_csv_line(line);
  while (std::getline(in, line))
    if (!line.empty()) c.rows.push_back(split_csv_line(line));
  return c;
}

// "inf" etc. parse via stod; helper for the space-separated nb12 column.
inline std::vector<int> parse_ids(const std::string& s) {
  std::istringstream in(s);
  std::vector<int> v;
  int x;
  while (in >> x) v.push_back(x);
  return v;
}

}  // namespace gx::test
