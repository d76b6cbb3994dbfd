// Small strict text-scanning helpers shared by the text readers (extended XYZ, LAMMPS dump, CSV)
// and writers: numbered line reading, whitespace/comma tokenising, strict number parsing (the
// whole token must be a number, so "1.5x" is an error, not 1.5), and lossless number formatting.
#pragma once
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace gx::text {

// Reads a file line by line, counting lines (1-based) for error messages. Strips a trailing '\r'.
class LineReader {
 public:
  // Throws InputError(path, "cannot open ...") when the file cannot be read.
  explicit LineReader(const std::string& path);
  // False at end of file.
  bool next(std::string& line);
  std::size_t line_number() const { return line_number_; }
  const std::string& path() const { return path_; }
  // Size of the file in bytes (to refuse counts the file cannot hold before allocating them).
  std::uintmax_t file_size() const { return file_size_; }

 private:
  std::string path_;
  std::ifstream in_;
  std::uintmax_t file_size_ = 0;
  std::size_t line_number_ = 0;
};

std::string_view trim(std::string_view s);
std::string to_lower(std::string_view s);
// Splits on runs of blanks (space, tab).
std::vector<std::string_view> split_ws(std::string_view s);
// Splits on one delimiter character and trims every piece ("a, b,,c" -> a b "" c).
std::vector<std::string_view> split_delim(std::string_view s, char delim);

// Strict parsers: the whole token must be consumed. Return false on failure.
bool parse_double(std::string_view token, double& value);
bool parse_int64(std::string_view token, int64_t& value);
// True when the token is an integer literal ([+-]digits).
bool is_integer_literal(std::string_view token);

// Text output through gx::AtomicOutput: written to a temporary beside `path`, renamed onto it by
// commit(); destroyed without commit() (an exception), the temporary is removed. Throws gx::Error
// on any write failure.
class TextOut {
 public:
  explicit TextOut(const std::string& path);
  ~TextOut();
  TextOut(const TextOut&) = delete;
  TextOut& operator=(const TextOut&) = delete;
  void write(std::string_view s);
  TextOut& operator<<(std::string_view s) {
    write(s);
    return *this;
  }
  // Flushes, closes and renames onto the final path.
  void commit();
  // Closes without renaming (for batches: commit every file only when all were written).
  void close();
  const std::string& path() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Shortest text that reads back to exactly the same double (std::to_chars); always shows it is a
// floating-point number ("1" is written "1.0") so that readers can tell real from integer columns.
std::string format_double(double value);

}  // namespace gx::text
