// gx-study status: where each bed and run of a study folder stands, from the files the workflow
// leaves (study_plan.hpp "Layout"):
//   done      runs/H/sim.h5 exists (vibrated, every frame analysed and attached)
//   analysing runs/H/demsim.h5 exists, sim.h5 not yet (failed when a frame's analyze or the attach
//             step logged an error)
//   running   the demsim log was written in the last `stale_seconds` (default 600 s) and holds no
//             error and no interruption
//   failed    the log ends in an error, an interruption (then the next `gx-study run` resumes it
//             from its checkpoint), or has been silent for longer than stale_seconds
//   to-do     nothing started
// Progress in periods: the last "periods a/b" demsim printed into the log (vibrate.log).
#pragma once
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace gx::study {

struct JobStatus {
  std::string kind;   // "bed" or "run"
  std::string hash, label, state;
  long long periods_done = 0, periods = 0;
  bool checkpoint = false;  // a checkpoint to resume from exists
  std::string detail;       // the log's last error line, when failed
};

// DIR/study.json, parsed and checked: InputError naming it when it is missing, not JSON, or not a
// plan (runs, beds and run_order with 12-hex-digit hashes, run_order within runs).
nlohmann::json read_plan(const std::string& dir);

class StudyStatus {
 public:
  explicit StudyStatus(double stale_seconds = 600) : stale_(stale_seconds) {}
  // Reads DIR/study.json and the run folders. InputError when DIR holds no study.json.
  void compute(const std::string& dir);
  const std::vector<JobStatus>& jobs() const { return jobs_; }
  std::size_t count(const std::string& kind, const std::string& state) const;
  std::string table() const;  // the text gx-study status prints
  nlohmann::json to_json() const;

 private:
  double stale_;
  std::string study_;
  std::vector<JobStatus> jobs_;
};

}  // namespace gx::study
