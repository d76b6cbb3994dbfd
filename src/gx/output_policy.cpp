// check_outputs (output_policy.hpp).
#include "gx/output_policy.hpp"

#include <sys/stat.h>

#include <filesystem>

#include "gx/errors.hpp"

namespace gx {
namespace {

namespace fs = std::filesystem;

bool skip(const std::string& p) { return p.empty() || p == "-" || p.find_first_of("*?") != std::string::npos; }

// The absolute path with symlinks of the existing part resolved (the file itself need not exist).
fs::path resolved(const std::string& p) {
  std::error_code ec;
  fs::path r = fs::weakly_canonical(fs::absolute(p, ec), ec);
  return ec ? fs::absolute(p).lexically_normal() : r;
}

bool inside(const fs::path& file, const fs::path& folder) {
  auto f = file.begin(), d = folder.begin();
  for (; d != folder.end() && !d->empty(); ++d, ++f)
    if (f == file.end() || *f != *d) return false;
  return true;
}

}  // namespace

bool same_file(const std::string& a, const std::string& b) {
  struct stat sa, sb;
  if (::stat(a.c_str(), &sa) == 0 && ::stat(b.c_str(), &sb) == 0)
    return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
  return resolved(a) == resolved(b);
}

void check_outputs(const OutputCheck& c) {
  for (const auto& out : c.outputs) {
    if (skip(out)) continue;
    for (const auto& in : c.inputs)
      if (!skip(in) && same_file(in, out))
        throw UsageError("the output " + out + " is the input " + in + " (it would be overwritten)");
  }
  for (std::size_t i = 0; i < c.outputs.size(); ++i)
    for (std::size_t j = i + 1; j < c.outputs.size(); ++j)
      if (!skip(c.outputs[i]) && !skip(c.outputs[j]) && same_file(c.outputs[i], c.outputs[j]))
        throw UsageError("two outputs are the same file: " + c.outputs[i] + " and " + c.outputs[j]);
  for (const auto& dir : c.folders) {
    if (skip(dir)) continue;
    const fs::path d = resolved(dir);
    for (const auto& in : c.inputs)
      if (!skip(in) && (inside(resolved(in), d) || same_file(in, dir)))
        throw UsageError("the output folder " + dir + " holds the input " + in +
                         " (the folder is replaced as a whole): choose another folder");
    for (const auto& out : c.outputs)
      if (!skip(out) && inside(resolved(out), d))
        throw UsageError("the output " + out + " lies inside the output folder " + dir + ", which is replaced as a whole");
  }
}

}  // namespace gx
