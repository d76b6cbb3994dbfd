#include "gx/ana/order_analysis.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "gx/ana/granular_temperature.hpp"
#include "gx/ana/neighbours.hpp"
#include "gx/ana/order_index.hpp"
#include "gx/ana/regions.hpp"
#include "gx/ana/steinhardt.hpp"
#include "gx/ana/structure_class.hpp"
#include "gx/ana/temp_vector.hpp"
#include "gx/errors.hpp"

namespace gx::ana {

OrderAnalysis::OrderAnalysis(OrderOptions options) : options_(options) {
  if (options_.neighbours < 1) throw UsageError("order analysis: neighbours must be >= 1");
  if (!(options_.layer_gap_diameters >= 0)) throw UsageError("order analysis: layer gap must be >= 0");
}

namespace {

// Coincident pairs (distance 0) by particle id: the input is rejected, naming them. nl is in
// spatial order without distances (rows and ids are row numbers; order[row] = input index); the
// pairs are listed by input index, as a computation in input order would list them. Only the
// rows whose nearest neighbour is at distance 0 are looked at; their zero-distance neighbours
// lead their lists (sorted by distance) and are found with the search's own bond expression.
void reject_coincident(const NeighbourList& nl, const std::vector<int32_t>& order, const Packing& p) {
  const auto& rows = nl.coincident_rows();
  if (rows.empty()) return;
  const Periodicity& per = nl.periodicity();
  const auto d2 = [&](const Vec3& ri, const Vec3& rj) {
    double d[3];
    for (int a = 0; a < 3; ++a) {
      d[a] = rj[a] - ri[a];
      if (per.periodic[a]) d[a] -= per.edges[a] * std::nearbyint(d[a] * (1.0 / per.edges[a]));
    }
    return d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
  };
  std::vector<std::pair<int32_t, int32_t>> pairs;  // (lower, higher) input index
  for (int32_t a : rows) {
    const int32_t* nb = nl.neighbours(a);
    const int32_t i = order[a];
    for (int t = 0; t < nl.k(); ++t) {
      const int32_t j = order[nb[t]];
      if (d2(p.position[i], p.position[j]) != 0.0) break;
      if (j > i) pairs.emplace_back(i, j);  // each pair once
    }
  }
  std::sort(pairs.begin(), pairs.end());
  std::string list;
  for (std::size_t q = 0; q < pairs.size() && q < 10; ++q) {
    const auto id = [&](std::size_t k) { return std::to_string(p.id.size() == p.size() ? p.id[k] : int64_t(k)); };
    list += (list.empty() ? "" : ", ") + id(pairs[q].first) + " and " + id(pairs[q].second);
  }
  throw InputError(p.source.empty() ? p.provenance.input_path : p.source, "coincident particles (distance 0, no bond direction): ids " + list +
                                                (pairs.size() > 10 ? " (" + std::to_string(pairs.size()) + " pairs in all)" : ""));
}

// Exact integer sums of connections over a selection: F6 = sum / (k * count); NaN if none.
struct F6Sum {
  int64_t sum = 0;
  std::size_t count = 0;
  double value(int k) const {
    return count ? static_cast<double>(sum) / (static_cast<double>(k) * count) : std::numeric_limits<double>::quiet_NaN();
  }
};
}  // namespace

void OrderAnalysis::compute(const Packing& p) {
  const std::size_t n = p.size();
  // The file read names the input in messages; provenance names the file that one was made from.
  const std::string file = p.source.empty() ? p.provenance.input_path : p.source;
  if (p.radius.size() != n) throw InputError(file, "radius count differs from the particle count");
  if (!p.flags.empty() && p.flags.size() != n) throw InputError(file, "flag count differs from the particle count");
  if (p.has_velocity() && p.velocity.size() != n) throw InputError(file, "velocity count differs from the particle count");
  OrderResult r;
  const int k = options_.neighbours;

  // Per-particle work runs in the neighbour search's spatial order (neighbours close in memory);
  // the neighbour sequences are those of the input numbering, so ties and summation order, and
  // hence every value, are identical to a computation in input order.
  NeighbourList nl(k);
  try {
    nl.compute_spatial(p.position, p.container, false);  // the passes below use ids only
  } catch (const InputError& e) {
    throw InputError(file, e.problem());
  }
  const std::vector<int32_t>& order = nl.order();
  reject_coincident(nl, order, p);
  Vec3List spos(n);
#pragma omp parallel for schedule(static)
  for (std::size_t a = 0; a < n; ++a) {
    if (a + 16 < n) __builtin_prefetch(&p.position[order[a + 16]]);  // random reads: hide the latency
    spos[a] = p.position[order[a]];
  }
  Steinhardt st({4, 6}, {6});
  st.compute(nl, spos, p.container);
  OrderIndex oi(options_.f6_threshold, 6);
  oi.compute(nl, st);
  RegionOptions ro;
  ro.layer_gap_diameters = options_.layer_gap_diameters;
  Regions regions(ro);
  try {
    regions.compute(p);
  } catch (const InputError& e) {
    throw InputError(file, e.problem());
  }
  r.region = regions.mask();
  r.layer_diameter = regions.diameter();
  const std::vector<double>&q4 = st.Ql(4), &q6 = st.Ql(6), &w4 = st.Wl_hat(4), &w6 = st.Wl_hat(6);
  const std::vector<double>&s6 = oi.s6(), &f6 = oi.f6();
  const std::vector<int32_t>& conn = oi.connections();
  // Granular temperature in spatial order (eq 12); goes back to input order with the records.
  const bool with_gt = options_.compute_gt && p.has_velocity();
  GranularTemperature gt(options_.gt_include_self);
  if (with_gt) {
    // Checked here in input order, so that the message names the input index (parallel test;
    // the rare error path finds the first bad index serially).
    bool all_finite = true;
#pragma omp parallel for schedule(static) reduction(&& : all_finite)
    for (std::size_t i = 0; i < n; ++i) all_finite = all_finite && p.velocity[i].allFinite();
    if (!all_finite)
      for (std::size_t i = 0; i < n; ++i)
        if (!p.velocity[i].allFinite())
          throw InputError(file, "particle index " + std::to_string(i) + " has a non-finite velocity");
    Vec3List svel(n);
#pragma omp parallel for schedule(static)
    for (std::size_t a = 0; a < n; ++a) {
      if (a + 16 < n) __builtin_prefetch(&p.velocity[order[a + 16]]);  // random reads: hide the latency
      svel[a] = p.velocity[order[a]];
    }
    try {
      gt.compute(nl, svel);
    } catch (const InputError& e) {
      throw InputError(file, e.problem());
    }
  }
  // Output arrays zero-filled concurrently (a serial fill of ~110 MB would be a serial phase).
#pragma omp parallel sections
  {
#pragma omp section
    if (options_.store_neighbours) r.neighbours.resize(n * static_cast<std::size_t>(k));
#pragma omp section
    r.q4.resize(n);
#pragma omp section
    r.q6.resize(n);
#pragma omp section
    r.w4.resize(n);
#pragma omp section
    r.w6.resize(n);
#pragma omp section
    r.s6.resize(n);
#pragma omp section
    r.f6.resize(n);
#pragma omp section
    r.connections.resize(n);
#pragma omp section
    r.structure_class.resize(n);
#pragma omp section
    r.fig6_class.resize(n);
#pragma omp section
    r.included.resize(n);
#pragma omp section
    if (with_gt) r.gt.resize(n);
  }
  // Back to input order, with the classes; and the region statistics. Pass 1 in spatial order
  // (sequential; neighbours local): classes, statistics, and one 64-byte record per particle.
  // Pass 2 in input order: one record read per particle, sequential writes. (Scattering nine
  // arrays row by row costs a cache miss per array and particle.)
  struct alignas(64) Rec {
    double q4, q6, w4, w6, s6, f6, gt;
    int32_t conn;
    int8_t cls, fig6, pad0, pad1;
  };
  static_assert(sizeof(Rec) == 64, "one cache line per particle");
  const double* gts = with_gt ? gt.gt().data() : nullptr;
  TempVector<Rec> rec(n);
  TempVector<int32_t> rank(n), sregion(n);
#pragma omp parallel for schedule(static)
  for (std::size_t a = 0; a < n; ++a) {
    if (a + 16 < n) {
      __builtin_prefetch(&r.region[order[a + 16]]);
      __builtin_prefetch(&rank[order[a + 16]], 1);
    }
    sregion[a] = r.region[order[a]];
    rank[order[a]] = static_cast<int32_t>(a);
  }
  F6Sum all, cw, bw, top, core, interior;
  std::size_t n_cw_and_bw = 0;
  int64_t s_all = 0, s_cw = 0, s_bw = 0, s_top = 0, s_core = 0, s_int = 0;
  std::size_t c_all = 0, c_cw = 0, c_bw = 0, c_top = 0, c_core = 0, c_int = 0;
  const bool flagged = !p.flags.empty();
#pragma omp parallel for schedule(static) reduction(+ : s_all, s_cw, s_bw, s_top, s_core, s_int, c_all, c_cw, c_bw, \
                                                         c_top, c_core, c_int, n_cw_and_bw)
  for (std::size_t a = 0; a < n; ++a) {
    Rec& e = rec[a];
    e.q4 = q4[a];
    e.q6 = q6[a];
    e.w4 = w4[a];
    e.w6 = w6[a];
    e.s6 = s6[a];
    e.f6 = f6[a];
    e.conn = conn[a];
    e.gt = gts ? gts[a] : 0.0;
    e.cls = static_cast<int8_t>(classify_structure(q6[a], w4[a], w6[a]));
    e.fig6 = static_cast<int8_t>(fig6_class(q6[a], w4[a]));
    e.pad0 = e.pad1 = 0;
    if (flagged && (p.flags[order[a]] & kFlagCut)) continue;  // not included
    const int32_t* nb = nl.neighbours(a);
    bool all_core = true;
    for (int t = 0; t < k; ++t) all_core &= sregion[nb[t]] == 0;
    const int32_t reg = sregion[a];
    const int64_t c = conn[a];
    s_all += c;
    ++c_all;
    if (reg & kRegionCW) s_cw += c, ++c_cw;
    if (reg & kRegionBW) s_bw += c, ++c_bw;
    if (reg & kRegionTop) s_top += c, ++c_top;
    if ((reg & kRegionCW) && (reg & kRegionBW)) ++n_cw_and_bw;
    if (reg == 0) {
      s_core += c, ++c_core;
      if (all_core) s_int += c, ++c_int;  // interior: core particles whose k neighbours are all core
    }
  }
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    // The reads are random: prefetch a few rows ahead (latency, not bandwidth, bounds this loop).
    if (i + 16 < n) {
      const std::size_t af = static_cast<std::size_t>(rank[i + 16]);
      __builtin_prefetch(&rec[af]);
      if (options_.store_neighbours) __builtin_prefetch(nl.neighbours(af));
    }
    const std::size_t a = static_cast<std::size_t>(rank[i]);
    const Rec& e = rec[a];
    r.q4[i] = e.q4;
    r.q6[i] = e.q6;
    r.w4[i] = e.w4;
    r.w6[i] = e.w6;
    r.s6[i] = e.s6;
    r.f6[i] = e.f6;
    r.connections[i] = e.conn;
    r.structure_class[i] = e.cls;
    r.fig6_class[i] = e.fig6;
    if (gts) r.gt[i] = e.gt;
    r.included[i] = flagged && (p.flags[i] & kFlagCut) ? 0 : 1;
    if (options_.store_neighbours) {
      const int32_t* nb = nl.neighbours(a);
      int32_t* out = r.neighbours.data() + i * k;
      for (int t = 0; t < k; ++t) out[t] = order[nb[t]];
    }
  }
  all = {s_all, c_all};
  cw = {s_cw, c_cw};
  bw = {s_bw, c_bw};
  top = {s_top, c_top};
  core = {s_core, c_core};
  interior = {s_int, c_int};
  r.n_included = all.count;
  r.F6 = all.value(k);
  r.F6_cw = cw.value(k);
  r.n_cw = cw.count;
  r.F6_bw = bw.value(k);
  r.n_bw = bw.count;
  r.F6_top = top.value(k);
  r.n_top = top.count;
  r.F6_core = core.value(k);
  r.n_core = core.count;
  r.n_cw_and_bw = n_cw_and_bw;
  r.F6_interior = interior.value(k);
  r.n_interior = interior.count;

  const double nan = std::numeric_limits<double>::quiet_NaN();
  r.gt_mean = r.gt_highly_crystallised = r.gt_moderately_ordered = r.gt_liquid_like = nan;
  if (with_gt) {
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
  // The map entries are made first (serially), then the N-sized copies run concurrently.
  std::vector<double>*fq4 = &p.fields["q4"], *fq6 = &p.fields["q6"], *fw4 = &p.fields["w4"], *fw6 = &p.fields["w6"],
  *fs6 = &p.fields["s6"], *ff6 = &p.fields["f6"], *fgt = r.gt.empty() ? nullptr : &p.fields["gt"];
  std::vector<int32_t>*fcls = &p.int_fields["class"], *ffig6 = &p.int_fields["fig6_class"],
  *freg = &p.int_fields["region"];
#pragma omp parallel sections
  {
#pragma omp section
    *fq4 = r.q4;
#pragma omp section
    *fq6 = r.q6;
#pragma omp section
    *fw4 = r.w4;
#pragma omp section
    *fw6 = r.w6;
#pragma omp section
    *fs6 = r.s6;
#pragma omp section
    *ff6 = r.f6;
#pragma omp section
    if (fgt) *fgt = r.gt;
#pragma omp section
    *fcls = r.structure_class;
#pragma omp section
    *ffig6 = r.fig6_class;
#pragma omp section
    *freg = r.region;
  }
  p.observables["F6"] = r.F6;
  p.observables["F6_cw"] = r.F6_cw;
  p.observables["F6_bw"] = r.F6_bw;
  p.observables["F6_core"] = r.F6_core;
  p.observables["F6_top"] = r.F6_top;
  p.observables["F6_interior"] = r.F6_interior;
  if (!r.gt.empty()) {
    // Granular temperature is a velocity variance: m^2/s^2 for the SI packings of gx::io.
    for (const char* name : {"gt", "GT_mean", "GT_HC", "GT_MO", "GT_LL"}) p.units[name] = "m2 s-2";
    p.observables["GT_mean"] = r.gt_mean;
    p.observables["GT_HC"] = r.gt_highly_crystallised;
    p.observables["GT_MO"] = r.gt_moderately_ordered;
    p.observables["GT_LL"] = r.gt_liquid_like;
  }
}

}  // namespace gx::ana
