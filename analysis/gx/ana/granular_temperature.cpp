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
  // Finiteness checked in parallel; the (rare) error path finds the first bad index serially.
  bool all_finite = true;
#pragma omp parallel for schedule(static) reduction(&& : all_finite)
  for (std::size_t i = 0; i < n; ++i) all_finite = all_finite && v[i].allFinite();
  if (!all_finite)
    for (std::size_t i = 0; i < n; ++i)
      if (!v[i].allFinite()) throw InputError("", "particle index " + std::to_string(i) + " has a non-finite velocity");
  const int k = nl.k();
  const int ne = k + (include_self_ ? 1 : 0);
  // Sized concurrently: four serial zero-fills of N doubles would be a serial phase.
#pragma omp parallel sections
  {
#pragma omp section
    gt_.resize(n);
#pragma omp section
    axis_[0].resize(n);
#pragma omp section
    axis_[1].resize(n);
#pragma omp section
    axis_[2].resize(n);
  }
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    const int32_t* nb = nl.neighbours(i);
    // Two-pass variance (mean first): no cancellation for large mean velocities. The three axes
    // share each pass (one read of every neighbour's velocity per pass); per axis the operations
    // and their order are those of the scalar formula, so the values do not depend on this layout.
    double m0 = include_self_ ? v[i][0] : 0.0, m1 = include_self_ ? v[i][1] : 0.0, m2 = include_self_ ? v[i][2] : 0.0;
    for (int t = 0; t < k; ++t) {
      const Vec3& u = v[nb[t]];
      m0 += u[0];
      m1 += u[1];
      m2 += u[2];
    }
    m0 /= ne;
    m1 /= ne;
    m2 /= ne;
    double s0 = 0, s1 = 0, s2 = 0;
    if (include_self_) {
      s0 = (v[i][0] - m0) * (v[i][0] - m0);
      s1 = (v[i][1] - m1) * (v[i][1] - m1);
      s2 = (v[i][2] - m2) * (v[i][2] - m2);
    }
    for (int t = 0; t < k; ++t) {
      const Vec3& u = v[nb[t]];
      const double d0 = u[0] - m0, d1 = u[1] - m1, d2 = u[2] - m2;
      s0 += d0 * d0;
      s1 += d1 * d1;
      s2 += d2 * d2;
    }
    const double g0 = s0 / ne, g1 = s1 / ne, g2 = s2 / ne;
    axis_[0][i] = g0;
    axis_[1][i] = g1;
    axis_[2][i] = g2;
    gt_[i] = (g0 + g1 + g2) / 3.0;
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
