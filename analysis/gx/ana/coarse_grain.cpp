#include "gx/ana/coarse_grain.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "gx/errors.hpp"

namespace gx::ana {

Grid3 Grid3::spanning(const Vec3& lo, const Vec3& hi, std::array<int, 3> n) {
  Grid3 g;
  g.n = n;
  for (int a = 0; a < 3; ++a) {
    if (n[a] < 1) throw UsageError("grid: need at least one point per axis");
    if (n[a] == 1) {
      g.origin[a] = 0.5 * (lo[a] + hi[a]);
      g.spacing[a] = 1;
    } else {
      g.origin[a] = lo[a];
      g.spacing[a] = (hi[a] - lo[a]) / (n[a] - 1);
    }
  }
  return g;
}

Slice2D CoarseGrainedField::central_slice(int axis, int which) const {
  if (axis < 0 || axis > 2) throw UsageError("central_slice: axis must be 0, 1 or 2");
  const std::vector<double>& f = which == 0 ? density : which == 2 ? weight : mean;
  Slice2D s;
  s.axis = axis;
  s.index = grid.n[axis] / 2;
  s.coordinate = grid.origin[axis] + s.index * grid.spacing[axis];
  const int ua = axis == 0 ? 1 : 0, va = axis == 2 ? 1 : 2;
  s.nu = grid.n[ua];
  s.nv = grid.n[va];
  s.values.resize(static_cast<std::size_t>(s.nu) * s.nv);
  for (int v = 0; v < s.nv; ++v)
    for (int u = 0; u < s.nu; ++u) {
      int ijk[3];
      ijk[axis] = s.index;
      ijk[ua] = u;
      ijk[va] = v;
      s.values[static_cast<std::size_t>(v) * s.nu + u] = f[grid.index(ijk[0], ijk[1], ijk[2])];
    }
  return s;
}

CoarseGrain::CoarseGrain(double cutoff_radii) : cutoff_(cutoff_radii) {
  if (!(cutoff_radii > 0) || !std::isfinite(cutoff_radii)) throw UsageError("coarse-graining: cutoff must be > 0");
}

double CoarseGrain::kernel(double d2, double r) {
  constexpr double kNorm = 0.063493635934240969;  // (2 pi)^{-3/2}
  return kNorm / (r * r * r) * std::exp(-d2 / (2.0 * r * r));
}

void CoarseGrain::set_particles(const Vec3List& positions, const std::vector<double>& radius,
                                const std::vector<double>& h) {
  const std::size_t n = positions.size();
  if (h.size() != n) throw InputError("", "coarse-graining: " + std::to_string(h.size()) + " values for " + std::to_string(n) + " particles");
  if (radius.size() != n && radius.size() != 1) throw InputError("", "coarse-graining: radius count must be 1 or N");
  pos_ = positions;
  h_ = h;
  r_.assign(n, radius.empty() ? 0.0 : radius[0]);
  if (radius.size() == n) r_ = radius;
  double rmax = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!(r_[i] > 0) || !std::isfinite(r_[i])) throw InputError("", "coarse-graining: particle index " + std::to_string(i) + " has a non-positive radius");
    if (!pos_[i].allFinite() || !std::isfinite(h_[i])) throw InputError("", "coarse-graining: particle index " + std::to_string(i) + " has a non-finite position or value");
    rmax = std::max(rmax, r_[i]);
  }
  cell_ = cutoff_ * (rmax > 0 ? rmax : 1.0);
  Vec3 hi = Vec3::Zero();
  lo_ = Vec3::Zero();
  if (n) {
    lo_ = hi = pos_[0];
    for (const auto& p : pos_) {
      lo_ = lo_.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
  }
  std::size_t ncell = 1;
  for (int a = 0; a < 3; ++a) {
    nc_[a] = static_cast<int>(std::clamp(std::floor((hi[a] - lo_[a]) / cell_) + 1, 1.0, 2048.0));
    ncell *= nc_[a];
  }
  std::vector<int32_t> cell(n);
  start_.assign(ncell + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    int c[3];
    for (int a = 0; a < 3; ++a) c[a] = std::clamp(static_cast<int>((pos_[i][a] - lo_[a]) / cell_), 0, nc_[a] - 1);
    cell[i] = (c[2] * nc_[1] + c[1]) * nc_[0] + c[0];
    ++start_[cell[i] + 1];
  }
  for (std::size_t c = 0; c < ncell; ++c) start_[c + 1] += start_[c];
  order_.resize(n);
  std::vector<int64_t> fill(start_.begin(), start_.end() - 1);
  for (std::size_t i = 0; i < n; ++i) order_[fill[cell[i]]++] = static_cast<int32_t>(i);
}

void CoarseGrain::evaluate(const Vec3List& points, std::vector<double>& density, std::vector<double>& weight) const {
  const std::size_t m = points.size();
  density.assign(m, 0.0);
  weight.assign(m, 0.0);
  if (pos_.empty()) return;
#pragma omp parallel for schedule(static)
  for (std::size_t q = 0; q < m; ++q) {
    const Vec3& P = points[q];
    int c[3];
    bool outside = false;
    for (int a = 0; a < 3; ++a) {
      const double u = std::floor((P[a] - lo_[a]) / cell_);
      if (u < -1.0 || u > nc_[a]) outside = true;  // more than one cell (>= cutoff) away
      c[a] = static_cast<int>(std::clamp(u, -2.0, nc_[a] + 1.0));
    }
    if (outside) continue;
    double sd = 0, sw = 0;
    for (int z = std::max(0, c[2] - 1); z <= std::min(nc_[2] - 1, c[2] + 1); ++z)
      for (int y = std::max(0, c[1] - 1); y <= std::min(nc_[1] - 1, c[1] + 1); ++y)
        for (int x = std::max(0, c[0] - 1); x <= std::min(nc_[0] - 1, c[0] + 1); ++x) {
          const std::size_t cell = (static_cast<std::size_t>(z) * nc_[1] + y) * nc_[0] + x;
          for (int64_t t = start_[cell]; t < start_[cell + 1]; ++t) {
            const int32_t i = order_[t];
            const double d2 = (P - pos_[i]).squaredNorm();
            const double w = cutoff_ * r_[i];
            if (d2 > w * w) continue;
            const double phi = kernel(d2, r_[i]);
            sd += h_[i] * phi;
            sw += phi;
          }
        }
    density[q] = sd;
    weight[q] = sw;
  }
}

CoarseGrainedField CoarseGrain::on_grid(const Grid3& grid) const {
  CoarseGrainedField f;
  f.grid = grid;
  Vec3List pts(grid.size());
  for (int k = 0; k < grid.n[2]; ++k)
    for (int j = 0; j < grid.n[1]; ++j)
      for (int i = 0; i < grid.n[0]; ++i) pts[grid.index(i, j, k)] = grid.point(i, j, k);
  evaluate(pts, f.density, f.weight);
  f.mean.resize(pts.size());
  for (std::size_t q = 0; q < pts.size(); ++q)
    f.mean[q] = f.weight[q] > 0 ? f.density[q] / f.weight[q] : std::numeric_limits<double>::quiet_NaN();
  return f;
}

}  // namespace gx::ana
