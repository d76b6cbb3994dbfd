#include "gx/ana/coordination.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "gx/errors.hpp"

namespace gx::ana {

Coordination::Coordination(CoordinationOptions options) : options_(options) {
  if (!(options_.gap_tolerance >= 0) || !std::isfinite(options_.gap_tolerance))
    throw UsageError("coordination: gap tolerance must be >= 0");
}

double Coordination::mean(const std::vector<uint8_t>& mask) const {
  double s = 0;
  std::size_t c = 0;
  for (std::size_t i = 0; i < z_.size() && i < mask.size(); ++i)
    if (mask[i]) {
      s += z_[i];
      ++c;
    }
  return c ? s / static_cast<double>(c) : std::numeric_limits<double>::quiet_NaN();
}

void Coordination::compute(const Vec3List& positions, const std::vector<double>& radii,
                           const Container& container) {
  const std::size_t n = positions.size();
  if (radii.size() != n)
    throw InputError("", "coordination: " + std::to_string(n) + " positions but " + std::to_string(radii.size()) +
                             " radii");
  double rmax = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!(radii[i] > 0) || !std::isfinite(radii[i]) || !std::isfinite(positions[i].squaredNorm()))
      throw InputError("", "coordination: particle " + std::to_string(i) + " has a bad position or radius");
    rmax = std::max(rmax, radii[i]);
  }
  z_.assign(n, 0);
  contacts_.clear();
  mean_ = 0;
  if (n == 0) return;
  const double tol = options_.gap_tolerance;
  const double cutoff = 2.0 * rmax * (1.0 + tol);

  // Grid over the data (periodic axes: the box, block size >= cutoff).
  std::array<bool, 3> per{false, false, false};
  Vec3 lo = positions[0], hi = positions[0];
  for (const auto& p : positions) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  Vec3 ext;
  if (container.kind == Container::Kind::box) {
    per = container.box.periodic;
    for (int a = 0; a < 3; ++a)
      if (per[a]) {
        lo[a] = container.box.lo[a];
        hi[a] = container.box.hi[a];
        if (!(hi[a] > lo[a])) throw InputError("", "coordination: box hi must exceed lo on every axis");
      }
  }
  Vec3List pos(positions.begin(), positions.end());
  for (std::size_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a)
      if (per[a]) {
        const double e = hi[a] - lo[a];
        double x = std::fmod(pos[i][a] - lo[a], e);
        if (x < 0) x += e;
        if (x >= e) x = 0;
        pos[i][a] = lo[a] + x;
      }
  std::array<int, 3> nb{};
  Vec3 h;
  for (int a = 0; a < 3; ++a) {
    ext[a] = std::max(hi[a] - lo[a], 0.0);
    int c = static_cast<int>(std::floor(ext[a] / cutoff));
    c = std::clamp(c, 1, 1024);
    nb[a] = c;
    h[a] = ext[a] > 0 ? ext[a] / c : 1.0;
  }
  auto coord = [&](const Vec3& p, int a) {
    return std::clamp(static_cast<int>(std::floor((p[a] - lo[a]) / h[a])), 0, nb[a] - 1);
  };
  const std::size_t nblocks = static_cast<std::size_t>(nb[0]) * nb[1] * nb[2];
  std::vector<int64_t> bstart(nblocks + 1, 0), pb(n), order(n);
  for (std::size_t i = 0; i < n; ++i) {
    pb[i] = coord(pos[i], 0) + nb[0] * (coord(pos[i], 1) + static_cast<int64_t>(nb[1]) * coord(pos[i], 2));
    ++bstart[pb[i] + 1];
  }
  for (std::size_t b = 0; b < nblocks; ++b) bstart[b + 1] += bstart[b];
  {
    std::vector<int64_t> fill(bstart.begin(), bstart.end() - 1);
    for (std::size_t i = 0; i < n; ++i) order[fill[pb[i]]++] = static_cast<int64_t>(i);
  }
  // Periodic images: how many box lengths the cutoff can span.
  std::array<int, 3> reach{1, 1, 1};
  for (int a = 0; a < 3; ++a)
    if (per[a]) reach[a] = static_cast<int>(std::ceil(cutoff / h[a]));
  const int nthreads = options_.threads > 0 ? options_.threads : omp_get_max_threads();
  std::vector<std::vector<std::pair<int64_t, int64_t>>> pairs(options_.store_contacts ? nthreads : 0);
#pragma omp parallel num_threads(nthreads)
  {
    const int tid = omp_get_thread_num();
#pragma omp for schedule(dynamic, 256)
    for (int64_t i = 0; i < static_cast<int64_t>(n); ++i) {
      const Vec3& xi = pos[i];
      int bc[3];
      for (int a = 0; a < 3; ++a) bc[a] = coord(xi, a);
      int cnt = 0;
      int lo_o[3], hi_o[3];
      for (int a = 0; a < 3; ++a) {
        lo_o[a] = per[a] ? -reach[a] : std::max(-1, -bc[a]);
        hi_o[a] = per[a] ? reach[a] : std::min(1, nb[a] - 1 - bc[a]);
      }
      for (int dz = lo_o[2]; dz <= hi_o[2]; ++dz)
        for (int dy = lo_o[1]; dy <= hi_o[1]; ++dy)
          for (int dx = lo_o[0]; dx <= hi_o[0]; ++dx) {
            const int off[3] = {dx, dy, dz};
            int cb[3];
            Vec3 shift = Vec3::Zero();
            for (int a = 0; a < 3; ++a) {
              int c = bc[a] + off[a];
              if (per[a]) {
                const int w = (c >= 0) ? c / nb[a] : -((-c + nb[a] - 1) / nb[a]);
                c -= w * nb[a];
                shift[a] = w * (hi[a] - lo[a]);
              }
              cb[a] = c;
            }
            const int64_t b = cb[0] + nb[0] * (cb[1] + static_cast<int64_t>(nb[1]) * cb[2]);
            for (int64_t m = bstart[b]; m < bstart[b + 1]; ++m) {
              const int64_t j = order[m];
              if (j == i && shift.isZero()) continue;
              const double dist = (pos[j] + shift - xi).norm();
              const double s = radii[i] + radii[j];
              if (dist - s < tol * s) {
                ++cnt;
                if (options_.store_contacts && i < j) pairs[tid].push_back({i, j});
              }
            }
          }
      z_[i] = cnt;
    }
  }
  double s = 0;
  for (int32_t z : z_) s += z;
  mean_ = s / static_cast<double>(n);
  for (auto& pv : pairs) contacts_.insert(contacts_.end(), pv.begin(), pv.end());
  std::sort(contacts_.begin(), contacts_.end());
}

}  // namespace gx::ana
