#include "gx/sim/neighbour_list.hpp"

#include <algorithm>
#include <cmath>

namespace gx::sim {

NeighbourList::Grid NeighbourList::make_grid(const ParticleData& p) const {
  Grid g{};
  const std::size_t n = p.size();
  double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300}, rmax = 0.0;
  const double* c[3] = {p.x.data(), p.y.data(), p.z.data()};
  for (std::size_t i = 0; i < n; ++i) {
    for (int d = 0; d < 3; ++d) {
      lo[d] = std::min(lo[d], c[d][i]);
      hi[d] = std::max(hi[d], c[d][i]);
    }
    rmax = std::max(rmax, p.radius[i]);
  }
  const double cell = 2.0 * rmax + skin_;
  g.inv_cell = 1.0 / cell;
  for (int d = 0; d < 3; ++d) {
    g.lo[d] = n ? lo[d] : 0.0;
    const double ext = n ? hi[d] - lo[d] : 0.0;
    // Cap the grid so that a runaway particle cannot make it explode in memory.
    g.n[d] = std::max(1, std::min(1024, static_cast<int>(std::floor(ext * g.inv_cell)) + 1));
  }
  return g;
}

namespace {
inline int cell_coord(double v, double lo, double inv, int n) {
  int c = static_cast<int>((v - lo) * inv);
  return c < 0 ? 0 : (c >= n ? n - 1 : c);
}
}  // namespace

std::vector<uint32_t> NeighbourList::spatial_order(const ParticleData& p) const {
  const Grid g = make_grid(p);
  const std::size_t n = p.size();
  const std::size_t ncell = static_cast<std::size_t>(g.n[0]) * g.n[1] * g.n[2];
  std::vector<uint32_t> cell_of(n), count(ncell + 1, 0), order(n);
  for (std::size_t i = 0; i < n; ++i) {
    const int cx = cell_coord(p.x[i], g.lo[0], g.inv_cell, g.n[0]);
    const int cy = cell_coord(p.y[i], g.lo[1], g.inv_cell, g.n[1]);
    const int cz = cell_coord(p.z[i], g.lo[2], g.inv_cell, g.n[2]);
    cell_of[i] = static_cast<uint32_t>((static_cast<std::size_t>(cz) * g.n[1] + cy) * g.n[0] + cx);
    ++count[cell_of[i] + 1];
  }
  for (std::size_t c = 0; c < ncell; ++c) count[c + 1] += count[c];
  for (std::size_t i = 0; i < n; ++i) order[count[cell_of[i]]++] = static_cast<uint32_t>(i);
  return order;
}

void NeighbourList::build(const ParticleData& p) {
  const Grid g = make_grid(p);
  const std::size_t n = p.size();
  const std::size_t ncell = static_cast<std::size_t>(g.n[0]) * g.n[1] * g.n[2];
  std::vector<uint32_t> cell_start(ncell + 1, 0), cell_of(n), members(n);
  for (std::size_t i = 0; i < n; ++i) {
    const int cx = cell_coord(p.x[i], g.lo[0], g.inv_cell, g.n[0]);
    const int cy = cell_coord(p.y[i], g.lo[1], g.inv_cell, g.n[1]);
    const int cz = cell_coord(p.z[i], g.lo[2], g.inv_cell, g.n[2]);
    cell_of[i] = static_cast<uint32_t>((static_cast<std::size_t>(cz) * g.n[1] + cy) * g.n[0] + cx);
    ++cell_start[cell_of[i] + 1];
  }
  for (std::size_t c = 0; c < ncell; ++c) cell_start[c + 1] += cell_start[c];
  {
    std::vector<uint32_t> fill(cell_start.begin(), cell_start.end() - 1);
    for (std::size_t i = 0; i < n; ++i) members[fill[cell_of[i]]++] = static_cast<uint32_t>(i);
  }
  start_.assign(n + 1, 0);
  nbr_.clear();
  nbr_.reserve(n * 8);
  for (std::size_t i = 0; i < n; ++i) {
    const uint32_t c = cell_of[i];
    const int cx = static_cast<int>(c % g.n[0]);
    const int cy = static_cast<int>((c / g.n[0]) % g.n[1]);
    const int cz = static_cast<int>(c / (static_cast<std::size_t>(g.n[0]) * g.n[1]));
    const double xi = p.x[i], yi = p.y[i], zi = p.z[i], ri = p.radius[i];
    for (int dz = -1; dz <= 1; ++dz) {
      const int z = cz + dz;
      if (z < 0 || z >= g.n[2]) continue;
      for (int dy = -1; dy <= 1; ++dy) {
        const int y = cy + dy;
        if (y < 0 || y >= g.n[1]) continue;
        for (int dx = -1; dx <= 1; ++dx) {
          const int x = cx + dx;
          if (x < 0 || x >= g.n[0]) continue;
          const std::size_t cc = (static_cast<std::size_t>(z) * g.n[1] + y) * g.n[0] + x;
          for (uint32_t k = cell_start[cc]; k < cell_start[cc + 1]; ++k) {
            const uint32_t j = members[k];
            if (j <= i) continue;
            const double ddx = xi - p.x[j], ddy = yi - p.y[j], ddz = zi - p.z[j];
            const double cut = ri + p.radius[j] + skin_;
            if (ddx * ddx + ddy * ddy + ddz * ddz < cut * cut) nbr_.push_back(j);
          }
        }
      }
    }
    // Members are visited cell by cell; sort each row so the pair order is canonical.
    std::sort(nbr_.begin() + start_[i], nbr_.end());
    start_[i + 1] = static_cast<uint32_t>(nbr_.size());
  }
  ref_.resize(3 * n);
  for (std::size_t i = 0; i < n; ++i) {
    ref_[3 * i] = p.x[i];
    ref_[3 * i + 1] = p.y[i];
    ref_[3 * i + 2] = p.z[i];
  }
  ++builds_;
}

bool NeighbourList::needs_rebuild(const ParticleData& p) const {
  const std::size_t n = p.size();
  if (ref_.size() != 3 * n) return true;
  const double lim2 = 0.25 * skin_ * skin_;
  for (std::size_t i = 0; i < n; ++i) {
    const double dx = p.x[i] - ref_[3 * i], dy = p.y[i] - ref_[3 * i + 1], dz = p.z[i] - ref_[3 * i + 2];
    if (dx * dx + dy * dy + dz * dz > lim2) return true;
  }
  return false;
}

}  // namespace gx::sim
