#include "gx/cmp/side_metrics.hpp"

#include <filesystem>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "gx/errors.hpp"
#include "gx/formats.hpp"

namespace gx::cmp {
namespace {

const char* const kRealFields[] = {"q6", "w4", "s6", "f6"};
const char* const kIntFields[] = {"class", "region"};

std::string format_of(const std::string& path) {
  auto ends = [&](const char* s) {
    const std::string e(s);
    if (path.size() < e.size()) return false;
    std::string tail = path.substr(path.size() - e.size());
    std::transform(tail.begin(), tail.end(), tail.begin(), [](unsigned char c) { return std::tolower(c); });
    return tail == e;
  };
  if (ends(".h5") || ends(".hdf5") || ends(".h5md")) return "h5md";
  if (ends(".xyz") || ends(".extxyz")) return "xyz";
  if (ends(".csv")) return "csv";
  return "lammps-dump";
}

std::string describe(const Container& c) {
  char buf[256];
  switch (c.kind) {
    case Container::Kind::cylinder:
      std::snprintf(buf, sizeof buf, "cylinder R=%g H=%g", c.cylinder.radius, c.cylinder.height);
      return buf;
    case Container::Kind::box:
      std::snprintf(buf, sizeof buf, "box [%g,%g]x[%g,%g]x[%g,%g]%s", c.box.lo.x(), c.box.hi.x(), c.box.lo.y(),
                    c.box.hi.y(), c.box.lo.z(), c.box.hi.z(), c.periodic() ? " periodic" : "");
      return buf;
    default:
      return "none";
  }
}

std::string frame_name(std::size_t k) { return "frame " + std::to_string(k); }

}  // namespace

bool has_stored_metrics(const Packing& p) {
  const std::size_t n = p.position.empty() ? p.radius.size() : p.position.size();
  for (const char* f : kRealFields) {
    auto it = p.fields.find(f);
    if (it == p.fields.end() || it->second.size() != n || n == 0) return false;
  }
  for (const char* f : kIntFields) {
    auto it = p.int_fields.find(f);
    if (it == p.int_fields.end() || it->second.size() != n) return false;
  }
  return true;
}

double mean_diameter(const Packing& p) {
  if (p.radius.empty()) return 0.0;
  double s = 0.0;
  for (double r : p.radius) s += r;
  return 2.0 * s / static_cast<double>(p.radius.size());
}

SideFrame side_frame_from_packing(const Packing& p, std::size_t frame_index, const std::string& source) {
  if (!has_stored_metrics(p))
    throw InputError(source, frame_name(frame_index) + " lacks the metrics q6 w4 s6 f6 class region");
  const auto& q6 = p.fields.at("q6");
  const auto& w4 = p.fields.at("w4");
  const auto& s6 = p.fields.at("s6");
  const auto& f6 = p.fields.at("f6");
  const auto& cls = p.int_fields.at("class");
  const auto& reg = p.int_fields.at("region");
  const std::size_t n = q6.size();
  SideFrame out;
  out.frame_index = frame_index;
  out.step = p.step;
  out.time = p.time;
  out.n_total = n;
  if (auto st = p.observables.find("stage"); st != p.observables.end()) {
    const double v = st->second;
    if (v == 0.0 || v == 1.0 || v == 2.0) out.stage = static_cast<int>(v);
  }
  double sum = 0, sum_cw = 0, sum_bw = 0, sum_core = 0;
  std::size_t n_cw = 0, n_bw = 0, n_core = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!p.flags.empty() && (p.flags[i] & kFlagCut)) continue;  // cut: a neighbour, never a statistic
    if (!std::isfinite(q6[i]) || !std::isfinite(w4[i]) || !std::isfinite(s6[i]) || !std::isfinite(f6[i]))
      throw InputError(source, frame_name(frame_index) + ": non-finite metric value at particle " +
                                   std::to_string(p.id.size() == n ? p.id[i] : static_cast<int64_t>(i)));
    out.q6.push_back(q6[i]);
    out.w4.push_back(w4[i]);
    out.s6.push_back(s6[i]);
    out.f6.push_back(f6[i]);
    out.cls.push_back(cls[i]);
    out.region.push_back(reg[i]);
    out.source_index.push_back(i);
    sum += f6[i];
    if (reg[i] & gx::ana::kRegionCW) sum_cw += f6[i], ++n_cw;
    if (reg[i] & gx::ana::kRegionBW) sum_bw += f6[i], ++n_bw;
    if (reg[i] == gx::ana::kRegionCore) sum_core += f6[i], ++n_core;
  }
  if (out.s6.empty()) throw InputError(source, frame_name(frame_index) + ": no particle left after the cut exclusions");
  const double nan = std::nan("");
  out.F6 = sum / static_cast<double>(out.size());
  out.F6_cw = n_cw ? sum_cw / n_cw : nan;
  out.F6_bw = n_bw ? sum_bw / n_bw : nan;
  out.F6_core = n_core ? sum_core / n_core : nan;
  return out;
}

void SideLoader::load(const std::string& path) { load(std::vector<std::string>{path}); }

void SideLoader::load(const std::vector<std::string>& paths) {
  ReadOptions ro;
  ro.length_unit = options_.length_unit;
  ro.default_radius = options_.default_radius;
  Trajectory t = read_any(paths, ro);
  const std::string label =
      paths.size() == 1 ? paths.front() : paths.front() + " (and " + std::to_string(paths.size() - 1) + " more)";
  load(std::move(t), label);
  // The checksum of the file read; a pattern or a list of dump files has none of its own.
  std::error_code ec;
  if (paths.size() == 1 && std::filesystem::is_regular_file(paths.front(), ec)) info_.sha256 = sha256_file(paths.front());
}

void SideLoader::load(Trajectory traj, const std::string& path) {
  info_ = SideInfo{};
  info_.path = path;
  info_.format = format_of(path);
  info_.parameters = traj.parameters;
  if (traj.frames.empty()) throw InputError(path, "empty trajectory (no frames)");
  const std::size_t T = traj.frames.size();
  info_.n_frames = T;
  // Validate cheaply before the expensive part so that bad input fails fast with a clear message.
  for (std::size_t k = 0; k < T; ++k) {
    const Packing& p = traj.frames[k];
    const bool stored = has_stored_metrics(p);
    if (p.position.empty() && !stored)
      throw InputError(path, frame_name(k) + " has neither particle positions nor stored metrics (q6 w4 s6 f6 class region)");
    if (p.position.empty() && p.radius.empty()) throw InputError(path, frame_name(k) + " has no particles");
    for (std::size_t i = 0; i < p.position.size(); ++i)
      if (!p.position[i].allFinite())
        throw InputError(path, frame_name(k) + ": non-finite position (NaN/Inf) at particle " +
                                   std::to_string(p.id.size() > i ? p.id[i] : static_cast<int64_t>(i)));
    for (double r : p.radius)
      if (!std::isfinite(r) || !(r > 0.0)) throw InputError(path, frame_name(k) + ": non-finite or non-positive radius");
    if (!std::isfinite(p.time)) throw InputError(path, frame_name(k) + ": non-finite time");
  }
  frames_.assign(T, SideFrame{});
  std::vector<std::string> errors(T);
  bool all_reused = true;
  // Frames are independent: parallel over frames (OrderAnalysis's own loops then run serially).
#pragma omp parallel for schedule(dynamic) reduction(&& : all_reused)
  for (long k = 0; k < static_cast<long>(T); ++k) {
    try {
      Packing& p = traj.frames[k];
      const bool stored = has_stored_metrics(p);
      if (!stored) {
        gx::ana::OrderAnalysis oa(options_.order);
        oa.compute(p);
        oa.attach_to(p);
      }
      frames_[k] = side_frame_from_packing(p, static_cast<std::size_t>(k), path);
      frames_[k].metrics_reused = stored;
      all_reused = all_reused && stored;
    } catch (const std::exception& e) {
      errors[k] = e.what();
    }
  }
  for (std::size_t k = 0; k < T; ++k)
    if (!errors[k].empty()) {
      // InputError messages already name the file; keep them as they are.
      const std::string prefix = path + ": ";
      const std::string& m = errors[k];
      throw InputError(path, m.compare(0, prefix.size(), prefix) == 0 ? m.substr(prefix.size()) : frame_name(k) + ": " + m);
    }
  const Packing& first = traj.frames.front();
  info_.n_particles = first.position.empty() ? first.radius.size() : first.position.size();
  info_.n_included_first = frames_.front().size();
  info_.mean_diameter = mean_diameter(first);
  info_.length_unit = first.length_unit;
  info_.container = describe(first.container);
  info_.geometry = first.container;
  info_.provenance = first.provenance;
  info_.metrics_reused = all_reused;
  if (options_.keep_packings)
    packings_ = std::move(traj.frames);
  else
    packings_.clear();
}

}  // namespace gx::cmp
