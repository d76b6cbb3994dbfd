#include "gx/ana/granular_temperature.hpp"

#include <limits>
#include <string>

#include "gx/errors.hpp"

namespace gx::ana {

GranularTemperature::GranularTemperature(bool include_self) : include_self_(include_self) {}

void GranularTemperature::compute(const NeighbourList& nl, const Vec3List& v) {
  const std::size_t n = nl.size();
  if (v.size() != n)
    throw InputError("", "granular temperature: " + std::to_string(v.size()) + " velocities for " +
                             std::to_string(n) + " particles");
  for (std::size_t i = 0; i < n; ++i)
    if (!v[i].allFinite()) throw InputError("", "particle index " + std::to_string(i) + " has a non-finite velocity");
  const int k = nl.k();
  const int ne = k + (include_self_ ? 1 : 0);
  gt_.assign(n, 0.0);
  for (auto& a : axis_) a.assign(n, 0.0);
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    const int32_t* nb = nl.neighbours(i);
    double g[3];
    for (int a = 0; a < 3; ++a) {
      // Two-pass variance (mean first): no cancellation for large mean velocities.
      double mean = include_self_ ? v[i][a] : 0.0;
      for (int t = 0; t < k; ++t) mean += v[nb[t]][a];
      mean /= ne;
      double var = 0;
      if (include_self_) var = (v[i][a] - mean) * (v[i][a] - mean);
      for (int t = 0; t < k; ++t) {
        const double d = v[nb[t]][a] - mean;
        var += d * d;
      }
      g[a] = var / ne;
      axis_[a][i] = g[a];
    }
    gt_[i] = (g[0] + g[1] + g[2]) / 3.0;
  }
}

GtGroupAverages gt_group_averages(const std::vector<double>& gt, const std::vector<double>& s6,
                                  const std::vector<int32_t>& connections, const std::vector<uint8_t>& included,
                                  int min_connections, double s6_hc) {
  const std::size_t n = gt.size();
  if (s6.size() != n || connections.size() != n || (!included.empty() && included.size() != n))
    throw UsageError("gt_group_averages: array sizes differ");
  GtGroupAverages r;
  double shc = 0, smo = 0, sll = 0, sall = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!included.empty() && !included[i]) continue;
    sall += gt[i];
    ++r.n_all;
    if (connections[i] < min_connections) {
      sll += gt[i];
      ++r.n_liquid_like;
    } else if (s6[i] > s6_hc) {
      shc += gt[i];
      ++r.n_highly_crystallised;
    } else {
      smo += gt[i];
      ++r.n_moderately_ordered;
    }
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  r.highly_crystallised = r.n_highly_crystallised ? shc / r.n_highly_crystallised : nan;
  r.moderately_ordered = r.n_moderately_ordered ? smo / r.n_moderately_ordered : nan;
  r.liquid_like = r.n_liquid_like ? sll / r.n_liquid_like : nan;
  r.all = r.n_all ? sall / r.n_all : nan;
  return r;
}

}  // namespace gx::ana
