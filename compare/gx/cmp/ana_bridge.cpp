#include "gx/cmp/ana_bridge.hpp"

#include <algorithm>
#include <cmath>

#include "gx/ana/coarse_grain.hpp"
#include "gx/ana/histogram.hpp"
#include "gx/ana/packing_fraction.hpp"
#include "gx/ana/profiles.hpp"
#include "gx/ana/voronoi.hpp"
#include "gx/cmp/side_metrics.hpp"
#include "gx/errors.hpp"

namespace gx::cmp {

Grid2D q6w4_density(const std::vector<double>& w4, const std::vector<double>& q6,
                    const std::vector<std::size_t>& subset, const DensityGrid& g) {
  gx::ana::Density2D dens(g.w4_lo, g.w4_hi, g.nx, g.q6_lo, g.q6_hi, g.ny, g.h_w4, g.h_q6);
  if (subset.empty()) {
    dens.add(w4, q6);
  } else {
    for (std::size_t i : subset) dens.add(w4[i], q6[i]);
  }
  const std::vector<double> prob = dens.probability();  // index ix * ny + iy
  Grid2D out;
  out.x_lo = g.w4_lo;
  out.x_hi = g.w4_hi;
  out.y_lo = g.q6_lo;
  out.y_hi = g.q6_hi;
  out.nx = g.nx;
  out.ny = g.ny;
  out.v.assign(prob.size(), 0.0);
  const double inv_area = 1.0 / dens.cell_area();
  for (int ix = 0; ix < g.nx; ++ix)
    for (int iy = 0; iy < g.ny; ++iy)
      out.v[static_cast<std::size_t>(iy) * g.nx + ix] = prob[static_cast<std::size_t>(ix) * g.ny + iy] * inv_area;
  return out;  // density (unit integral); js_divergence normalises to probabilities itself
}

Hist1D histogram_1d(const std::vector<double>& values, double lo, double hi, int bins) {
  gx::ana::Histogram1D h(lo, hi, bins);
  h.add(values);
  Hist1D out;
  out.lo = lo;
  out.hi = hi;
  out.count = h.counts();
  out.density = h.density();
  return out;
}

RadialProfile radial_density(const Packing& p) {
  RadialProfile out;
  if (p.container.kind == Container::Kind::none) {
    out.note = "no container: density profiles need the container frame";
    return out;
  }
  try {
    gx::ana::DensityProfiles dp;
    dp.compute(p.position, p.radius, p.container);
    const bool radial = p.container.kind == Container::Kind::cylinder;
    const gx::ana::Profile& pr = radial ? dp.radial() : dp.axial();
    const double d = pr.diameter > 0 ? pr.diameter : mean_diameter(p);
    for (std::size_t k = 0; k < pr.coordinate.size(); ++k) {
      out.r.push_back(pr.coordinate[k] / d);
      out.density.push_back(pr.packing_fraction[k]);
    }
    if (!radial) out.coordinate = "z/d (height; box container: axial profile)";
    out.available = !out.r.empty();
    if (!out.available) out.note = "empty profile";
  } catch (const gx::Error& e) {
    out.note = e.what();
  }
  return out;
}

CgSlices coarse_grained_s6(const Packing& p, const std::vector<double>& s6) {
  CgSlices out;
  if (p.position.empty() || s6.size() != p.position.size()) {
    out.note = "no positions";
    return out;
  }
  Vec3List pos;
  std::vector<double> rad, h;
  for (std::size_t i = 0; i < p.position.size(); ++i) {
    if (!std::isfinite(s6[i])) continue;
    pos.push_back(p.position[i]);
    rad.push_back(p.radius[i]);
    h.push_back(s6[i]);
  }
  if (pos.empty()) {
    out.note = "no included particles";
    return out;
  }
  const double d = mean_diameter(p);
  Vec3 lo = pos[0], hi = pos[0];
  for (const auto& r : pos) lo = lo.cwiseMin(r), hi = hi.cwiseMax(r);
  lo.array() -= 0.5 * d;
  hi.array() += 0.5 * d;
  Vec3 c = 0.5 * (lo + hi);
  if (p.container.kind == Container::Kind::cylinder) c.x() = c.y() = 0.0;  // through the axis
  try {
    gx::ana::CoarseGrain cg(3.0);
    cg.set_particles(pos, rad, h);
    const double step = d / 5.0;
    // One plane: axes (a, b), the third fixed at c.
    auto plane = [&](int a, int b) {
      Grid2D g;
      g.x_lo = lo[a] / d;
      g.x_hi = hi[a] / d;
      g.y_lo = lo[b] / d;
      g.y_hi = hi[b] / d;
      g.nx = std::max(2, static_cast<int>(std::ceil((hi[a] - lo[a]) / step)));
      g.ny = std::max(2, static_cast<int>(std::ceil((hi[b] - lo[b]) / step)));
      Vec3List pts;
      pts.reserve(static_cast<std::size_t>(g.nx) * g.ny);
      for (int iy = 0; iy < g.ny; ++iy)
        for (int ix = 0; ix < g.nx; ++ix) {
          Vec3 q = c;
          q[a] = d * g.x(ix);
          q[b] = d * g.y(iy);
          pts.push_back(q);
        }
      std::vector<double> dens, wt;
      cg.evaluate(pts, dens, wt);
      g.v.resize(pts.size());
      for (std::size_t k = 0; k < pts.size(); ++k) g.v[k] = wt[k] > 0 ? dens[k] / wt[k] : std::nan("");
      return g;
    };
    out.xz = plane(0, 2);
    out.yz = plane(1, 2);
    out.xy = plane(0, 1);
    out.available = true;
  } catch (const gx::Error& e) {
    out.note = e.what();
  }
  return out;
}

PackingFractions packing_fractions(const Packing& p, const std::vector<std::size_t>& included) {
  PackingFractions out;
  if (p.container.kind == Container::Kind::none) {
    out.note = "no container: global and Voronoi packing fractions need a bounded volume";
    return out;
  }
  try {
    gx::ana::PackingFraction pf;
    pf.compute(p.position, p.radius, p.container);
    out.global = pf.result().phi;
    if (pf.result().bed_height_estimated) out.note = "bed height estimated from the top layer";
    gx::ana::VoronoiCells vc;
    vc.compute(p.position, p.radius, p.container);
    const auto& phi = vc.packing_fraction();
    const auto& st = vc.status();
    for (std::size_t i : included) {
      if (i >= phi.size()) continue;
      // Cells on an estimated top plane or an unknown boundary have no trustworthy volume.
      if (st[i] == gx::ana::CellStatus::ok && std::isfinite(phi[i]))
        out.voronoi.push_back(phi[i]);
      else
        ++out.n_cells_dropped;
    }
    out.available = true;
  } catch (const gx::Error& e) {
    out.available = false;
    out.note = e.what();
  }
  return out;
}

}  // namespace gx::cmp
