#include "gx/text_scan.hpp"

#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>

#include "gx/atomic_file.hpp"
#include "gx/errors.hpp"

namespace gx::text {

LineReader::LineReader(const std::string& path) : path_(path), in_(path, std::ios::binary) {
  if (!in_) throw InputError(path, std::string("cannot open: ") + std::strerror(errno));
  std::error_code ec;
  file_size_ = std::filesystem::file_size(path, ec);
  if (ec) file_size_ = 0;
}

bool LineReader::next(std::string& line) {
  if (!std::getline(in_, line)) {
    if (in_.bad()) throw InputError(path_, "read error after line " + std::to_string(line_number_));
    return false;
  }
  ++line_number_;
  if (!line.empty() && line.back() == '\r') line.pop_back();
  // A UTF-8 byte-order mark (spreadsheet exports) is not part of the first column's name.
  if (line_number_ == 1 && line.compare(0, 3, "\xEF\xBB\xBF") == 0) line.erase(0, 3);
  return true;
}

std::string_view trim(std::string_view s) {
  std::size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return s.substr(b, e - b);
}

std::string to_lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

std::vector<std::string_view> split_ws(std::string_view s) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
    std::size_t j = i;
    while (j < s.size() && s[j] != ' ' && s[j] != '\t') ++j;
    if (j > i) out.push_back(s.substr(i, j - i));
    i = j;
  }
  return out;
}

std::vector<std::string_view> split_delim(std::string_view s, char delim) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  for (;;) {
    std::size_t pos = s.find(delim, start);
    if (pos == std::string_view::npos) {
      out.push_back(trim(s.substr(start)));
      return out;
    }
    out.push_back(trim(s.substr(start, pos - start)));
    start = pos + 1;
  }
}

bool parse_double(std::string_view token, double& value) {
  if (token.empty()) return false;
  // std::from_chars rejects a leading '+', which some writers emit.
  if (token.front() == '+') token.remove_prefix(1);
  if (token.empty()) return false;
  const char* first = token.data();
  const char* last = token.data() + token.size();
  auto res = std::from_chars(first, last, value, std::chars_format::general);
  if (res.ec == std::errc::result_out_of_range) {
    // Denormals/overflow: fall back to strtod, which returns the rounded value or +-inf.
    std::string tmp(token);
    char* end = nullptr;
    value = std::strtod(tmp.c_str(), &end);
    return end == tmp.c_str() + tmp.size();
  }
  return res.ec == std::errc() && res.ptr == last;
}

bool parse_int64(std::string_view token, int64_t& value) {
  if (token.empty()) return false;
  if (token.front() == '+') token.remove_prefix(1);
  if (token.empty()) return false;
  auto res = std::from_chars(token.data(), token.data() + token.size(), value);
  return res.ec == std::errc() && res.ptr == token.data() + token.size();
}

bool is_integer_literal(std::string_view token) {
  if (!token.empty() && (token.front() == '+' || token.front() == '-')) token.remove_prefix(1);
  if (token.empty()) return false;
  for (char c : token)
    if (c < '0' || c > '9') return false;
  return true;
}

std::string format_double(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  char buf[64];
  auto res = std::to_chars(buf, buf + sizeof(buf), value);
  std::string s(buf, res.ptr);
  if (s.find_first_of(".eE") == std::string::npos) s += ".0";
  return s;
}

struct TextOut::Impl {
  explicit Impl(const std::string& path) : out(path) {}
  AtomicOutput out;
  std::FILE* f = nullptr;
  std::string buffer;
  void flush_buffer() {
    if (buffer.empty()) return;
    if (std::fwrite(buffer.data(), 1, buffer.size(), f) != buffer.size())
      throw Error("cannot write " + out.final_path() + ": " + std::strerror(errno));
    buffer.clear();
  }
};

TextOut::TextOut(const std::string& path) : impl_(std::make_unique<Impl>(path)) {
  impl_->f = std::fopen(impl_->out.temp_path().c_str(), "wb");
  if (!impl_->f) throw Error("cannot create " + impl_->out.temp_path() + ": " + std::strerror(errno));
}

TextOut::~TextOut() {
  if (impl_->f) std::fclose(impl_->f);
}

void TextOut::write(std::string_view s) {
  impl_->buffer.append(s.data(), s.size());
  if (impl_->buffer.size() > (1u << 20)) impl_->flush_buffer();
}

void TextOut::close() {
  if (!impl_->f) return;
  impl_->flush_buffer();
  std::FILE* f = impl_->f;
  impl_->f = nullptr;
  if (std::fflush(f) != 0 || std::ferror(f)) {
    std::fclose(f);
    throw Error("cannot write " + impl_->out.final_path() + ": " + std::strerror(errno));
  }
  if (std::fclose(f) != 0) throw Error("cannot close " + impl_->out.final_path() + ": " + std::strerror(errno));
}

void TextOut::commit() {
  close();
  impl_->out.commit();
}

const std::string& TextOut::path() const { return impl_->out.final_path(); }

}  // namespace gx::text
