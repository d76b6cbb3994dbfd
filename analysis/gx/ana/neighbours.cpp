#include "gx/ana/neighbours.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "gx/errors.hpp"

namespace gx::ana {

Periodicity Periodicity::of(const Container& c) {
  Periodicity p;
  if (c.kind != Container::Kind::box) return p;
  for (int a = 0; a < 3; ++a) {
    if (!c.box.periodic[a]) continue;
    const double L = c.box.hi[a] - c.box.lo[a];
    if (!(L > 0) || !std::isfinite(L))
      throw InputError("", "periodic box axis " + std::to_string(a) + " has a non-positive or non-finite edge");
    p.periodic[a] = true;
    p.lo[a] = c.box.lo[a];
    p.edges[a] = L;
  }
  return p;
}

namespace {

// Lexicographic (squared distance, index) order: the tie rule of metrics.md.
inline bool before(double d2a, int32_t ia, double d2b, int32_t ib) {
  return d2a < d2b || (d2a == d2b && ia < ib);
}

// Sorted insertion into the k-best list (count <= k).
inline void insert(double d2, int32_t j, int k, int& count, double* bd, int32_t* bi) {
  if (count == k && !before(d2, j, bd[k - 1], bi[k - 1])) return;
  int pos = count < k ? count++ : k - 1;
  while (pos > 0 && before(d2, j, bd[pos - 1], bi[pos - 1])) {
    bd[pos] = bd[pos - 1];
    bi[pos] = bi[pos - 1];
    --pos;
  }
  bd[pos] = d2;
  bi[pos] = j;
}

void check_input(const Vec3List& positions, int k) {
  if (k < 1) throw UsageError("neighbour count k must be >= 1, got " + std::to_string(k));
  if (positions.size() < static_cast<std::size_t>(k) + 1)
    throw InputError("", "need at least " + std::to_string(k + 1) + " particles for " + std::to_string(k) +
                             " nearest neighbours, got " + std::to_string(positions.size()));
  if (positions.size() > static_cast<std::size_t>(std::numeric_limits<int32_t>::max()))
    throw InputError("", "too many particles for 32-bit neighbour ids");
  for (std::size_t i = 0; i < positions.size(); ++i)
    if (!positions[i].allFinite())
      throw InputError("", "particle index " + std::to_string(i) + " has a non-finite position");
}

}  // namespace

NeighbourList::NeighbourList(int k) : k_(k) {
  if (k < 1) throw UsageError("neighbour count k must be >= 1, got " + std::to_string(k));
}

void NeighbourList::compute(const Vec3List& positions, const Container& container) {
  check_input(positions, k_);
  per_ = Periodicity::of(container);
  const std::size_t n = positions.size();
  n_ = n;
  const int k = k_;

  // Grid geometry per axis: origin, extent, cell count, cell width.
  double origin[3], ext[3], h[3], inv_edge[3] = {0, 0, 0};
  int nc[3];
  double coord_scale = 0;
  for (int a = 0; a < 3; ++a) {
    if (per_.periodic[a]) {
      origin[a] = per_.lo[a];
      ext[a] = per_.edges[a];
      inv_edge[a] = 1.0 / per_.edges[a];
    } else {
      double lo = positions[0][a], hi = positions[0][a];
      for (const auto& p : positions) {
        lo = std::min(lo, p[a]);
        hi = std::max(hi, p[a]);
      }
      origin[a] = lo;
      ext[a] = hi - lo;
    }
    coord_scale = std::max({coord_scale, std::abs(origin[a]), std::abs(origin[a] + ext[a])});
  }
  // Cell width: about kOccupancy particles per cell over the axes that have an extent; an axis
  // thinner than one cell gets a single cell (flat layers, lines).
  constexpr double kOccupancy = 3.0;  // measured optimum for dense packings (2-4 are close)
  bool active[3];
  for (int a = 0; a < 3; ++a) active[a] = ext[a] > 0;
  double hw = 0;
  for (int iter = 0; iter < 4; ++iter) {
    int na = 0;
    double vol = 1;
    for (int a = 0; a < 3; ++a)
      if (active[a]) {
        ++na;
        vol *= ext[a];
      }
    if (na == 0) {
      hw = 1;
      break;
    }
    hw = std::pow(vol * kOccupancy / static_cast<double>(n), 1.0 / na);
    bool changed = false;
    for (int a = 0; a < 3; ++a)
      if (active[a] && ext[a] < hw) {
        active[a] = false;
        changed = true;
      }
    if (!changed) break;
  }
  std::size_t ncell = 1;
  for (int a = 0; a < 3; ++a) {
    if (active[a] && hw > 0) {
      const double cells = std::floor(ext[a] / hw);
      nc[a] = static_cast<int>(std::clamp(cells, 1.0, 1.0e6));
    } else {
      nc[a] = 1;
    }
    h[a] = ext[a] > 0 ? ext[a] / nc[a] : 1.0;
    ncell *= static_cast<std::size_t>(nc[a]);
  }

  // Cell of every particle; counting sort into SoA arrays (spatial locality).
  std::vector<int32_t> cell_of(n);
  // Coordinate relative to the grid origin (periodic: wrapped into [0, L)) and cell indices.
  const auto locate = [&](const Vec3& r, double* uo, int* c) {
    for (int a = 0; a < 3; ++a) {
      double v = r[a] - origin[a];
      if (per_.periodic[a]) {
        v -= ext[a] * std::floor(v * inv_edge[a]);
        if (v >= ext[a] || v < 0) v = 0;  // rounding at the upper edge
      }
      uo[a] = v;
      c[a] = std::clamp(static_cast<int>(v / h[a]), 0, nc[a] - 1);
    }
  };
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    int c[3];
    double uo[3];
    locate(positions[i], uo, c);
    cell_of[i] = static_cast<int32_t>((static_cast<std::size_t>(c[2]) * nc[1] + c[1]) * nc[0] + c[0]);
  }
  std::vector<int64_t> start(ncell + 1, 0);
  for (std::size_t i = 0; i < n; ++i) ++start[cell_of[i] + 1];
  for (std::size_t c = 0; c < ncell; ++c) start[c + 1] += start[c];
  std::vector<int32_t> order(n);
  {
    std::vector<int64_t> fill(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < n; ++i) order[fill[cell_of[i]]++] = static_cast<int32_t>(i);
  }
  // Raw coordinates in sorted order: bonds are computed exactly as the oracle computes them.
  // Grid coordinates and cell in sorted order too (recomputed by the same function, so equal):
  // the search loop reads nothing at the random original index except its output row.
  std::vector<double> sx(n), sy(n), sz(n);
  std::vector<double> u[3];
  for (int a = 0; a < 3; ++a) u[a].resize(n);
  std::vector<int32_t> scell(n);
#pragma omp parallel for schedule(static)
  for (std::size_t p = 0; p < n; ++p) {
    const auto& r = positions[order[p]];
    sx[p] = r[0];
    sy[p] = r[1];
    sz[p] = r[2];
    int c[3];
    double uo[3];
    locate(r, uo, c);
    for (int a = 0; a < 3; ++a) u[a][p] = uo[a];
    scell[p] = static_cast<int32_t>((static_cast<std::size_t>(c[2]) * nc[1] + c[1]) * nc[0] + c[0]);
  }

  ids_.assign(n * k, -1);
  dist2_.assign(n * k, 0.0);
  const bool px = per_.periodic[0], py = per_.periodic[1], pz = per_.periodic[2];
  const double Lx = per_.edges[0], Ly = per_.edges[1], Lz = per_.edges[2];
  const double ilx = inv_edge[0], ily = inv_edge[1], ilz = inv_edge[2];
  const double inf = std::numeric_limits<double>::infinity();
  // Absolute safety margin on the certainty bound (rounding of coordinates vs cell faces).
  const double margin = 1e-12 * (coord_scale + 1.0);

  // The fast path needs each periodic axis to have >= 3 cells (no cell visited twice); x rows
  // must not wrap (a wrapped x range is not contiguous): fast_wrap[0] = 0 keeps c[0] in 1..nc-2
  // for periodic x, while an open x axis is clipped at the grid edge.
  bool fast_ok[3];
  int fast_wrap[3];
  for (int a = 0; a < 3; ++a) {
    fast_ok[a] = !per_.periodic[a] || nc[a] >= 3;
    fast_wrap[a] = per_.periodic[a] ? 0 : 1;
  }
#pragma omp parallel
  {
    std::vector<double> bd(k);
    std::vector<int32_t> bi(k);
    std::vector<std::pair<double, int32_t>> cand;
    cand.resize(256);
    double guess = 0;  // k-th squared distance of this thread's previous fast-path particle
#pragma omp for schedule(static)
    for (std::size_t p = 0; p < n; ++p) {
      const int32_t self = order[p];
      const double xi = sx[p], yi = sy[p], zi = sz[p];
      const int32_t cid = scell[p];
      const int c[3] = {static_cast<int>(cid % nc[0]), static_cast<int>((cid / nc[0]) % nc[1]),
                        static_cast<int>(cid / (static_cast<int64_t>(nc[0]) * nc[1]))};
      const double ui[3] = {u[0][p], u[1][p], u[2][p]};
      // Fast path (most particles): gather the 3x3x3 block of cells (each x-row of 3 cells is one
      // contiguous range of the sorted arrays), compute all squared distances without branches,
      // select the k smallest by (d2, index), and accept them when the k-th distance is below
      // the distance to the block's boundary. Otherwise (free surfaces, sparse regions, tiny
      // periodic grids) fall through to the general expanding search.
      if (fast_ok[0] && fast_ok[1] && fast_ok[2] && c[0] >= 1 - fast_wrap[0] && c[0] + 1 < nc[0] + fast_wrap[0]) {
        double bound = inf;
        for (int a = 0; a < 3; ++a) {
          const bool open_lo = !per_.periodic[a] && c[a] == 0, open_hi = !per_.periodic[a] && c[a] == nc[a] - 1;
          if (!open_lo) bound = std::min(bound, ui[a] - (c[a] - 1) * h[a]);
          if (!open_hi) bound = std::min(bound, (c[a] + 2) * h[a] - ui[a]);
        }
        const int x0 = std::max(c[0] - 1, 0), x1 = std::min(c[0] + 1, nc[0] - 1);
        int64_t rb[9], re[9];
        int nr = 0, centre = 0;
        std::size_t total = 0;
        for (int oz = -1; oz <= 1; ++oz) {
          int cz = c[2] + oz;
          if (cz < 0 || cz >= nc[2]) {
            if (!per_.periodic[2]) continue;
            cz = cz < 0 ? cz + nc[2] : cz - nc[2];
          }
          for (int oy = -1; oy <= 1; ++oy) {
            int cy = c[1] + oy;
            if (cy < 0 || cy >= nc[1]) {
              if (!per_.periodic[1]) continue;
              cy = cy < 0 ? cy + nc[1] : cy - nc[1];
            }
            const std::size_t row = (static_cast<std::size_t>(cz) * nc[1] + cy) * nc[0];
            if (oz == 0 && oy == 0) centre = nr;
            rb[nr] = start[row + x0];
            re[nr] = start[row + x1 + 1];
            total += static_cast<std::size_t>(re[nr] - rb[nr]);
            ++nr;
          }
        }
        // Only candidates strictly inside the certainty radius can be accepted without the
        // general search; keep those (branch-free compaction), then select the k smallest.
        const double bnd = bound - margin;
        if (bnd > 0 && total >= static_cast<std::size_t>(k)) {
          if (cand.size() < total) cand.resize(2 * total);
          // Candidates strictly below a radius g <= the certainty radius: when at least k are
          // found, the k best of all particles are among them (everything else has d2 >= g).
          // g is first guessed from the previous particle's k-th distance (spatially sorted, so
          // similar; 1.44 = 1.2^2 slack), which keeps far fewer candidates for the insertion;
          // too small a guess just repeats the gather at the certainty radius. The result does
          // not depend on the guess.
          const double thr = bnd * bnd;
          const auto gather = [&](double g) {
            std::size_t m = 0;
            // The centre row first: its near candidates fill the k-best list early, so that most
            // later ones are rejected by one comparison. The k best under the strict (d2, index)
            // order do not depend on the insertion order.
            for (int rr = 0; rr < nr; ++rr) {
              const int r = rr == 0 ? centre : (rr <= centre ? rr - 1 : rr);
              for (int64_t q = rb[r]; q < re[r]; ++q) {
                double dx = sx[q] - xi, dy = sy[q] - yi, dz = sz[q] - zi;
                if (px) dx -= Lx * std::nearbyint(dx * ilx);
                if (py) dy -= Ly * std::nearbyint(dy * ily);
                if (pz) dz -= Lz * std::nearbyint(dz * ilz);
                const double d2 = dx * dx + dy * dy + dz * dz;
                const int32_t j = order[q];
                cand[m].first = d2;
                cand[m].second = j;
                m += (j != self) & (d2 < g);
              }
            }
            return m;
          };
          const double g = guess > 0 && guess * 1.44 < thr ? guess * 1.44 : thr;
          std::size_t m = gather(g);
          if (m < static_cast<std::size_t>(k) && g < thr) m = gather(thr);
          if (m >= static_cast<std::size_t>(k)) {
            int cnt = 0;
            for (std::size_t t = 0; t < m; ++t) insert(cand[t].first, cand[t].second, k, cnt, bd.data(), bi.data());
            guess = bd[k - 1];
            int32_t* out = ids_.data() + static_cast<std::size_t>(self) * k;
            double* outd = dist2_.data() + static_cast<std::size_t>(self) * k;
            for (int t = 0; t < k; ++t) {
              out[t] = bi[t];
              outd[t] = bd[t];
            }
            continue;
          }
        }
      }
      int count = 0;
      int plo[3] = {1, 1, 1}, phi[3] = {0, 0, 0};  // previous shell's offset intervals (empty)
      for (int s = 0;; ++s) {
        int lo[3], hi[3];
        bool complete = true;
        double bound = inf;
        for (int a = 0; a < 3; ++a) {
          if (per_.periodic[a]) {
            if (2 * s + 1 >= nc[a]) {
              lo[a] = -((nc[a] - 1) / 2);
              hi[a] = lo[a] + nc[a] - 1;
            } else {
              lo[a] = -s;
              hi[a] = s;
              complete = false;
              bound = std::min(bound, ui[a] - (c[a] + lo[a]) * h[a]);
              bound = std::min(bound, (c[a] + hi[a] + 1) * h[a] - ui[a]);
            }
          } else {
            lo[a] = std::max(-s, -c[a]);
            hi[a] = std::min(s, nc[a] - 1 - c[a]);
            if (lo[a] != -c[a]) {
              complete = false;
              bound = std::min(bound, ui[a] - (c[a] + lo[a]) * h[a]);
            }
            if (hi[a] != nc[a] - 1 - c[a]) {
              complete = false;
              bound = std::min(bound, (c[a] + hi[a] + 1) * h[a] - ui[a]);
            }
          }
        }
        // Visit the cells of this shell: offsets inside [lo, hi] but outside [plo, phi]. A cell
        // whose box is farther than the current k-th distance is skipped (gap^2 lower bound,
        // with a relative slack far above rounding, so pruning never drops a tie).
        const auto gap = [&](int a, int o) {
          // A periodic axis covered completely visits each cell under one offset only, which
          // need not be its minimum image: no lower bound there.
          if (per_.periodic[a] && 2 * s + 1 >= nc[a]) return 0.0;
          if (o > 0) return std::max(0.0, (c[a] + o) * h[a] - ui[a]);
          if (o < 0) return std::max(0.0, ui[a] - (c[a] + o + 1) * h[a]);
          return 0.0;
        };
        for (int ox = lo[0]; ox <= hi[0]; ++ox) {
          const bool inx = ox >= plo[0] && ox <= phi[0];
          const double gx = gap(0, ox), gx2 = gx * gx;
          if (count == k && gx2 > bd[k - 1] * (1 + 1e-9)) continue;
          int cx = c[0] + ox;
          if (cx < 0) cx += nc[0];
          else if (cx >= nc[0]) cx -= nc[0];
          for (int oy = lo[1]; oy <= hi[1]; ++oy) {
            const bool iny = oy >= plo[1] && oy <= phi[1];
            const double gy = gap(1, oy), gxy2 = gx2 + gy * gy;
            if (count == k && gxy2 > bd[k - 1] * (1 + 1e-9)) continue;
            int cy = c[1] + oy;
            if (cy < 0) cy += nc[1];
            else if (cy >= nc[1]) cy -= nc[1];
            const std::size_t row = static_cast<std::size_t>(cy) * nc[0] + cx;
            for (int oz = lo[2]; oz <= hi[2]; ++oz) {
              if (inx && iny && oz >= plo[2] && oz <= phi[2]) {
                oz = phi[2];  // skip the inner block
                continue;
              }
              const double gz = gap(2, oz);
              if (count == k && gxy2 + gz * gz > bd[k - 1] * (1 + 1e-9)) continue;
              int cz = c[2] + oz;
              if (cz < 0) cz += nc[2];
              else if (cz >= nc[2]) cz -= nc[2];
              const std::size_t cell = row + static_cast<std::size_t>(cz) * nc[1] * nc[0];
              const int64_t b = start[cell], e = start[cell + 1];
              for (int64_t q = b; q < e; ++q) {
                const int32_t j = order[q];
                if (j == self) continue;
                double dx = sx[q] - xi, dy = sy[q] - yi, dz = sz[q] - zi;
                if (px) dx -= Lx * std::nearbyint(dx * ilx);
                if (py) dy -= Ly * std::nearbyint(dy * ily);
                if (pz) dz -= Lz * std::nearbyint(dz * ilz);
                const double d2 = dx * dx + dy * dy + dz * dz;
                insert(d2, j, k, count, bd.data(), bi.data());
              }
            }
          }
        }
        for (int a = 0; a < 3; ++a) {
          plo[a] = lo[a];
          phi[a] = hi[a];
        }
        if (complete) break;
        if (count == k) {
          const double bnd = bound - margin;
          if (bnd > 0 && bd[k - 1] < bnd * bnd) break;
        }
      }
      int32_t* out = ids_.data() + static_cast<std::size_t>(self) * k;
      double* outd = dist2_.data() + static_cast<std::size_t>(self) * k;
      for (int t = 0; t < k; ++t) {
        out[t] = bi[t];
        outd[t] = bd[t];
      }
    }
  }
}

int64_t NeighbourList::first_coincident() const {
  if (dist2_.size() != ids_.size()) throw UsageError("NeighbourList::first_coincident: list holds no distances");
  for (std::size_t i = 0; i < n_; ++i)
    if (dist2_[i * k_] == 0.0) return static_cast<int64_t>(i);
  return -1;
}

NeighbourList NeighbourList::permuted(const std::vector<int32_t>& order, bool with_distances) const {
  if (order.size() != n_) throw UsageError("NeighbourList::permuted: order has the wrong size");
  std::vector<int32_t> rank(n_, -1);
  for (std::size_t a = 0; a < n_; ++a) rank[order[a]] = static_cast<int32_t>(a);
  NeighbourList out(k_);
  out.n_ = n_;
  out.per_ = per_;
  out.ids_.resize(ids_.size());
  if (with_distances) out.dist2_.resize(dist2_.size());
  const int k = k_;
#pragma omp parallel for schedule(static)
  for (std::size_t a = 0; a < n_; ++a) {
    const std::size_t o = static_cast<std::size_t>(order[a]);
    for (int t = 0; t < k; ++t) out.ids_[a * k + t] = rank[ids_[o * k + t]];
    if (with_distances)
      for (int t = 0; t < k; ++t) out.dist2_[a * k + t] = dist2_[o * k + t];
  }
  return out;
}

namespace {
// Spread the low 21 bits of v so that there are two zero bits between consecutive bits.
inline uint64_t spread3(uint64_t v) {
  v &= 0x1fffff;
  v = (v | v << 32) & 0x1f00000000ffffULL;
  v = (v | v << 16) & 0x1f0000ff0000ffULL;
  v = (v | v << 8) & 0x100f00f00f00f00fULL;
  v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
  v = (v | v << 2) & 0x1249249249249249ULL;
  return v;
}
}  // namespace

std::vector<int32_t> spatial_order(const Vec3List& positions) {
  const std::size_t n = positions.size();
  std::vector<int32_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = static_cast<int32_t>(i);
  if (n < 2) return order;
  Vec3 lo = positions[0], hi = positions[0];
  for (const auto& p : positions) {
    if (!p.allFinite()) return order;  // the caller's checks report it
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Vec3 ext = hi - lo;
  double vol = 1;
  int na = 0;
  for (int a = 0; a < 3; ++a)
    if (ext[a] > 0) {
      vol *= ext[a];
      ++na;
    }
  if (na == 0) return order;
  // Cells holding about 2 particles; at most 2^21 per axis (the Morton key width).
  double h = std::pow(vol * 2.0 / static_cast<double>(n), 1.0 / na);
  for (int a = 0; a < 3; ++a) h = std::max(h, ext[a] / 2097151.0);
  std::vector<uint64_t> key(n);
  int bits = 1;
  for (int a = 0; a < 3; ++a) {
    const double c = ext[a] / h;
    while (bits < 21 && static_cast<double>(1u << bits) <= c) ++bits;
  }
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    uint64_t c[3];
    for (int a = 0; a < 3; ++a) c[a] = static_cast<uint64_t>(std::min(2097151.0, std::max(0.0, (positions[i][a] - lo[a]) / h)));
    key[i] = spread3(c[0]) | spread3(c[1]) << 1 | spread3(c[2]) << 2;
  }
  // LSD radix sort of (key, index) on the 3 * bits used bits, 11 bits per pass (stable).
  std::vector<uint64_t> key2(n);
  std::vector<int32_t> order2(n);
  const int total = 3 * bits;
  for (int shift = 0; shift < total; shift += 11) {
    std::vector<std::size_t> count(2049, 0);
    for (std::size_t i = 0; i < n; ++i) ++count[((key[i] >> shift) & 2047) + 1];
    for (int b = 0; b < 2048; ++b) count[b + 1] += count[b];
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t d = count[(key[i] >> shift) & 2047]++;
      key2[d] = key[i];
      order2[d] = order[i];
    }
    key.swap(key2);
    order.swap(order2);
  }
  return order;
}

void knn_brute_force(const Vec3List& positions, const Container& container, int k, std::vector<int32_t>& ids,
                     std::vector<double>& dist2) {
  check_input(positions, k);
  const Periodicity per = Periodicity::of(container);
  const std::size_t n = positions.size();
  double inv[3];
  for (int a = 0; a < 3; ++a) inv[a] = per.periodic[a] ? 1.0 / per.edges[a] : 0.0;
  ids.assign(n * k, -1);
  dist2.assign(n * k, 0.0);
#pragma omp parallel
  {
    std::vector<double> bd(k);
    std::vector<int32_t> bi(k);
#pragma omp for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      int count = 0;
      for (std::size_t j = 0; j < n; ++j) {
        if (j == i) continue;
        double d[3];
        for (int a = 0; a < 3; ++a) {
          d[a] = positions[j][a] - positions[i][a];
          if (per.periodic[a]) d[a] -= per.edges[a] * std::nearbyint(d[a] * inv[a]);
        }
        insert(d[0] * d[0] + d[1] * d[1] + d[2] * d[2], static_cast<int32_t>(j), k, count, bd.data(), bi.data());
      }
      for (int t = 0; t < k; ++t) {
        ids[i * k + t] = bi[t];
        dist2[i * k + t] = bd[t];
      }
    }
  }
}

}  // namespace gx::ana
