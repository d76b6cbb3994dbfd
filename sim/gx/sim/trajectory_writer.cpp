#include "gx/sim/trajectory_writer.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <cmath>
#include <numeric>

#include "gx/ana/order_analysis.hpp"
#include "gx/errors.hpp"

namespace gx::sim {

double global_packing_fraction(const DemSystem& sys) {
  const auto& p = sys.particles();
  const double zb = sys.walls().bottom.z(sys.time());
  double top = 0.0, vol = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    top = std::max(top, p.z[i] + p.radius[i] - zb);
    vol += 4.0 / 3.0 * kPi * p.radius[i] * p.radius[i] * p.radius[i];
  }
  if (sys.walls().lid.present) top = sys.walls().lid.z - zb;
  const double R = sys.walls().cylinder.radius;
  return top > 0 ? vol / (kPi * R * R * top) : 0.0;
}

Packing make_frame(const DemSystem& sys, int stage, double periods, bool with_order) {
  const auto& p = sys.particles();
  const std::size_t n = p.size();
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return p.id[a] < p.id[b]; });
  const double zb = sys.walls().bottom.z(sys.time());
  Packing f;
  f.position.resize(n);
  f.velocity.resize(n);
  f.radius.resize(n);
  f.id.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = order[k];
    f.position[k] = Vec3(p.x[i], p.y[i], p.z[i] - zb);
    f.velocity[k] = Vec3(p.vx[i], p.vy[i], p.vz[i]);
    f.radius[k] = p.radius[i];
    f.id[k] = p.id[i];
  }
  f.step = sys.step_count();
  f.time = sys.time();
  f.container = Container::make_cylinder(sys.walls().cylinder.radius);
  if (sys.walls().lid.present) {
    f.container.cylinder.lid_z = sys.walls().lid.z - zb;
  }
  f.provenance.tool = "demsim";
  if (with_order) {
    ana::OrderAnalysis oa;
    oa.compute(f);
    oa.attach_to(f);
  }
  f.observables["packing_fraction"] = global_packing_fraction(sys);
  f.observables["kinetic_energy"] = sys.kinetic_energy();
  f.observables["periods"] = periods;
  f.observables["stage"] = stage;
  f.observables["max_overlap"] = sys.force_stats().max_overlap;
  f.units["kinetic_energy"] = "J";
  f.units["max_overlap"] = "m";
  return f;
}

const std::string& TrajectoryWriter::working_path() {
  if (working_.empty()) {
    std::error_code ec;
    const std::string part = path_ + ".part";
    // A resumed run continues the file it was writing; a new run spares an existing output.
    const bool use_part = resume_ ? std::filesystem::exists(part, ec) : std::filesystem::exists(path_, ec);
    working_ = use_part ? part : path_;
  }
  return working_;
}

void TrajectoryWriter::append(const Packing& frame) {
  if (!writer_) {
    writer_ = std::make_unique<H5mdStreamWriter>(working_path(), frame, parameters_, !resume_, resume_frames_);
  }
  writer_->append(frame);
  ++frames_;
}

void TrajectoryWriter::close() {
  if (writer_) writer_->close();
  writer_.reset();
}

void TrajectoryWriter::finish() {
  close();
  const std::string& w = working_path();
  if (w != path_ && std::rename(w.c_str(), path_.c_str()) != 0)
    throw Error("cannot rename " + w + " to " + path_ + ": " + std::strerror(errno));
}

}  // namespace gx::sim
