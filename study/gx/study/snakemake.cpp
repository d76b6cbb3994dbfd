#include "gx/study/snakemake.hpp"

#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <sys/wait.h>
#include <unistd.h>

#include "gx/errors.hpp"

namespace gx::study {

namespace fs = std::filesystem;

std::string workflow_dir(const std::string& exe_dir) {
  std::vector<fs::path> candidates;
  if (const char* env = std::getenv("GX_WORKFLOW_DIR")) candidates.emplace_back(env);
  candidates.push_back(fs::path(exe_dir) / ".." / "share" / "granxtal" / "workflow");
  candidates.emplace_back(GX_SOURCE_WORKFLOW_DIR);
  for (const auto& c : candidates)
    if (fs::exists(c / "Snakefile")) return fs::weakly_canonical(c).string();
  throw Error("cannot find the study workflow (Snakefile): set GX_WORKFLOW_DIR");
}

std::vector<std::string> snakemake_command(const std::string& study_dir, const std::string& workflow,
                                           const EngineOptions& o) {
  const std::string dir = fs::absolute(study_dir).string();
  std::vector<std::string> a = {o.snakemake,
                                "--snakefile", workflow + "/Snakefile",
                                "--directory", dir,
                                "--configfile", dir + "/" + o.configfile,
                                "--rerun-triggers", "mtime", "input",
                                "--rerun-incomplete",
                                "--jobs", std::to_string(o.jobs)};
  if (o.keep_going) a.push_back("--keep-going");
  if (o.dry_run) a.push_back("--dry-run");
  if (o.quiet) a.insert(a.end(), {"--quiet", "rules"});
  if (o.slurm) {
    // These go into a shell command that Snakemake also str.format()s: plain tokens only.
    for (const auto* v : {&o.partition, &o.account, &o.time})
      if (v->find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789_:.,-") != std::string::npos)
        throw UsageError("--partition, --account and --time take letters, digits and _ : . , - only, not '" + *v + "'");
    std::string sbatch = "sbatch --parsable --job-name=gx-study --cpus-per-task={threads} --mem={resources.mem_mb}";
    sbatch += o.time.empty() ? " --time={resources.runtime}" : " --time=" + o.time;
    if (!o.partition.empty()) sbatch += " --partition=" + o.partition;
    if (!o.account.empty()) sbatch += " --account=" + o.account;
    sbatch += " --output=slurm/%j.log";
    a.insert(a.end(), {"--cores", std::to_string(o.job_cores), "--cluster", sbatch, "--cluster-status",
                       "'" + workflow + "/slurm_status.sh'", "--cluster-cancel",
                       "scancel", "--latency-wait", "60", "--max-status-checks-per-second", "2"});
  } else {
    a.insert(a.end(), {"--cores", std::to_string(o.jobs)});
  }
  a.insert(a.end(), o.extra.begin(), o.extra.end());
  return a;
}

namespace {
volatile sig_atomic_t g_child = 0;
// A terminal's Ctrl-C reaches Snakemake through the process group; a `kill PID` of gx-study (or a
// batch system signalling it) is passed on, so that Snakemake stops its jobs either way.
extern "C" void forward_signal(int sig) {
  if (g_child > 0) kill(g_child, sig);
}
}  // namespace

int run_command(const std::vector<std::string>& argv) {
  std::vector<char*> args;
  for (const auto& s : argv) args.push_back(const_cast<char*>(s.c_str()));
  args.push_back(nullptr);
  struct sigaction fwd {}, old_int {}, old_term {};
  fwd.sa_handler = forward_signal;
  sigemptyset(&fwd.sa_mask);
  sigaction(SIGINT, &fwd, &old_int);
  sigaction(SIGTERM, &fwd, &old_term);
  const pid_t pid = fork();
  if (pid == 0) {
    sigaction(SIGINT, &old_int, nullptr);
    sigaction(SIGTERM, &old_term, nullptr);
    signal(SIGINT, SIG_DFL);
    signal(SIGTERM, SIG_DFL);
    execvp(args[0], args.data());
    _exit(127);
  }
  int status = 0;
  if (pid > 0) {
    g_child = pid;
    while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    g_child = 0;
  }
  sigaction(SIGINT, &old_int, nullptr);
  sigaction(SIGTERM, &old_term, nullptr);
  if (pid < 0) return 127;
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  return 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}

}  // namespace gx::study
