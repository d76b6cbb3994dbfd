#include "gx/atomic_file.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <vector>

#include "gx/errors.hpp"

namespace gx {
namespace {

// Fixed-size table so that the signal handler never allocates.
constexpr int kMaxTemps = 64;
char g_temps[kMaxTemps][4096];
std::atomic<bool> g_used[kMaxTemps];
std::once_flag g_install_once;

extern "C" void gx_cleanup_handler(int sig) {
  for (int i = 0; i < kMaxTemps; ++i)
    if (g_used[i].load()) ::unlink(g_temps[i]);
  std::signal(sig, SIG_DFL);
  std::raise(sig);
}

void install_handlers() {
  std::signal(SIGINT, gx_cleanup_handler);
  std::signal(SIGTERM, gx_cleanup_handler);
}

}  // namespace

void register_temp_for_signal_cleanup(const std::string& path) {
  std::call_once(g_install_once, install_handlers);
  if (path.size() >= sizeof(g_temps[0])) return;
  for (int i = 0; i < kMaxTemps; ++i) {
    if (!g_used[i].load()) {
      std::memcpy(g_temps[i], path.c_str(), path.size() + 1);
      g_used[i].store(true);
      return;
    }
  }
}

void unregister_temp_for_signal_cleanup(const std::string& path) {
  for (int i = 0; i < kMaxTemps; ++i)
    if (g_used[i].load() && path == g_temps[i]) g_used[i].store(false);
}

AtomicOutput::AtomicOutput(std::string final_path) : final_path_(std::move(final_path)) {
  namespace fs = std::filesystem;
  const std::string& p = final_path_;
  // Special files and the kernel's own folders are written through: renaming onto /dev/stdout
  // (as root) would replace the device link with a regular file.
  if (p.rfind("/dev/", 0) == 0 || p.rfind("/proc/", 0) == 0) {
    direct_ = true;
    temp_path_ = p;
    return;
  }
  struct stat lst;
  std::string target = p;
  if (::lstat(p.c_str(), &lst) == 0 && S_ISLNK(lst.st_mode)) {
    std::error_code ec;
    const fs::path real = fs::canonical(p, ec);
    if (ec) throw UsageError(p + ": a symlink to a missing file; give the target itself or remove the link");
    target = real.string();  // replace the target, keep the link
  }
  struct stat st;
  if (::stat(target.c_str(), &st) == 0 && !S_ISREG(st.st_mode)) {
    if (S_ISDIR(st.st_mode)) throw UsageError(p + ": is a folder, not a file");
    direct_ = true;
    temp_path_ = p;
    return;
  }
  final_path_ = target;
  temp_path_ = final_path_ + ".tmp." + std::to_string(::getpid());
  register_temp_for_signal_cleanup(temp_path_);
}

AtomicOutput::~AtomicOutput() {
  if (direct_) return;
  if (!committed_) std::remove(temp_path_.c_str());
  unregister_temp_for_signal_cleanup(temp_path_);
}

void AtomicOutput::require_regular_file(const char* format) const {
  if (direct_)
    throw UsageError(final_path_ + ": " + format + " output needs a regular file (not a device, FIFO or /dev/stdout)");
}

void AtomicOutput::commit() {
  if (direct_) {
    committed_ = true;
    return;
  }
  if (std::rename(temp_path_.c_str(), final_path_.c_str()) != 0)
    throw Error("cannot rename " + temp_path_ + " to " + final_path_ + ": " + std::strerror(errno));
  committed_ = true;
}

void write_whole_file(const std::string& path, const std::string& text) {
  if (path == "-") {
    std::fwrite(text.data(), 1, text.size(), stdout);
    std::fflush(stdout);
    return;
  }
  AtomicOutput out(path);
  std::FILE* f = std::fopen(out.temp_path().c_str(), "wb");
  if (!f) throw Error("cannot write " + path + ": " + std::strerror(errno));
  const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  if (std::fclose(f) != 0 || !ok) throw Error("cannot write " + path + ": " + std::strerror(errno));
  out.commit();
}

}  // namespace gx
