// The one place where typed exceptions become exit codes and one-line messages on stderr.
#pragma once
#include <CLI/CLI.hpp>
#include <malloc.h>

#include <cmath>
#include <csignal>
#include <cstdlib>
#include <cstdio>
#include <exception>
#include <functional>
#include <iostream>
#include <new>
#include <string>

#include "gx/errors.hpp"
#include "gx/interrupt.hpp"
#include "gx/version.hpp"

namespace gx {

// Runs body(argc, argv) and maps exceptions: UsageError/CLI parse errors -> 2,
// InputError -> 3, NoMatchError -> 4, anything else -> 1. Messages are one line: "TOOL: error: ...".
inline int run_main(const char* tool, const std::function<int()>& body) {
  try {
    return body();
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return 0;  // --help raised outside parse_or_help: nothing to print
    std::cerr << tool << ": usage error: " << e.what() << " (try --help)\n";
    return kExitUsage;
  } catch (const UsageError& e) {
    std::cerr << tool << ": usage error: " << e.what() << "\n";
    return kExitUsage;
  } catch (const InputError& e) {
    std::cerr << tool << ": bad input: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const Interrupted& e) {
    std::cerr << tool << ": interrupted (signal " << e.signal() << "); no output written\n";
    return 128 + e.signal();
  } catch (const NoMatchError& e) {
    std::cerr << tool << ": no match: " << e.what() << "\n";
    return kExitNoMatch;
  } catch (const std::bad_alloc&) {
    std::cerr << tool << ": error: out of memory\n";
    return kExitRuntime;
  } catch (const std::exception& e) {
    std::cerr << tool << ": error: " << e.what() << "\n";
    return kExitRuntime;
  }
}

// For tools that allocate and free N-sized arrays phase after phase (the metric passes): keep every
// allocation on the heap and never give freed memory back, so that each phase reuses pages instead
// of mmap-ing fresh ones. Fresh pages cost a page fault each on first touch, and with two threads
// those faults were 13 % of the 1e6-particle metric time (measured: 0.974 -> 0.839 s); peak RSS is
// unchanged because the phases' arrays are freed before the next ones are made. glibc only.
inline void reuse_freed_memory() {
  mallopt(M_MMAP_MAX, 0);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
}

// Every floating-point option of every tool refuses NaN and infinities ("--until-F6 nan" was
// accepted): the one place where that rule lives. Ranges per option are CLI11 checks beside it.
inline void require_finite_numbers(CLI::App& app) {
  static const CLI::Validator finite(
      [](std::string& text) {
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        return std::isfinite(v) ? std::string() : "value " + text + " is not a finite number";
      },
      "FINITE");
  for (CLI::Option* o : app.get_options())
    if (o->get_type_name().rfind("FLOAT", 0) == 0) o->check(finite);
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) require_finite_numbers(*sub);
}

// Parses the command line; --help / --version print their text on stdout and return false (the
// caller then returns kExitOk). Other parse errors propagate to run_main (exit 2).
inline bool parse_or_help(CLI::App& app, int argc, char** argv) {
  require_finite_numbers(app);
  try {
    app.parse(argc, argv);
    return true;
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() != 0) throw;
    app.exit(e);
    return false;
  }
}

// The options every tool spells and means the same way (README, "Common options"):
// --version, -q/--quiet (no progress on stderr), -v/--verbose (more detail on stderr) and, for
// tools that run threads, --threads N (0: all cores). The footer shows an example command line.
struct CommonOptions {
  bool quiet = false;
  int verbose = 0;
  int threads = 0;
};

inline void add_common_options(CLI::App& app, const char* tool, CommonOptions& o, bool with_threads,
                               const std::string& example) {
  app.set_version_flag("--version", std::string(tool) + " (granxtal) " + gx::version());
  app.add_flag("-q,--quiet", o.quiet, "no progress or summary on stderr (errors still go there)");
  app.add_flag("-v,--verbose", o.verbose, "more detail on stderr (repeat for more)");
  if (with_threads)
    app.add_option("--threads", o.threads, "OpenMP threads (0: all cores)")->check(CLI::Range(0, 1024));
  app.footer("Example:\n  " + example + "\n\nExit codes: 0 ok, 1 runtime failure, 2 usage, 3 bad input, 4 no match / quality gate failed.");
}

// An old spelling kept for one release: parsed into the same variable, not shown by --help.
template <class T>
void add_hidden_alias(CLI::App& app, const std::string& name, T& target) {
  app.add_option(name, target)->group("");
}

// Full command line as one string, for provenance.
inline std::string command_line(int argc, char** argv) {
  std::string s;
  for (int i = 0; i < argc; ++i) {
    if (i) s += ' ';
    s += argv[i];
  }
  return s;
}

}  // namespace gx
