#include "gx/study/run_status.hpp"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "gx/errors.hpp"

namespace gx::study {

namespace fs = std::filesystem;

namespace {

struct LogScan {
  bool exists = false, error = false, interrupted = false, done = false;
  long long periods_done = -1;
  double age_s = 0;
  std::string last_error;
};

// demsim's progress lines end in '\r' or '\n': both split lines here.
LogScan scan_log(const fs::path& p) {
  LogScan s;
  std::ifstream in(p, std::ios::binary);
  if (!in) return s;
  s.exists = true;
  std::error_code ec;
  const auto mtime = fs::last_write_time(p, ec);
  if (!ec) s.age_s = std::chrono::duration<double>(fs::file_time_type::clock::now() - mtime).count();
  std::ostringstream all;
  all << in.rdbuf();
  std::string line;
  std::istringstream lines(all.str());
  while (std::getline(lines, line)) {
    std::istringstream parts(line);
    std::string piece;
    while (std::getline(parts, piece, '\r')) {
      if (piece.find("error:") != std::string::npos || piece.find("bad input:") != std::string::npos) {
        s.error = true;
        s.last_error = piece;
      }
      if (piece.find("interrupted") != std::string::npos) s.interrupted = true;
      if (piece.find("gx-study: resuming") != std::string::npos || piece.find("gx-study: starting") != std::string::npos)
        s.interrupted = s.error = false;  // a new attempt
      if (piece.find("demsim: wrote ") != std::string::npos) s.done = true;
      const auto at = piece.find("periods ");
      long long a = 0, b = 0;
      if (at != std::string::npos && std::sscanf(piece.c_str() + at, "periods %lld/%lld", &a, &b) == 2)
        s.periods_done = a;
    }
  }
  return s;
}

// The first error line of a run's analysis logs (frames/K.log, attach.log), "" when none.
std::string analysis_error(const fs::path& d) {
  std::vector<fs::path> logs = {d / "attach.log"};
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(d / "frames", ec))
    if (e.path().extension() == ".log") logs.push_back(e.path());
  for (const auto& p : logs) {
    const LogScan s = scan_log(p);
    if (s.error) return p.filename().string() + ": " + s.last_error;
  }
  return "";
}

JobStatus job_status(const fs::path& d, const std::string& kind, const std::string& hash, const std::string& label,
                     long long periods, double stale) {
  JobStatus j;
  j.kind = kind;
  j.hash = hash;
  j.label = label;
  j.periods = periods;
  const bool is_run = kind == "run";
  const fs::path raw = d / (is_run ? "demsim.h5" : "bed.h5");
  const LogScan log = scan_log(d / (is_run ? "vibrate.log" : "settle.log"));
  j.checkpoint = fs::exists(d / (is_run ? "demsim.h5.ckpt" : "bed.h5.ckpt"));
  j.periods_done = std::max(0LL, log.periods_done);
  if (is_run && fs::exists(d / "sim.h5")) {
    j.state = "done";
  } else if (fs::exists(raw)) {
    j.state = is_run ? "analysing" : "done";
    if (is_run)
      if (const std::string err = analysis_error(d); !err.empty()) j.state = "failed", j.detail = err;
  } else if (!log.exists) {
    j.state = "to-do";
  } else if (log.error || log.interrupted || log.age_s > stale) {
    j.state = "failed";
    j.detail = log.error ? log.last_error : log.interrupted ? "interrupted" : "no progress for " +
                                                                                 std::to_string(int(log.age_s)) + " s";
  } else {
    j.state = "running";
  }
  if (j.state == "done" || j.state == "analysing") j.periods_done = periods;
  return j;
}

}  // namespace

nlohmann::json read_plan(const std::string& dir) {
  const fs::path path = fs::path(dir) / "study.json";
  std::ifstream in(path);
  if (!in) throw InputError(dir, "no study.json: not a study folder (gx-study run STUDY.toml -o " + dir + ")");
  nlohmann::json plan;
  try {
    plan = nlohmann::json::parse(in);
    auto hex12 = [](const std::string& h) {
      return h.size() == 12 && h.find_first_not_of("0123456789abcdef") == std::string::npos;
    };
    for (const char* k : {"runs", "beds"})
      for (const auto& [h, e] : plan.at(k).items())
        if (!hex12(h) || !e.is_object()) throw InputError(path.string(), std::string(k) + ": bad entry " + h);
    for (const auto& h : plan.at("run_order"))
      if (!plan.at("runs").contains(h.get<std::string>()))
        throw InputError(path.string(), "run_order names a run that is not in runs: " + h.get<std::string>());
    for (const auto& [h, e] : plan.at("runs").items()) {
      if (!plan.at("beds").contains(e.at("bed").get<std::string>()))
        throw InputError(path.string(), "run " + h + " names a bed that is not in beds");
      e.at("label").get<std::string>();
      e.at("periods").get<long long>();
      for (const auto& [k, v] : e.at("axes").items()) v.get<std::string>();
    }
    for (const auto& a : plan.at("axes"))
      if (a.at("values").get<std::vector<std::string>>().empty()) throw InputError(path.string(), "an axis without values");
    plan.at("report").at("geometry_axis").get<std::string>();
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path.string(), std::string("not a gx-study plan: ") + e.what());
  }
  return plan;
}

void StudyStatus::compute(const std::string& dir) {
  const fs::path root(dir);
  const nlohmann::json plan = read_plan(dir);
  const std::string where = (root / "study.json").string();
  study_ = plan.value("study", std::string("study"));
  jobs_.clear();
  try {
    for (const auto& [hash, b] : plan.at("beds").items())
      jobs_.push_back(job_status(root / "beds" / hash, "bed", hash, "settled bed", 0, stale_));
    for (const auto& hash : plan.at("run_order")) {
      const auto& r = plan.at("runs").at(hash.get<std::string>());
      jobs_.push_back(job_status(root / "runs" / hash.get<std::string>(), "run", hash, r.at("label"),
                                 r.at("periods").get<long long>(), stale_));
    }
  } catch (const nlohmann::json::exception& e) {
    throw InputError(where, std::string("not a gx-study plan: ") + e.what());
  }
}

std::size_t StudyStatus::count(const std::string& kind, const std::string& state) const {
  std::size_t n = 0;
  for (const auto& j : jobs_) n += j.kind == kind && j.state == state;
  return n;
}

std::string StudyStatus::table() const {
  std::ostringstream o;
  std::size_t runs = 0;
  for (const auto& j : jobs_) runs += j.kind == "run";
  o << study_ << ": " << runs << " runs: " << count("run", "done") << " done, " << count("run", "analysing")
    << " analysing, " << count("run", "running") << " running, " << count("run", "failed") << " failed, "
    << count("run", "to-do") << " to do\n";
  o << "kind  state      periods      hash          label\n";
  for (const auto& j : jobs_) {
    char buf[64];
    if (j.kind == "run")
      std::snprintf(buf, sizeof buf, "%lld/%lld", j.periods_done, j.periods);
    else
      std::snprintf(buf, sizeof buf, "-");
    char line[256];
    std::snprintf(line, sizeof line, "%-5s %-10s %-12s %-13s ", j.kind.c_str(), j.state.c_str(), buf, j.hash.c_str());
    o << line << j.label;
    if (j.checkpoint && j.state != "done") o << "  [checkpoint]";
    if (!j.detail.empty()) o << "  (" << j.detail << ")";
    o << "\n";
  }
  return o.str();
}

nlohmann::json StudyStatus::to_json() const {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& j : jobs_)
    a.push_back({{"kind", j.kind}, {"hash", j.hash}, {"label", j.label}, {"state", j.state},
                 {"periods_done", j.periods_done}, {"periods", j.periods}, {"checkpoint", j.checkpoint},
                 {"detail", j.detail}});
  return {{"study", study_}, {"jobs", a}};
}

}  // namespace gx::study
