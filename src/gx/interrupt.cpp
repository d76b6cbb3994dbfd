// catch_interrupts, run_shell (interrupt.hpp).
#include "gx/interrupt.hpp"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>

#include "gx/atomic_file.hpp"

extern char** environ;

namespace gx {
namespace {

volatile std::sig_atomic_t g_signal = 0;

extern "C" void on_interrupt(int sig) {
  if (g_signal) {  // a second signal: give up at once
    std::signal(sig, SIG_DFL);
    std::raise(sig);
  }
  g_signal = sig;
}

}  // namespace

void catch_interrupts() {
  // AtomicOutput installs its cleanup handlers once, on first use: let it do so now, then take
  // over (the destructors clean up instead). No SA_RESTART: a waitpid returns with EINTR.
  register_temp_for_signal_cleanup("");
  unregister_temp_for_signal_cleanup("");
  struct sigaction sa {};
  sa.sa_handler = on_interrupt;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

void throw_if_interrupted() {
  if (g_signal) throw Interrupted(g_signal);
}

namespace {

// Stops the command's whole process group: sh may have forked the program (gnuplot) rather than
// exec'd it, and an orphan still writing into the output's temp folder would outlive its removal.
void stop_process_group(pid_t pid, int& status) {
  ::kill(-pid, SIGTERM);
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  for (int i = 0; i < 500 && ::kill(-pid, 0) == 0; ++i) ::usleep(10000);  // orphans: up to 5 s
}

}  // namespace

int run_shell(const std::string& command) {
  throw_if_interrupted();
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  posix_spawnattr_setpgroup(&attr, 0);  // its own group, so that one kill reaches every process
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);
  pid_t pid = 0;
  const char* argv[] = {"sh", "-c", command.c_str(), nullptr};
  const int spawned = posix_spawn(&pid, "/bin/sh", nullptr, &attr, const_cast<char**>(argv), environ);
  posix_spawnattr_destroy(&attr);
  if (spawned != 0) return -1;
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return -1;
    if (g_signal) {
      stop_process_group(pid, status);
      throw Interrupted(g_signal);
    }
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace gx
