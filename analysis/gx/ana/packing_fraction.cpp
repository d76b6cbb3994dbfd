#include "gx/ana/packing_fraction.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "gx/errors.hpp"

namespace gx::ana {

namespace {
constexpr double kPi = 3.14159265358979323846;

double mean_diameter(const std::vector<double>& radii) {
  double s = 0;
  for (double r : radii) s += r;
  return radii.empty() ? 0.0 : 2.0 * s / static_cast<double>(radii.size());
}
}  // namespace

double estimate_bed_height(const Vec3List& positions, const std::vector<double>& radii,
                           double top_layer_diameters) {
  if (positions.empty()) return std::numeric_limits<double>::quiet_NaN();
  double top = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < positions.size(); ++i) top = std::max(top, positions[i].z() + radii[i]);
  const double band = top_layer_diameters * mean_diameter(radii);
  double s = 0;
  std::size_t c = 0;
  for (std::size_t i = 0; i < positions.size(); ++i) {
    const double t = positions[i].z() + radii[i];
    if (t >= top - band) {
      s += t;
      ++c;
    }
  }
  return s / static_cast<double>(c);
}

PackingFraction::PackingFraction(PackingFractionOptions options) : options_(options) {
  if (!(options_.top_layer_diameters >= 0) || !(options_.core_margin_diameters >= 0))
    throw UsageError("packing fraction: layer and margin widths must be >= 0");
}

void PackingFraction::compute(const Vec3List& positions, const std::vector<double>& radii,
                              const Container& container) {
  const std::size_t n = positions.size();
  if (radii.size() != n)
    throw InputError("", "packing fraction: " + std::to_string(n) + " positions but " +
                             std::to_string(radii.size()) + " radii");
  for (std::size_t i = 0; i < n; ++i)
    if (!(radii[i] > 0) || !std::isfinite(radii[i]) || !std::isfinite(positions[i].squaredNorm()))
      throw InputError("", "packing fraction: particle " + std::to_string(i) + " has a bad position or radius");
  if (container.kind == Container::Kind::none)
    throw InputError("", "packing fraction: the packing has no container, so no container volume");
  result_ = PackingFractionResult{};
  result_.n = n;
  for (double r : radii) result_.particle_volume += (4.0 / 3.0) * kPi * r * r * r;
  const double d = mean_diameter(radii);
  const double m = options_.core_margin_diameters * d;
  auto height = [&](double lid) {
    if (std::isfinite(options_.bed_height)) return options_.bed_height;
    if (std::isfinite(lid)) return lid;
    result_.bed_height_estimated = true;
    return estimate_bed_height(positions, radii, options_.top_layer_diameters);
  };
  if (container.kind == Container::Kind::cylinder) {
    const double R = container.cylinder.radius;
    if (!(R > 0)) throw InputError("", "packing fraction: cylinder radius must be positive");
    const double H = height(container.cylinder.lid_z);
    result_.bed_height = H;
    result_.container_volume = kPi * R * R * H;
    const double rc = R - m, z0 = m, z1 = H - m;
    if (rc > 0 && z1 > z0) {
      result_.core_volume = kPi * rc * rc * (z1 - z0);
      double pv = 0;
      for (std::size_t i = 0; i < n; ++i) {
        const Vec3& p = positions[i];
        if (std::hypot(p.x(), p.y()) <= rc && p.z() >= z0 && p.z() <= z1) {
          pv += (4.0 / 3.0) * kPi * radii[i] * radii[i] * radii[i];
          ++result_.n_core;
        }
      }
      result_.phi_core = pv / result_.core_volume;
    }
  } else {
    const Box& b = container.box;
    Vec3 lo = b.lo, hi = b.hi;
    for (int a = 0; a < 3; ++a)
      if (!(hi[a] > lo[a])) throw InputError("", "packing fraction: box hi must exceed lo on every axis");
    if (!b.periodic[2] && (options_.estimate_box_top || std::isfinite(options_.bed_height))) {
      hi.z() = height(std::numeric_limits<double>::quiet_NaN());
      result_.bed_height = hi.z();
    } else {
      result_.bed_height = hi.z();
    }
    const Vec3 e = hi - lo;
    result_.container_volume = e.x() * e.y() * e.z();
    // Core: margins only on non-periodic axes.
    Vec3 clo = lo, chi = hi;
    for (int a = 0; a < 3; ++a)
      if (!b.periodic[a]) {
        clo[a] += m;
        chi[a] -= m;
      }
    const Vec3 ce = chi - clo;
    if ((ce.array() > 0).all()) {
      result_.core_volume = ce.x() * ce.y() * ce.z();
      double pv = 0;
      for (std::size_t i = 0; i < n; ++i) {
        Vec3 p = positions[i];
        for (int a = 0; a < 3; ++a)
          if (b.periodic[a]) {
            p[a] = std::fmod(p[a] - lo[a], e[a]);
            if (p[a] < 0) p[a] += e[a];
            p[a] += lo[a];
          }
        if ((p.array() >= clo.array()).all() && (p.array() <= chi.array()).all()) {
          pv += (4.0 / 3.0) * kPi * radii[i] * radii[i] * radii[i];
          ++result_.n_core;
        }
      }
      result_.phi_core = pv / result_.core_volume;
    }
  }
  if (!(result_.container_volume > 0))
    throw InputError("", "packing fraction: the bed height gives no container volume");
  result_.phi = result_.particle_volume / result_.container_volume;
}

}  // namespace gx::ana
