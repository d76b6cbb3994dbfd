#include "gx/ana/regions.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "gx/errors.hpp"

namespace gx::ana {

Regions::Regions(RegionOptions options) : opt_(options) {
  if (!(opt_.layer_gap_diameters >= 0) || !(opt_.top_column_diameters > 0))
    throw UsageError("regions: layer gap must be >= 0 and column width > 0");
}

std::size_t Regions::count(int32_t bit) const {
  return static_cast<std::size_t>(std::count_if(mask_.begin(), mask_.end(), [bit](int32_t m) { return (m & bit) != 0; }));
}
std::size_t Regions::count_core() const {
  return static_cast<std::size_t>(std::count(mask_.begin(), mask_.end(), 0));
}
std::size_t Regions::count_cw_and_bw() const {
  return static_cast<std::size_t>(std::count_if(mask_.begin(), mask_.end(), [](int32_t m) {
    return (m & kRegionCW) && (m & kRegionBW);
  }));
}

void Regions::compute(const Packing& p) {
  const std::size_t n = p.size();
  mask_.assign(n, kRegionCore);
  if (n == 0) return;
  if (p.radius.size() != n)
    throw InputError("", "regions: " + std::to_string(p.radius.size()) + " radii for " + std::to_string(n) + " particles");
  double sum = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!(p.radius[i] > 0) || !std::isfinite(p.radius[i]))
      throw InputError("", "particle index " + std::to_string(i) + " has a non-positive radius");
    sum += 2.0 * p.radius[i];
  }
  d_ = sum / n;
  const double gap = opt_.layer_gap_diameters * d_;
  const Container& c = p.container;
  if (c.kind == Container::Kind::none) return;

  if (c.kind == Container::Kind::cylinder) {
    const double R = c.cylinder.radius;
    if (!(R > 0)) throw InputError("", "regions: cylinder radius must be > 0");
    const bool lid = std::isfinite(c.cylinder.lid_z);
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3& r = p.position[i];
      const double ri = p.radius[i];
      int32_t m = 0;
      if (R - (std::hypot(r[0], r[1]) + ri) < gap) m |= kRegionCW;
      if (r[2] - ri < gap) m |= kRegionBW;
      if (lid && c.cylinder.lid_z - (r[2] + ri) < gap) m |= kRegionTop;
      mask_[i] = m;
    }
    if (!lid) top_from_surface(p, gap);
    return;
  }
  // Box.
  const Box& b = c.box;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3& r = p.position[i];
    const double ri = p.radius[i];
    int32_t m = 0;
    for (int a = 0; a < 2; ++a)
      if (!b.periodic[a] && (r[a] - ri - b.lo[a] < gap || b.hi[a] - (r[a] + ri) < gap)) m |= kRegionCW;
    if (!b.periodic[2] && r[2] - ri - b.lo[2] < gap) m |= kRegionBW;
    mask_[i] = m;
  }
  if (!b.periodic[2]) top_from_surface(p, gap);
}

void Regions::top_from_surface(const Packing& p, double gap) {
  const std::size_t n = p.size();
  const double w = opt_.top_column_diameters * d_;
  double x0 = std::numeric_limits<double>::infinity(), y0 = x0, x1 = -x0, y1 = -x0;
  for (const auto& r : p.position) {
    x0 = std::min(x0, r[0]);
    x1 = std::max(x1, r[0]);
    y0 = std::min(y0, r[1]);
    y1 = std::max(y1, r[1]);
  }
  const int nx = static_cast<int>(std::min(1e5, std::floor((x1 - x0) / w))) + 1;
  const int ny = static_cast<int>(std::min(1e5, std::floor((y1 - y0) / w))) + 1;
  if (static_cast<double>(nx) * ny > 1e8) throw InputError("", "regions: bed too wide for the top-surface grid");
  std::vector<double> top(static_cast<std::size_t>(nx) * ny, -std::numeric_limits<double>::infinity());
  std::vector<int32_t> col(n);
  for (std::size_t i = 0; i < n; ++i) {
    const int cx = std::clamp(static_cast<int>((p.position[i][0] - x0) / w), 0, nx - 1);
    const int cy = std::clamp(static_cast<int>((p.position[i][1] - y0) / w), 0, ny - 1);
    col[i] = cy * nx + cx;
    top[col[i]] = std::max(top[col[i]], p.position[i][2] + p.radius[i]);
  }
  for (std::size_t i = 0; i < n; ++i) {
    const int cx = col[i] % nx, cy = col[i] / nx;
    double s = -std::numeric_limits<double>::infinity();
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const int x = cx + dx, y = cy + dy;
        if (x < 0 || y < 0 || x >= nx || y >= ny) continue;
        s = std::max(s, top[y * nx + x]);
      }
    if (s - (p.position[i][2] + p.radius[i]) < gap) mask_[i] |= kRegionTop;
  }
}

}  // namespace gx::ana
