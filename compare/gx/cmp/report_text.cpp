#include "gx/cmp/report_text.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "gx/atomic_file.hpp"
#include "gx/errors.hpp"

namespace gx::cmp {

std::string f(const char* fmt, double v) {
  if (!std::isfinite(v)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, v);
  return buf;
}

std::string html_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '&': o += "&amp;"; break;
      case '"': o += "&quot;"; break;
      default: o += c;
    }
  }
  return o;
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  if (!out) throw Error("cannot write " + path);
}

// Tables shared by the markdown and HTML reports (markdown syntax; the HTML converts it).
std::string md_table(const Table& t) {
  std::ostringstream o;
  o << "|";
  for (auto& h : t.head) o << ' ' << h << " |";
  o << "\n|";
  for (std::size_t i = 0; i < t.head.size(); ++i) o << "---|";
  o << "\n";
  for (auto& row : t.rows) {
    o << "|";
    for (auto& c : row) o << ' ' << c << " |";
    o << "\n";
  }
  return o.str();
}

std::string html_table(const Table& t) {
  std::ostringstream o;
  o << "<table><tr>";
  for (auto& h : t.head) o << "<th>" << html_escape(h) << "</th>";
  o << "</tr>\n";
  for (auto& row : t.rows) {
    o << "<tr>";
    for (auto& c : row) o << "<td>" << html_escape(c) << "</td>";
    o << "</tr>\n";
  }
  o << "</table>\n";
  return o.str();
}

}  // namespace gx::cmp
