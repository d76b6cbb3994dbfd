// Helpers shared by the segmentation tests: synthetic scans with truth, and matching detections.
#pragma once
#include <cmath>
#include <vector>

#include "gx/seg/seg_pipeline.hpp"
#include "gx/seg/synth_render.hpp"
#include "gx/seg/synthetic_packing.hpp"

namespace segtest {

struct Match {
  int truth_inside = 0, found_inside = 0, matched = 0;
  double rms_interior = 0;   // beads fully inside, not wall
  double rms_wall = 0;       // fully inside, truth touching the wall
  int n_interior = 0, n_wall = 0;
  double recall() const { return truth_inside ? double(matched) / truth_inside : 1.0; }
  double precision() const { return found_inside ? double(matched) / found_inside : 1.0; }
};

// Greedy nearest matching within 0.5 r; "inside" = centre inside the volume.
inline Match match(const gx::seg::SynthTruth& t, const std::vector<gx::seg::Bead>& beads, const gx::seg::Volume& v) {
  Match m;
  auto inside = [&](const gx::Vec3& c) {
    return c.x() >= -0.5 && c.y() >= -0.5 && c.z() >= -0.5 && c.x() <= v.nx - 0.5 && c.y() <= v.ny - 0.5 && c.z() <= v.nz - 0.5;
  };
  auto full = [&](const gx::Vec3& c, double r) {
    return c.x() - r >= -0.5 && c.y() - r >= -0.5 && c.z() - r >= -0.5 && c.x() + r <= v.nx - 0.5 && c.y() + r <= v.ny - 0.5 && c.z() + r <= v.nz - 0.5;
  };
  std::vector<char> used(beads.size(), 0);
  double s_in = 0, s_w = 0;
  for (std::size_t i = 0; i < t.id.size(); ++i) {
    const gx::Vec3& c = t.centre_vox[i];
    if (!inside(c)) continue;
    ++m.truth_inside;
    int best = -1;
    double bd = 0.5 * t.radius_vox[i];
    for (std::size_t j = 0; j < beads.size(); ++j) {
      if (used[j]) continue;
      double d = (beads[j].fit.centre - c).norm();
      if (d < bd) { bd = d; best = int(j); }
    }
    if (best < 0) continue;
    used[best] = 1;
    ++m.matched;
    if (full(c, t.radius_vox[i])) {
      const double rho = std::hypot(c.x() - t.axis_x, c.y() - t.axis_y);
      const bool wall = t.container_radius_vox > 0 && rho + t.radius_vox[i] > t.container_radius_vox - 0.5;
      if (wall) { s_w += bd * bd; ++m.n_wall; } else { s_in += bd * bd; ++m.n_interior; }
    }
  }
  for (const auto& b : beads) m.found_inside += inside(b.fit.centre);
  m.rms_interior = m.n_interior ? std::sqrt(s_in / m.n_interior) : 0;
  m.rms_wall = m.n_wall ? std::sqrt(s_w / m.n_wall) : 0;
  return m;
}

inline gx::Packing small_packing(int n, uint64_t seed) {
  gx::seg::SyntheticPackingParams sp;
  sp.n = n;
  sp.seed = seed;
  return gx::seg::make_synthetic_packing(sp);
}

}  // namespace segtest
