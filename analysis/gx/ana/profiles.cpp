#include "gx/ana/profiles.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "gx/ana/packing_fraction.hpp"
#include "gx/errors.hpp"

namespace gx::ana {

namespace {
constexpr double kPi = 3.14159265358979323846;

// Gauss-Legendre nodes/weights on [-1, 1] by Newton iteration on P_n.
void gauss_legendre(int n, std::vector<double>& x, std::vector<double>& w) {
  x.resize(n);
  w.resize(n);
  for (int i = 0; i < n; ++i) {
    double z = std::cos(kPi * (i + 0.75) / (n + 0.5)), pp = 0;
    for (int it = 0; it < 100; ++it) {
      double p1 = 1, p2 = 0;
      for (int j = 1; j <= n; ++j) {
        const double p3 = p2;
        p2 = p1;
        p1 = ((2.0 * j - 1) * z * p2 - (j - 1.0) * p3) / j;
      }
      pp = n * (z * p1 - p2) / (z * z - 1);
      const double dz = p1 / pp;
      z -= dz;
      if (std::abs(dz) < 1e-16) break;
    }
    x[i] = z;
    w[i] = 2 / ((1 - z * z) * pp * pp);
  }
}

// Volume of the slab z in [z1, z2] of a sphere of radius r centred at zc.
double slab_volume(double zc, double r, double z1, double z2) {
  const double t1 = std::clamp(z1 - zc, -r, r), t2 = std::clamp(z2 - zc, -r, r);
  if (t2 <= t1) return 0;
  return kPi * (r * r * (t2 - t1) - (t2 * t2 * t2 - t1 * t1 * t1) / 3.0);
}

void finish(Profile& p, const std::vector<double>& vol, const std::vector<double>& pv) {
  p.number_density.resize(vol.size());
  p.packing_fraction.resize(vol.size());
  for (std::size_t k = 0; k < vol.size(); ++k) {
    p.number_density[k] = vol[k] > 0 ? p.count[k] / vol[k] : 0.0;
    p.packing_fraction[k] = vol[k] > 0 ? pv[k] / vol[k] : 0.0;
  }
}
}  // namespace

double circle_intersection_area(double a, double s, double c) {
  if (a <= 0 || s <= 0) return 0;
  if (c >= a + s) return 0;
  if (c <= std::abs(a - s)) {
    const double m = std::min(a, s);
    return kPi * m * m;
  }
  const double ca = std::clamp((c * c + a * a - s * s) / (2 * c * a), -1.0, 1.0);
  const double cs = std::clamp((c * c + s * s - a * a) / (2 * c * s), -1.0, 1.0);
  const double k = (-c + a + s) * (c + a - s) * (c - a + s) * (c + a + s);
  return a * a * std::acos(ca) + s * s * std::acos(cs) - 0.5 * std::sqrt(std::max(k, 0.0));
}

DensityProfiles::DensityProfiles(ProfileOptions options) : options_(options) {
  if (!(options_.bin_width_diameters > 0)) throw UsageError("profiles: bin width must be positive");
  if (options_.quadrature < 2 || options_.quadrature > 64) throw UsageError("profiles: quadrature must be 2..64");
}

void DensityProfiles::compute(const Vec3List& positions, const std::vector<double>& radii,
                              const Container& container) {
  const std::size_t n = positions.size();
  if (radii.size() != n)
    throw InputError("", "profiles: " + std::to_string(n) + " positions but " + std::to_string(radii.size()) +
                             " radii");
  if (container.kind == Container::Kind::none)
    throw InputError("", "profiles: the packing has no container");
  if (n == 0) throw InputError("", "profiles: no particles");
  double rs = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!(radii[i] > 0) || !std::isfinite(radii[i]) || !std::isfinite(positions[i].squaredNorm()))
      throw InputError("", "profiles: particle " + std::to_string(i) + " has a bad position or radius");
    rs += radii[i];
  }
  const double d = 2 * rs / n;
  const double w = options_.bin_width_diameters * d;
  const bool cyl = container.kind == Container::Kind::cylinder;
  if (cyl) {
    z_lo_ = 0;
    z_hi_ = std::isfinite(container.cylinder.lid_z) ? container.cylinder.lid_z : estimate_bed_height(positions, radii);
  } else {
    z_lo_ = container.box.lo.z();
    z_hi_ = container.box.hi.z();
  }
  if (std::isfinite(options_.z_lo)) z_lo_ = options_.z_lo;
  if (std::isfinite(options_.z_hi)) z_hi_ = options_.z_hi;
  if (!(z_hi_ > z_lo_)) throw InputError("", "profiles: empty z range");
  const int nthreads = options_.threads > 0 ? options_.threads : omp_get_max_threads();

  // Axial.
  {
    const double area = cyl ? kPi * container.cylinder.radius * container.cylinder.radius
                            : (container.box.hi.x() - container.box.lo.x()) * (container.box.hi.y() - container.box.lo.y());
    if (!(area > 0)) throw InputError("", "profiles: container cross-section is empty");
    const int nbins = static_cast<int>(std::ceil((z_hi_ - z_lo_) / w - 1e-9));
    axial_ = Profile{};
    axial_.diameter = d;
    axial_.count.assign(nbins, 0);
    std::vector<double> vol(nbins), pv(nbins, 0.0);
    for (int k = 0; k < nbins; ++k) {
      axial_.lower.push_back(z_lo_ + k * w);
      axial_.upper.push_back(std::min(z_lo_ + (k + 1) * w, z_hi_));
      axial_.coordinate.push_back(0.5 * (axial_.lower[k] + axial_.upper[k]));
      vol[k] = area * (axial_.upper[k] - axial_.lower[k]);
    }
    for (std::size_t i = 0; i < n; ++i) {
      const double z = positions[i].z(), r = radii[i];
      if (z >= z_lo_ && z < z_hi_) ++axial_.count[std::min(nbins - 1, static_cast<int>((z - z_lo_) / w))];
      const int k0 = std::max(0, static_cast<int>(std::floor((z - r - z_lo_) / w)));
      const int k1 = std::min(nbins - 1, static_cast<int>(std::floor((z + r - z_lo_) / w)));
      for (int k = k0; k <= k1; ++k) pv[k] += slab_volume(z, r, axial_.lower[k], axial_.upper[k]);
    }
    finish(axial_, vol, pv);
  }

  // Radial.
  radial_ = Profile{};
  radial_.diameter = d;
  if (!cyl) return;
  const double R = container.cylinder.radius;
  const int nbins = static_cast<int>(std::ceil(R / w - 1e-9));
  radial_.count.assign(nbins, 0);
  std::vector<double> vol(nbins), edge(nbins + 1);
  for (int k = 0; k <= nbins; ++k) edge[k] = std::max(0.0, R - k * w);  // radius of the outer edge of bin k
  for (int k = 0; k < nbins; ++k) {
    radial_.lower.push_back(k * w);
    radial_.upper.push_back(R - edge[k + 1]);
    radial_.coordinate.push_back(0.5 * (radial_.lower[k] + radial_.upper[k]));
    vol[k] = kPi * (edge[k] * edge[k] - edge[k + 1] * edge[k + 1]) * (z_hi_ - z_lo_);
  }
  std::vector<double> gx, gw;
  gauss_legendre(options_.quadrature, gx, gw);
  std::vector<std::vector<double>> pv_t(nthreads, std::vector<double>(nbins, 0.0));
  std::vector<std::vector<int64_t>> cnt_t(nthreads, std::vector<int64_t>(nbins, 0));
#pragma omp parallel num_threads(nthreads)
  {
    auto& pv = pv_t[omp_get_thread_num()];
    auto& cnt = cnt_t[omp_get_thread_num()];
    std::vector<double> cum;
#pragma omp for schedule(dynamic, 256)
    for (int64_t i = 0; i < static_cast<int64_t>(n); ++i) {
      const Vec3& p = positions[i];
      const double r = radii[i], rho = std::hypot(p.x(), p.y());
      if (p.z() >= z_lo_ && p.z() < z_hi_ && rho <= R)
        ++cnt[std::min(nbins - 1, static_cast<int>((R - rho) / w))];
      const double za = std::max(p.z() - r, z_lo_), zb = std::min(p.z() + r, z_hi_);
      if (zb <= za) continue;
      // Bins touched: wall distance in [R - rho - r, R - rho + r].
      const int k0 = std::clamp(static_cast<int>(std::floor((R - rho - r) / w)), 0, nbins - 1);
      const int k1 = std::clamp(static_cast<int>(std::floor((R - rho + r) / w)), 0, nbins - 1);
      cum.assign(k1 - k0 + 2, 0.0);
      for (int k = k0; k <= k1 + 1; ++k) {
        // A(z) = |disc(s(z)) ∩ circle(edge)| has kinks where the slice circle touches the edge
        // circle (s = |a - c| or s = a + c): integrate piecewise between them.
        const double a = edge[k];
        double br[6];
        int nbr = 0;
        br[nbr++] = za;
        for (double kk : {std::abs(a - rho), a + rho}) {
          if (kk >= r) continue;
          const double t = std::sqrt(r * r - kk * kk);
          for (double zb2 : {p.z() - t, p.z() + t})
            if (zb2 > za && zb2 < zb) br[nbr++] = zb2;
        }
        br[nbr++] = zb;
        std::sort(br, br + nbr);
        double acc = 0;
        for (int seg = 0; seg + 1 < nbr; ++seg) {
          const double lo = br[seg], hi = br[seg + 1];
          if (hi <= lo) continue;
          for (std::size_t q = 0; q < gx.size(); ++q) {
            const double z = 0.5 * (lo + hi) + 0.5 * (hi - lo) * gx[q];
            const double s2 = r * r - (z - p.z()) * (z - p.z());
            if (s2 <= 0) continue;
            acc += 0.5 * (hi - lo) * gw[q] * circle_intersection_area(a, std::sqrt(s2), rho);
          }
        }
        cum[k - k0] = acc;
      }
      for (int k = k0; k <= k1; ++k) pv[k] += cum[k - k0] - cum[k - k0 + 1];
    }
  }
  std::vector<double> pv(nbins, 0.0);
  for (int t = 0; t < nthreads; ++t)
    for (int k = 0; k < nbins; ++k) {
      pv[k] += pv_t[t][k];
      radial_.count[k] += cnt_t[t][k];
    }
  finish(radial_, vol, pv);
}

}  // namespace gx::ana
