#include "gx/ana/order_analysis.hpp"

#include <cmath>
#include <limits>
#include <string>

#include "gx/ana/granular_temperature.hpp"
#include "gx/ana/neighbours.hpp"
#include "gx/ana/order_index.hpp"
#include "gx/ana/regions.hpp"
#include "gx/ana/steinhardt.hpp"
#include "gx/ana/structure_class.hpp"
#include "gx/errors.hpp"

namespace gx::ana {

OrderAnalysis::OrderAnalysis(OrderOptions options) : options_(options) {
  if (options_.neighbours < 1) throw UsageError("order analysis: neighbours must be >= 1");
  if (!(options_.layer_gap_diameters >= 0)) throw UsageError("order analysis: layer gap must be >= 0");
}

namespace {
// Coincident pairs (distance 0) by particle id: the input is rejected, naming them.
void reject_coincident(const NeighbourList& nl, const Packing& p) {
  std::string list;
  int pairs = 0;
  for (std::size_t i = 0; i < nl.size(); ++i) {
    const int32_t* nb = nl.neighbours(i);
    const double* d2 = nl.distances2(i);
    for (int t = 0; t < nl.k() && d2[t] == 0.0; ++t) {
      if (static_cast<std::size_t>(nb[t]) < i) continue;  // each pair once
      if (++pairs <= 10) {
        const auto id = [&](std::size_t k) { return std::to_string(p.id.size() == p.size() ? p.id[k] : int64_t(k)); };
        list += (list.empty() ? "" : ", ") + id(i) + " and " + id(nb[t]);
      }
    }
  }
  if (pairs)
    throw InputError(p.provenance.input_path, "coincident particles (distance 0, no bond direction): ids " + list +
                                                  (pairs > 10 ? " (" + std::to_string(pairs) + " pairs in all)" : ""));
}

// F6 = sum of connections / (k * count) over the selected particles (exact integer sum); NaN if none.
double f6_mean(const std::vector<int32_t>& conn, const std::vector<uint8_t>& sel, int k) {
  int64_t sum = 0;
  std::size_t cnt = 0;
  for (std::size_t i = 0; i < conn.size(); ++i)
    if (sel[i]) {
      sum += conn[i];
      ++cnt;
    }
  return cnt ? static_cast<double>(sum) / (static_cast<double>(k) * cnt) : std::numeric_limits<double>::quiet_NaN();
}

double masked_f6(const std::vector<int32_t>& conn, int k, const std::vector<uint8_t>& inc,
                 const std::vector<int32_t>& region, int32_t bit, bool core, std::size_t& count) {
  std::vector<uint8_t> sel(inc.size());
  count = 0;
  for (std::size_t i = 0; i < inc.size(); ++i) {
    const bool in = core ? region[i] == 0 : (region[i] & bit) != 0;
    sel[i] = inc[i] && in;
    count += sel[i];
  }
  return f6_mean(conn, sel, k);
}
}  // namespace

void OrderAnalysis::compute(const Packing& p) {
  const std::size_t n = p.size();
  const std::string file = p.provenance.input_path;
  if (p.radius.size() != n) throw InputError(file, "radius count differs from the particle count");
  if (!p.flags.empty() && p.flags.size() != n) throw InputError(file, "flag count differs from the particle count");
  if (p.has_velocity() && p.velocity.size() != n) throw InputError(file, "velocity count differs from the particle count");
  OrderResult r;
  const int k = options_.neighbours;

  NeighbourList nl(k);
  try {
    nl.compute(p.position, p.container);
  } catch (const InputError& e) {
    throw InputError(file, e.problem());
  }
  reject_coincident(nl, p);
  // Per-particle work runs on a spatially sorted copy (neighbours close in memory); the
  // neighbour sequences are those of the original numbering, so ties and summation order, and
  // hence every value, are identical to a computation in input order.
  const std::vector<int32_t> order = spatial_order(p.position);
  const NeighbourList snl = nl.permuted(order, false);  // the per-particle passes use ids only
  Vec3List spos(n);
#pragma omp parallel for schedule(static)
  for (std::size_t a = 0; a < n; ++a) spos[a] = p.position[order[a]];
  Steinhardt st({4, 6}, {6});
  st.compute(snl, spos, p.container);
  OrderIndex oi(options_.f6_threshold, 6);
  oi.compute(snl, st);
  RegionOptions ro;
  ro.layer_gap_diameters = options_.layer_gap_diameters;
  Regions regions(ro);
  try {
    regions.compute(p);
  } catch (const InputError& e) {
    throw InputError(file, e.problem());
  }
  const auto unsort = [&](const std::vector<double>& v) {
    std::vector<double> out(n);
#pragma omp parallel for schedule(static)
    for (std::size_t a = 0; a < n; ++a) out[order[a]] = v[a];
    return out;
  };
  r.q4 = unsort(st.Ql(4));
  r.q6 = unsort(st.Ql(6));
  r.w4 = unsort(st.Wl_hat(4));
  r.w6 = unsort(st.Wl_hat(6));
  r.s6 = unsort(oi.s6());
  r.f6 = unsort(oi.f6());
  r.connections.resize(n);
#pragma omp parallel for schedule(static)
  for (std::size_t a = 0; a < n; ++a) r.connections[order[a]] = oi.connections()[a];
  r.region = regions.mask();
  r.layer_diameter = regions.diameter();
  r.neighbours = nl.ids();
  r.structure_class.resize(n);
  r.fig6_class.resize(n);
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    r.structure_class[i] = classify_structure(r.q6[i], r.w4[i], r.w6[i]);
    r.fig6_class[i] = fig6_class(r.q6[i], r.w4[i]);
  }
  r.included.assign(n, 1);
  if (!p.flags.empty())
    for (std::size_t i = 0; i < n; ++i) r.included[i] = (p.flags[i] & kFlagCut) ? 0 : 1;
  r.n_included = 0;
  for (auto v : r.included) r.n_included += v;
  r.F6 = f6_mean(r.connections, r.included, k);
  r.F6_cw = masked_f6(r.connections, k, r.included, r.region, kRegionCW, false, r.n_cw);
  r.F6_bw = masked_f6(r.connections, k, r.included, r.region, kRegionBW, false, r.n_bw);
  r.F6_top = masked_f6(r.connections, k, r.included, r.region, kRegionTop, false, r.n_top);
  r.F6_core = masked_f6(r.connections, k, r.included, r.region, 0, true, r.n_core);
  r.n_cw_and_bw = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (r.included[i] && (r.region[i] & kRegionCW) && (r.region[i] & kRegionBW)) ++r.n_cw_and_bw;
  {
    std::vector<uint8_t> interior(n, 0);
    r.n_interior = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (!r.included[i] || r.region[i] != 0) continue;
      bool all_core = true;
      for (int t = 0; t < k; ++t) all_core &= r.region[nl.neighbours(i)[t]] == 0;
      interior[i] = all_core;
      r.n_interior += all_core;
    }
    r.F6_interior = f6_mean(r.connections, interior, k);
  }

  const double nan = std::numeric_limits<double>::quiet_NaN();
  r.gt_mean = r.gt_highly_crystallised = r.gt_moderately_ordered = r.gt_liquid_like = nan;
  if (options_.compute_gt && p.has_velocity()) {
    GranularTemperature gt(options_.gt_include_self);
    Vec3List svel(n);
#pragma omp parallel for schedule(static)
    for (std::size_t a = 0; a < n; ++a) svel[a] = p.velocity[order[a]];
    try {
      gt.compute(snl, svel);
    } catch (const InputError& e) {
      throw InputError(file, e.problem());
    }
    r.gt = unsort(gt.gt());
    const auto g = gt_group_averages(r.gt, r.s6, r.connections, r.included, options_.liquid_min_connections, 10.0);
    r.gt_mean = g.all;
    r.gt_highly_crystallised = g.highly_crystallised;
    r.gt_moderately_ordered = g.moderately_ordered;
    r.gt_liquid_like = g.liquid_like;
  }
  result_ = std::move(r);
}

void OrderAnalysis::attach_to(Packing& p) const {
  const auto& r = result_;
  if (r.q6.size() != p.size()) throw UsageError("attach_to: the result belongs to a packing of another size");
  p.fields["q4"] = r.q4;
  p.fields["q6"] = r.q6;
  p.fields["w4"] = r.w4;
  p.fields["w6"] = r.w6;
  p.fields["s6"] = r.s6;
  p.fields["f6"] = r.f6;
  if (!r.gt.empty()) p.fields["gt"] = r.gt;
  p.int_fields["class"] = r.structure_class;
  p.int_fields["fig6_class"] = r.fig6_class;
  p.int_fields["region"] = r.region;
  p.observables["F6"] = r.F6;
  p.observables["F6_cw"] = r.F6_cw;
  p.observables["F6_bw"] = r.F6_bw;
  p.observables["F6_core"] = r.F6_core;
  p.observables["F6_top"] = r.F6_top;
  p.observables["F6_interior"] = r.F6_interior;
  if (!r.gt.empty()) {
    p.observables["GT_mean"] = r.gt_mean;
    p.observables["GT_HC"] = r.gt_highly_crystallised;
    p.observables["GT_MO"] = r.gt_moderately_ordered;
    p.observables["GT_LL"] = r.gt_liquid_like;
  }
}

}  // namespace gx::ana
