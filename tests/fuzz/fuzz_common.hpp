// Shared by the libFuzzer targets (tools/fuzz.sh): every reader takes a path, so each input is
// written to a per-process scratch file first. A reader may refuse an input only with a gx::Error
// (exit codes 1-4 in the tools); anything else (a crash, a sanitizer report, another exception, a
// hang, a huge allocation) is a finding.
#pragma once
#include <sys/stat.h>
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>

#include "gx/errors.hpp"

namespace gx::fuzz {

// The input as a file named NAME (its extension picks the reader's format).
inline std::string as_file(const uint8_t* data, std::size_t size, const std::string& name) {
  static const std::string dir = [] {
    std::string d = "/tmp/gx_fuzz_" + std::to_string(::getpid());
    ::mkdir(d.c_str(), 0700);
    return d;
  }();
  const std::string path = dir + "/" + name;
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) std::abort();
  if (size) std::fwrite(data, 1, size, f);
  std::fclose(f);
  return path;
}

// Runs a reader; a gx::Error is the expected refusal of bad input.
template <class Fn>
int run(Fn&& read) {
  try {
    read();
  } catch (const gx::Error&) {
  }
  return 0;
}

}  // namespace gx::fuzz
