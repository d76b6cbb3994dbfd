#include "gx/seg/synthetic_packing.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <unordered_map>

#include "gx/errors.hpp"

namespace gx::seg {

Packing make_synthetic_packing(const SyntheticPackingParams& p) {
  if (p.n <= 0 || !(p.radius > 0)) throw UsageError("synthetic packing needs n > 0 and radius > 0");
  std::mt19937_64 rng(p.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const int n = p.n;
  std::vector<double> r0(n);
  double vol = 0, rmax = 0;
  for (int i = 0; i < n; ++i) {
    double g = std::clamp(gauss(rng), -2.0, 2.0);
    r0[i] = p.radius * std::max(0.3, 1.0 + p.polydispersity * g);
    vol += 4.0 / 3.0 * M_PI * r0[i] * r0[i] * r0[i];
    rmax = std::max(rmax, r0[i]);
  }
  double rc = p.container_radius;
  if (!(rc > 0)) rc = std::cbrt(vol / (2.0 * p.target_fraction * M_PI));  // bed height ~ container diameter
  if (rc < 2 * rmax) throw UsageError("container radius too small for the beads");
  const double height = vol / (p.target_fraction * M_PI * rc * rc);
  Vec3List x(n);
  for (int i = 0; i < n; ++i) {
    double rr = (rc - r0[i]) * std::sqrt(uni(rng)), th = 2 * M_PI * uni(rng);
    x[i] = Vec3(rr * std::cos(th), rr * std::sin(th), r0[i] + (height - 2 * r0[i]) * uni(rng));
  }
  const double cell = 2.0 * rmax;
  auto key = [&](int a, int b, int c) { return (int64_t(a) * 73856093) ^ (int64_t(b) * 19349663) ^ (int64_t(c) * 83492791); };
  std::vector<double> r(n);
  double max_ov = 0;
  const int stages = 50;
  for (int it = 0; it < stages + p.max_iterations; ++it) {
    const double s = it < stages ? 0.5 + 0.5 * double(it + 1) / stages : 1.0;
    for (int i = 0; i < n; ++i) r[i] = r0[i] * s;
    std::unordered_map<int64_t, std::vector<int>> grid;
    grid.reserve(2 * n);
    auto cidx = [&](double v) { return int(std::floor(v / cell)); };
    for (int i = 0; i < n; ++i) grid[key(cidx(x[i].x()), cidx(x[i].y()), cidx(x[i].z()))].push_back(i);
    max_ov = 0;
    Vec3List dx(n, Vec3::Zero());
    for (int i = 0; i < n; ++i) {
      const int ci = cidx(x[i].x()), cj = cidx(x[i].y()), ck = cidx(x[i].z());
      for (int a = -1; a <= 1; ++a)
        for (int b = -1; b <= 1; ++b)
          for (int c = -1; c <= 1; ++c) {
            auto f = grid.find(key(ci + a, cj + b, ck + c));
            if (f == grid.end()) continue;
            for (int j : f->second) {
              if (j <= i) continue;
              Vec3 d = x[j] - x[i];
              double dist = d.norm(), ov = r[i] + r[j] - dist;
              if (ov <= 0) continue;
              if (dist < 1e-12) { d = Vec3(1e-6, 0, 0); dist = 1e-6; }
              max_ov = std::max(max_ov, ov / p.radius);
              Vec3 push = d / dist * (0.5 * ov * 1.02);
              dx[i] -= push;
              dx[j] += push;
            }
          }
    }
    const double g = (it < stages + p.max_iterations / 2) ? 0.002 * p.radius : 0.0;
    for (int i = 0; i < n; ++i) {
      x[i] += dx[i];
      x[i].z() -= g;
      double rho = std::hypot(x[i].x(), x[i].y()), lim = rc - r[i];
      if (rho > lim) {
        max_ov = std::max(max_ov, (rho - lim) / p.radius);
        x[i].x() *= lim / rho;
        x[i].y() *= lim / rho;
      }
      if (x[i].z() < r[i]) {
        if (g == 0) max_ov = std::max(max_ov, (r[i] - x[i].z()) / p.radius);
        x[i].z() = r[i];
      }
    }
    if (it >= stages + 200 && g == 0.0 && max_ov < 1e-5) break;
    if (it >= stages + 200 && max_ov < 1e-5 && it > stages + p.max_iterations / 4) break;
  }
  Packing pk;
  pk.position = x;
  pk.radius = r0;
  pk.id.resize(n);
  for (int i = 0; i < n; ++i) pk.id[i] = i + 1;
  double ztop = 0;
  for (int i = 0; i < n; ++i) ztop = std::max(ztop, x[i].z() + r0[i]);
  pk.container = Container::make_cylinder(rc, ztop);
  pk.observables["max_overlap_rel"] = max_ov;
  pk.provenance.tool = "gx::seg::make_synthetic_packing";
  return pk;
}

}  // namespace gx::seg
