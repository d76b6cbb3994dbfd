// Typed exceptions of every granxtal library. Only main() maps them to exit codes
// (see apps/gx/cli_main.hpp): 1 runtime failure, 2 usage, 3 bad input, 4 no match / quality gate.
#pragma once
#include <stdexcept>
#include <string>

namespace gx {

// Runtime failure (exit 1): I/O failure while writing, out of memory, internal error.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Usage error (exit 2): bad option values, contradictory options.
class UsageError : public Error {
 public:
  using Error::Error;
};

// Bad input (exit 3): the message names the file and what is wrong with it.
class InputError : public Error {
 public:
  InputError(const std::string& file, const std::string& problem)
      : Error(file.empty() ? problem : file + ": " + problem), file_(file), problem_(problem) {}
  const std::string& file() const { return file_; }
  const std::string& problem() const { return problem_; }

 private:
  std::string file_;
  std::string problem_;
};

// No match / quality gate failed (exit 4).
class NoMatchError : public Error {
 public:
  using Error::Error;
};

enum ExitCode : int { kExitOk = 0, kExitRuntime = 1, kExitUsage = 2, kExitBadInput = 3, kExitNoMatch = 4 };

}  // namespace gx
