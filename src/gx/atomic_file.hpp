// Write-to-temporary-then-rename, so that no reader ever sees a half-written output and a failed
// or interrupted run leaves nothing under the final name.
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
  const std::string& final_path() const { return final_path_; }
  // Renames the temporary onto the final path; throws gx::Error on failure.
  void commit();

 private:
  std::string final_path_;
  std::string temp_path_;
  bool committed_ = false;
};

// Writes `text` to `path` through an AtomicOutput ("-" is standard output). For the small JSON
// summaries every tool's --json writes.
void write_text_file(const std::string& path, const std::string& text);

// Registers a temporary file to be removed if the process gets SIGINT/SIGTERM (then re-raises).
void register_temp_for_signal_cleanup(const std::string& path);
void unregister_temp_for_signal_cleanup(const std::string& path);

}  // namespace gx
