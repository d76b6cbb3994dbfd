// Text building blocks of compare's reports: number formatting, tables in markdown and HTML,
// HTML escaping, whole-file reads and writes (report.cpp, multi_report.cpp).
#pragma once
#include <string>
#include <vector>

namespace gx::cmp {

// printf of one number; "n/a" for non-finite values.
std::string f(const char* fmt, double v);
std::string html_escape(const std::string& s);
std::string read_file(const std::string& path);   // "" when unreadable
void write_text(const std::string& path, const std::string& text);  // gx::Error on failure

struct Table {
  std::vector<std::string> head;
  std::vector<std::vector<std::string>> rows;
};
std::string md_table(const Table& t);
std::string html_table(const Table& t);

}  // namespace gx::cmp
