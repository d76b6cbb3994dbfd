// Write-to-temporary-then-rename, so that no reader ever sees a half-written output and a failed
// or interrupted run leaves nothing under the final name. Only regular files are replaced:
//  - a symlink to a file: the temporary lives beside the target and replaces it; the link stays;
//  - a dangling symlink: refused (UsageError), never replaced by a file;
//  - anything that is not a regular file (/dev/stdout, /dev/null, a FIFO, a device, a socket) and
//    every path under /dev or /proc: written straight through (direct(): temp_path() is the path
//    itself, commit() does nothing, a failure leaves what was written).
#pragma once
#include <string>

namespace gx {

class AtomicOutput {
 public:
  // The temporary lives beside `final_path` (same filesystem, so rename is atomic).
  explicit AtomicOutput(std::string final_path);
  AtomicOutput(const AtomicOutput&) = delete;
  AtomicOutput& operator=(const AtomicOutput&) = delete;
  ~AtomicOutput();  // removes the temporary unless commit() succeeded

  const std::string& temp_path() const { return temp_path_; }
  // True when the output is written straight through (not a regular file, see above).
  bool direct() const { return direct_; }
  // For formats that seek (HDF5, TIFF, checkpoints): UsageError when the output is not a regular file.
  void require_regular_file(const char* format) const;
  const std::string& final_path() const { return final_path_; }
  // Renames the temporary onto the final path; throws gx::Error on failure.
  void commit();

 private:
  std::string final_path_;
  std::string temp_path_;
  bool committed_ = false;
  bool direct_ = false;
};

// Writes `bytes` to `path` through an AtomicOutput ("-" is standard output): the small outputs
// written in one piece (every tool's --json summary, the QA PNGs).
void write_whole_file(const std::string& path, const std::string& bytes);

// Registers a temporary file to be removed if the process gets SIGINT/SIGTERM (then re-raises).
void register_temp_for_signal_cleanup(const std::string& path);
void unregister_temp_for_signal_cleanup(const std::string& path);

}  // namespace gx
