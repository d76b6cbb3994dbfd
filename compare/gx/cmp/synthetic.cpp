#include "gx/cmp/synthetic.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include "gx/errors.hpp"

namespace gx::cmp {
namespace {

// FCC sites (nearest-neighbour distance 1) inside a cylinder of radius R - 0.5, above z = 0.5,
// lowest first, until n sites: a bed filled from the bottom plate.
Vec3List fcc_sites(std::size_t n, double& radius_out, double& height_out) {
  const double density = std::sqrt(2.0);  // sites per unit volume for a = sqrt(2)
  // Aspect ratio ~ 1: H ~ 2R.
  double R = std::cbrt(static_cast<double>(n) / (density * M_PI * 2.0)) + 1.0;
  const double a = std::sqrt(2.0);
  for (;;) {
    const double H = 1.5 * static_cast<double>(n) / (density * M_PI * (R - 0.5) * (R - 0.5)) + 3.0;
    const int m = static_cast<int>(std::ceil(R / a)) + 1, mz = static_cast<int>(std::ceil(H / a)) + 1;
    const double basis[4][3] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
    Vec3List sites;
    for (int i = -m; i <= m; ++i)
      for (int j = -m; j <= m; ++j)
        for (int k = 0; k <= mz; ++k)
          for (const auto& b : basis) {
            const Vec3 p((i + b[0]) * a, (j + b[1]) * a, (k + b[2]) * a + 0.5);
            if (std::hypot(p.x(), p.y()) <= R - 0.5 - 1e-9) sites.push_back(p);
          }
    if (sites.size() >= n) {
      std::stable_sort(sites.begin(), sites.end(), [](const Vec3& u, const Vec3& v) {
        if (u.z() != v.z()) return u.z() < v.z();
        if (u.x() != v.x()) return u.x() < v.x();
        return u.y() < v.y();
      });
      sites.resize(n);
      radius_out = R;
      height_out = sites.back().z() + 0.5;
      return sites;
    }
    R += 0.5;
  }
}

}  // namespace

double synthetic_sigma(const SyntheticOptions& o, std::size_t frame) {
  if (o.frames <= 1) return o.sigma_last;
  return o.sigma_first + (o.sigma_last - o.sigma_first) * static_cast<double>(frame) / static_cast<double>(o.frames - 1);
}

Packing make_synthetic_frame(const SyntheticOptions& o, std::size_t frame, double sigma, uint64_t seed) {
  if (o.particles < 13) throw UsageError("synthetic trajectory: need at least 13 particles");
  double R = 0, H = 0;
  const Vec3List sites = fcc_sites(o.particles, R, H);
  Packing p;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  const double d = o.diameter;
  p.position.resize(sites.size());
  for (std::size_t i = 0; i < sites.size(); ++i) {
    Vec3 q = sites[i] + sigma * Vec3(n01(rng), n01(rng), n01(rng));
    // Keep centres inside the container (radially and above the plate): the metrics need the
    // container frame, the Voronoi cells need centres inside it.
    const double rho = std::hypot(q.x(), q.y()), rmax = R - 0.5;
    if (rho > rmax) q.head<2>() *= rmax / rho;
    q.z() = std::max(q.z(), 0.5);
    p.position[i] = d * q;
  }
  p.radius.assign(sites.size(), 0.5 * d);
  p.id.resize(sites.size());
  for (std::size_t i = 0; i < sites.size(); ++i) p.id[i] = static_cast<int64_t>(i);
  p.step = static_cast<int64_t>(frame) * 1000;
  p.time = o.dt * static_cast<double>(frame);
  p.container = Container::make_cylinder(d * R);
  p.length_unit = "1";
  p.provenance.tool = "compare --make-synthetic";
  return p;
}

Trajectory make_synthetic_trajectory(const SyntheticOptions& o) {
  Trajectory t;
  t.frames.reserve(o.frames);
  for (std::size_t k = 0; k < o.frames; ++k) t.frames.push_back(make_synthetic_frame(o, k, synthetic_sigma(o, k), o.seed + k));
  t.parameters["vibration.frequency"] = std::to_string(o.frequency);
  t.parameters["synthetic.sigma_first"] = std::to_string(o.sigma_first);
  t.parameters["synthetic.sigma_last"] = std::to_string(o.sigma_last);
  return t;
}

}  // namespace gx::cmp
