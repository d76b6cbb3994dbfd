// Ctrl-C and SIGTERM as an exception at safe points, so that every temporary output is removed by
// its owner's destructor (an output folder being built, a half-written file) and the tool exits
// 128 + signal with one line. For tools whose work has no checkpoint to write (compare); demsim
// has its own handler that checkpoints.
#pragma once
#include <string>

#include "gx/errors.hpp"

namespace gx {

class Interrupted : public Error {
 public:
  explicit Interrupted(int signal) : Error("interrupted by signal " + std::to_string(signal)), signal_(signal) {}
  int signal() const { return signal_; }

 private:
  int signal_;
};

// From now on SIGINT and SIGTERM only set a flag (a second one kills at once).
void catch_interrupts();
// Throws Interrupted once a signal arrived.
void throw_if_interrupted();
// Runs `command` with /bin/sh and waits for it; signals reach this process meanwhile (std::system
// ignores SIGINT in the caller): on one, the command's process group (its own) is terminated and Interrupted thrown. Returns
// the command's exit status (-1 when it could not be started or was killed).
int run_shell(const std::string& command);

}  // namespace gx
