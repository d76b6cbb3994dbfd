#include "gx/ana/neighbours.hpp"

#include <omp.h>
#include <smmintrin.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "gx/ana/temp_vector.hpp"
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

// Sorted insertion into the k-best list (count <= k); pay travels with the entry (a row number
// or a buffer slot; the order uses the index j only).
inline void insert(double d2, int32_t j, int32_t pay, int k, int& count, double* bd, int32_t* bi, int32_t* bp) {
  if (count == k && !before(d2, j, bd[k - 1], bi[k - 1])) return;
  int pos = count < k ? count++ : k - 1;
  while (pos > 0 && before(d2, j, bd[pos - 1], bi[pos - 1])) {
    bd[pos] = bd[pos - 1];
    bi[pos] = bi[pos - 1];
    bp[pos] = bp[pos - 1];
    --pos;
  }
  bd[pos] = d2;
  bi[pos] = j;
  bp[pos] = pay;
}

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
  bool finite = true;
#pragma omp parallel for schedule(static) reduction(&& : finite)
  for (std::size_t i = 0; i < positions.size(); ++i) finite = finite && positions[i].allFinite();
  if (!finite)
    for (std::size_t i = 0; i < positions.size(); ++i)
      if (!positions[i].allFinite())
        throw InputError("", "particle index " + std::to_string(i) + " has a non-finite position");
}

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

// Stable LSD radix sort of (key, idx) by the low total_bits bits of key, OpenMP-parallel (per
// thread histograms over static chunks, so the result does not depend on the thread count).
void radix_sort(TempVector<uint64_t>& key, std::vector<int32_t>& idx, int total_bits) {
  const std::size_t n = key.size();
  if (total_bits <= 0 || n < 2) return;
  const int passes = (total_bits + 10) / 11;
  const int width = (total_bits + passes - 1) / passes;
  const std::size_t B = std::size_t(1) << width;
  const uint64_t mask = B - 1;
  TempVector<uint64_t> key2(n);
  std::vector<int32_t> idx2(n);
  std::vector<std::size_t> hist;
#pragma omp parallel
  {
    // Thread-private buffer pointers, swapped by every thread after each pass.
    uint64_t* ka = key.data();
    uint64_t* kb = key2.data();
    int32_t* ia = idx.data();
    int32_t* ib = idx2.data();
    const int T = omp_get_num_threads(), t = omp_get_thread_num();
#pragma omp single
    hist.assign(static_cast<std::size_t>(T) * B, 0);
    const std::size_t lo = n * t / T, hi = n * (t + 1) / T;
    std::size_t* h = hist.data() + static_cast<std::size_t>(t) * B;
    for (int pass = 0; pass < passes; ++pass) {
      const int shift = pass * width;
      std::fill(h, h + B, 0);
      for (std::size_t i = lo; i < hi; ++i) ++h[(ka[i] >> shift) & mask];
#pragma omp barrier
#pragma omp single
      {
        std::size_t run = 0;
        for (std::size_t b = 0; b < B; ++b)
          for (int tt = 0; tt < T; ++tt) {
            std::size_t& v = hist[static_cast<std::size_t>(tt) * B + b];
            const std::size_t c = v;
            v = run;
            run += c;
          }
      }
      for (std::size_t i = lo; i < hi; ++i) {
        const std::size_t d = h[(ka[i] >> shift) & mask]++;
        kb[d] = ka[i];
        ib[d] = ia[i];
      }
#pragma omp barrier
      std::swap(ka, kb);
      std::swap(ia, ib);
    }
  }
  if (passes % 2) {  // the result is in the second buffer
    key.swap(key2);
    idx.swap(idx2);
  }
}

// Offsets (0..2 = -1..+1 per axis) of the 27 cells of a block; index 13 is the centre.
constexpr int8_t kBlock[27][3] = {
    {0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {0, 1, 0}, {1, 1, 0}, {2, 1, 0}, {0, 2, 0}, {1, 2, 0}, {2, 2, 0},
    {0, 0, 1}, {1, 0, 1}, {2, 0, 1}, {0, 1, 1}, {1, 1, 1}, {2, 1, 1}, {0, 2, 1}, {1, 2, 1}, {2, 2, 1},
    {0, 0, 2}, {1, 0, 2}, {2, 0, 2}, {0, 1, 2}, {1, 1, 2}, {2, 1, 2}, {0, 2, 2}, {1, 2, 2}, {2, 2, 2}};

// Squared distances from (xi, yi, zi) to the M buffered points into D, and the slots with
// D < g into cand (returns their count), two at a time (SSE2/4.1, part of x86-64-v2). The
// expression is the oracle's, operation for operation: d = xj - xi; with MinImage
// d -= L * nearbyint(d * (1/L)) (L = 1/L = 0 on open axes leaves d unchanged: d - 0 * 0 == d);
// d2 = (dx dx + dy dy) + dz dz; no FMA. Rounding mode: the current one, as std::nearbyint.
template <bool MinImage>
std::size_t block_distances(const double* X, const double* Y, const double* Z, std::size_t M, double xi, double yi,
                            double zi, const double* L, const double* IL, double g, double* D, int32_t* cand) {
  const __m128d vxi = _mm_set1_pd(xi), vyi = _mm_set1_pd(yi), vzi = _mm_set1_pd(zi), vg = _mm_set1_pd(g);
  const __m128d lx = _mm_set1_pd(L[0]), ly = _mm_set1_pd(L[1]), lz = _mm_set1_pd(L[2]);
  const __m128d ix = _mm_set1_pd(IL[0]), iy = _mm_set1_pd(IL[1]), iz = _mm_set1_pd(IL[2]);
  constexpr int kRound = _MM_FROUND_CUR_DIRECTION | _MM_FROUND_NO_EXC;  // = std::nearbyint
  std::size_t m = 0, q = 0;
  for (; q + 2 <= M; q += 2) {
    __m128d dx = _mm_sub_pd(_mm_loadu_pd(X + q), vxi);
    __m128d dy = _mm_sub_pd(_mm_loadu_pd(Y + q), vyi);
    __m128d dz = _mm_sub_pd(_mm_loadu_pd(Z + q), vzi);
    if (MinImage) {
      dx = _mm_sub_pd(dx, _mm_mul_pd(lx, _mm_round_pd(_mm_mul_pd(dx, ix), kRound)));
      dy = _mm_sub_pd(dy, _mm_mul_pd(ly, _mm_round_pd(_mm_mul_pd(dy, iy), kRound)));
      dz = _mm_sub_pd(dz, _mm_mul_pd(lz, _mm_round_pd(_mm_mul_pd(dz, iz), kRound)));
    }
    const __m128d d2 = _mm_add_pd(_mm_add_pd(_mm_mul_pd(dx, dx), _mm_mul_pd(dy, dy)), _mm_mul_pd(dz, dz));
    _mm_storeu_pd(D + q, d2);
    const int mask = _mm_movemask_pd(_mm_cmplt_pd(d2, vg));
    cand[m] = static_cast<int32_t>(q);
    m += mask & 1;
    cand[m] = static_cast<int32_t>(q + 1);
    m += mask >> 1;
  }
  for (; q < M; ++q) {
    double dx = X[q] - xi, dy = Y[q] - yi, dz = Z[q] - zi;
    if (MinImage) {
      dx -= L[0] * std::nearbyint(dx * IL[0]);
      dy -= L[1] * std::nearbyint(dy * IL[1]);
      dz -= L[2] * std::nearbyint(dz * IL[2]);
    }
    D[q] = dx * dx + dy * dy + dz * dz;
    cand[m] = static_cast<int32_t>(q);
    m += D[q] < g;
  }
  return m;
}

}  // namespace

NeighbourList::NeighbourList(int k) : k_(k) {
  if (k < 1) throw UsageError("neighbour count k must be >= 1, got " + std::to_string(k));
}

void NeighbourList::compute(const Vec3List& positions, const Container& container) {
  run(positions, container, false, true);
}

void NeighbourList::compute_spatial(const Vec3List& positions, const Container& container, bool with_distances) {
  run(positions, container, true, with_distances);
}

void NeighbourList::run(const Vec3List& positions, const Container& container, bool spatial, bool with_distances) {
  check_input(positions, k_);
  per_ = Periodicity::of(container);
  const std::size_t n = positions.size();
  n_ = n;
  spatial_ = spatial;
  zero_rows_valid_ = false;
  const int k = k_;

  // Grid geometry per axis: origin, extent, cell count, cell width.
  double origin[3], ext[3], h[3], inv_edge[3] = {0, 0, 0};
  int nc[3];
  double coord_scale = 0;
  {
    double lo[3], hi[3];
    for (int a = 0; a < 3; ++a) lo[a] = hi[a] = positions[0][a];
    double lx = lo[0], ly = lo[1], lz = lo[2], hx = hi[0], hy = hi[1], hz = hi[2];
#pragma omp parallel for schedule(static) reduction(min : lx, ly, lz) reduction(max : hx, hy, hz)
    for (std::size_t i = 0; i < n; ++i) {
      const Vec3& p = positions[i];
      lx = std::min(lx, p[0]);
      ly = std::min(ly, p[1]);
      lz = std::min(lz, p[2]);
      hx = std::max(hx, p[0]);
      hy = std::max(hy, p[1]);
      hz = std::max(hz, p[2]);
    }
    lo[0] = lx, lo[1] = ly, lo[2] = lz, hi[0] = hx, hi[1] = hy, hi[2] = hz;
    for (int a = 0; a < 3; ++a) {
      if (per_.periodic[a]) {
        origin[a] = per_.lo[a];
        ext[a] = per_.edges[a];
        inv_edge[a] = 1.0 / per_.edges[a];
      } else {
        origin[a] = lo[a];
        ext[a] = hi[a] - lo[a];
      }
      coord_scale = std::max({coord_scale, std::abs(origin[a]), std::abs(origin[a] + ext[a])});
    }
  }
  // Cell width: about kOccupancy particles per cell over the axes that have an extent; an axis
  // thinner than one cell gets a single cell (flat layers, lines).
  constexpr double kOccupancy = 3.0;  // measured optimum for dense packings (2.5-4 are close)  // measured optimum for dense packings (2-4 are close)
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
  int bits = 1;  // Morton bits per axis
  for (int a = 0; a < 3; ++a) {
    if (active[a] && hw > 0) {
      const double cells = std::floor(ext[a] / hw);
      nc[a] = static_cast<int>(std::clamp(cells, 1.0, 1.0e6));  // < 2^21: fits the Morton key
    } else {
      nc[a] = 1;
    }
    h[a] = ext[a] > 0 ? ext[a] / nc[a] : 1.0;
    ncell *= static_cast<std::size_t>(nc[a]);
    while (bits < 21 && (1 << bits) < nc[a]) ++bits;
  }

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
  // Sort by the Morton key of the cell (stable: input order within a cell).
  TempVector<uint64_t> key(n);
  order_.resize(n);
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    int c[3];
    double uo[3];
    locate(positions[i], uo, c);
    key[i] = spread3(c[0]) | spread3(c[1]) << 1 | spread3(c[2]) << 2;
    order_[i] = static_cast<int32_t>(i);
  }
  radix_sort(key, order_, 3 * bits);
  const std::vector<int32_t>& order = order_;
  // Raw coordinates in sorted order: bonds are computed exactly as the oracle computes them.
  // Grid coordinates and cell in sorted order too (recomputed by the same function, so equal):
  // the search loop reads nothing at the random original index.
  TempVector<double> sx(n), sy(n), sz(n);
  TempVector<double> u[3];
  for (int a = 0; a < 3; ++a) u[a].resize(n);
  TempVector<int32_t> scell(n);
  std::vector<int32_t> cbeg(ncell), cend(ncell);  // sorted range of every cell (row-major id)
#pragma omp parallel for schedule(static)
  for (std::size_t c = 0; c < ncell; ++c) cbeg[c] = cend[c] = 0;
  // outside[p]: on some periodic axis the raw coordinate lies outside the box (the wrap moved it).
  std::vector<uint8_t> outside(n);
#pragma omp parallel for schedule(static)
  for (std::size_t p = 0; p < n; ++p) {
    if (p + 16 < n) __builtin_prefetch(&positions[order[p + 16]]);  // random reads: hide the latency
    const auto& r = positions[order[p]];
    sx[p] = r[0];
    sy[p] = r[1];
    sz[p] = r[2];
    int c[3];
    double uo[3];
    locate(r, uo, c);
    for (int a = 0; a < 3; ++a) u[a][p] = uo[a];
    outside[p] = !(uo[0] == r[0] - origin[0] && uo[1] == r[1] - origin[1] && uo[2] == r[2] - origin[2]);
    scell[p] = static_cast<int32_t>((static_cast<std::size_t>(c[2]) * nc[1] + c[1]) * nc[0] + c[0]);
  }
#pragma omp parallel for schedule(static)
  for (std::size_t p = 0; p < n; ++p) {
    if (p == 0 || key[p] != key[p - 1]) cbeg[scell[p]] = static_cast<int32_t>(p);
    if (p + 1 == n || key[p + 1] != key[p]) cend[scell[p]] = static_cast<int32_t>(p + 1);
  }
  // Three short serial tasks side by side (the output allocation is a zero fill of N x k).
  std::vector<uint8_t> cell_out(ncell, 0);
  std::vector<int32_t> runs;
#pragma omp parallel sections
  {
#pragma omp section
    {
      // Cells holding a particle outside the box (periodic axes): blocks with one need the image.
      for (std::size_t p = 0; p < n; ++p)
        if (outside[p]) cell_out[scell[p]] = 1;
    }
#pragma omp section
    {
      // Runs of equal cells (the non-empty cells in sorted order): runs[r] .. runs[r+1].
      runs.reserve(n / 2 + 2);
      for (std::size_t p = 0; p < n; ++p)
        if (p == 0 || key[p] != key[p - 1]) runs.push_back(static_cast<int32_t>(p));
      runs.push_back(static_cast<int32_t>(n));
    }
#pragma omp section
    ids_.resize(n * k);
#pragma omp section
    {
      if (with_distances)
        dist2_.resize(n * k);
      else
        std::vector<double>().swap(dist2_);
    }
  }
  std::vector<uint8_t>().swap(outside);
  TempVector<uint64_t>().swap(key);
  const std::size_t nruns = runs.size() - 1;
  zero_rows_.clear();
  std::vector<std::vector<int32_t>> zero_rows_of_thread;
  const bool px = per_.periodic[0], py = per_.periodic[1], pz = per_.periodic[2];
  const double Lx = per_.edges[0], Ly = per_.edges[1], Lz = per_.edges[2];
  const double ilx = inv_edge[0], ily = inv_edge[1], ilz = inv_edge[2];
  const double inf = std::numeric_limits<double>::infinity();
  // Absolute safety margin on the certainty bound (rounding of coordinates vs cell faces).
  const double margin = 1e-12 * (coord_scale + 1.0);
  // Minimum-image constants of the block path (0 on open axes: no correction).
  const double LL[3] = {px ? Lx : 0.0, py ? Ly : 0.0, pz ? Lz : 0.0};
  const double IL[3] = {px ? ilx : 0.0, py ? ily : 0.0, pz ? ilz : 0.0};
  // The block path needs each periodic axis to have >= 3 cells (no cell gathered twice).
  bool fast_ok = true;
  for (int a = 0; a < 3; ++a) fast_ok &= !per_.periodic[a] || nc[a] >= 3;

#pragma omp parallel
  {
    double bd[64];
    int32_t bi[64], bp[64];
    std::vector<double> bdv, bxv, byv, bzv, dv;
    std::vector<int32_t> biv, bpv, bqv, candv;
    if (k > 64) {
      bdv.resize(k);
      biv.resize(k);
      bpv.resize(k);
    }
    std::vector<int32_t> rowsv(k);
    int32_t* R = rowsv.data();
    double* BD = k > 64 ? bdv.data() : bd;
    int32_t* BI = k > 64 ? biv.data() : bi;
    int32_t* BP = k > 64 ? bpv.data() : bp;
    std::size_t cap = 0;
    const auto reserve = [&](std::size_t m) {
      if (m <= cap) return;
      cap = std::max<std::size_t>(2 * m, 256);
      bxv.resize(cap);
      byv.resize(cap);
      bzv.resize(cap);
      dv.resize(cap);
      bqv.resize(cap);
      candv.resize(cap);
    };
    reserve(256);
    std::vector<int32_t> zeros;  // this thread's rows with a neighbour at distance 0
    double guess = 0;  // k-th squared distance of this thread's previous block-path particle
    // Output of one particle (sorted position p, k entries of (d2, input index, sorted row)).
    const auto emit = [&](std::size_t p, const int32_t* rows) {
      const std::size_t row = spatial ? p : static_cast<std::size_t>(order[p]);
      int32_t* out = ids_.data() + row * k;
      for (int t = 0; t < k; ++t) out[t] = spatial ? rows[t] : BI[t];
      if (with_distances) {
        double* outd = dist2_.data() + row * k;
        for (int t = 0; t < k; ++t) outd[t] = BD[t];
      }
      if (BD[0] == 0.0) zeros.push_back(static_cast<int32_t>(row));
    };
#pragma omp for schedule(static)
    for (std::size_t r = 0; r < nruns; ++r) {
      const std::size_t b = runs[r], e = runs[r + 1];
      const int32_t cid = scell[b];
      const int c[3] = {static_cast<int>(cid % nc[0]), static_cast<int>((cid / nc[0]) % nc[1]),
                        static_cast<int>(cid / (static_cast<int64_t>(nc[0]) * nc[1]))};
      // Gather the 3x3x3 block, the centre cell first (slot p - b is particle p): its near
      // candidates also come first, and self is found by slot.
      std::size_t M = 0;
      // Minimum image needed in this block? Not when, on every periodic axis, the block does not
      // wrap and the axis has >= 7 cells, and every raw coordinate of the block lies inside the
      // box: then |d| < 3h < L/2, so nearbyint(d / L) = 0 and the oracle's correction is exactly 0.
      bool need_image = false;
      if (fast_ok) {
        int cs[3][3];
        bool cv[3][3];
        for (int a = 0; a < 3; ++a) {
          if (per_.periodic[a] && !(nc[a] >= 7 && c[a] >= 1 && c[a] + 2 <= nc[a])) need_image = true;
          for (int o = 0; o < 3; ++o) {
            int v = c[a] + o - 1;
            cv[a][o] = true;
            if (v < 0 || v >= nc[a]) {
              if (!per_.periodic[a]) cv[a][o] = false;
              v = v < 0 ? v + nc[a] : v - nc[a];
            }
            cs[a][o] = v;
          }
        }
        for (int t = 0; t < 27; ++t) {
          const int o = t == 0 ? 13 : (t <= 13 ? t - 1 : t);
          const int ox = kBlock[o][0], oy = kBlock[o][1], oz = kBlock[o][2];
          if (!(cv[0][ox] && cv[1][oy] && cv[2][oz])) continue;
          const std::size_t cell = (static_cast<std::size_t>(cs[2][oz]) * nc[1] + cs[1][oy]) * nc[0] + cs[0][ox];
          const std::size_t q0 = cbeg[cell], q1 = cend[cell];
          need_image |= cell_out[cell] != 0;
          reserve(M + (q1 - q0));
          for (std::size_t q = q0; q < q1; ++q, ++M) {
            bxv[M] = sx[q];
            byv[M] = sy[q];
            bzv[M] = sz[q];
            bqv[M] = static_cast<int32_t>(q);
          }
        }
      }
      const double* X = bxv.data();
      const double* Y = byv.data();
      const double* Z = bzv.data();
      double* D = dv.data();
      int32_t* cand = candv.data();
      for (std::size_t p = b; p < e; ++p) {
        const int32_t self = order[p];
        const double xi = sx[p], yi = sy[p], zi = sz[p];
        const double ui[3] = {u[0][p], u[1][p], u[2][p]};
        bool have_d = false;  // D holds the squared distances to the whole block
        const std::size_t selfslot = p - b;
        if (fast_ok && M > static_cast<std::size_t>(k)) {
          double bound = inf;
          for (int a = 0; a < 3; ++a) {
            const bool open_lo = !per_.periodic[a] && c[a] == 0, open_hi = !per_.periodic[a] && c[a] == nc[a] - 1;
            if (!open_lo) bound = std::min(bound, ui[a] - (c[a] - 1) * h[a]);
            if (!open_hi) bound = std::min(bound, (c[a] + 2) * h[a] - ui[a]);
          }
          const double bnd = bound - margin;
          if (bnd > 0) {
            // Candidates strictly below a radius g <= the certainty radius: when at least k are
            // found, the k best of all particles are among them (everything else has d2 >= g).
            // g is first guessed from the previous particle's k-th distance (spatially sorted, so
            // similar; 1.44 = 1.2^2 slack), which keeps far fewer candidates for the insertion;
            // too small a guess just repeats the compaction at the certainty radius. The result
            // does not depend on the guess.
            const double thr = bnd * bnd;
            const double g = guess > 0 && guess * 1.44 < thr ? guess * 1.44 : thr;
            // First pass: self (d2 = 0 < g) is among the m candidates, skipped by slot below.
            std::size_t m = need_image ? block_distances<true>(X, Y, Z, M, xi, yi, zi, LL, IL, g, D, cand)
                                       : block_distances<false>(X, Y, Z, M, xi, yi, zi, LL, IL, g, D, cand);
            have_d = true;
            std::size_t others = m - 1;
            if (others < static_cast<std::size_t>(k) && g < thr) {
              D[selfslot] = inf;
              m = 0;
              for (std::size_t q = 0; q < M; ++q) {
                cand[m] = static_cast<int32_t>(q);
                m += D[q] < thr;
              }
              others = m;
            }
            if (others >= static_cast<std::size_t>(k)) {
              int cnt = 0;
              for (std::size_t t = 0; t < m; ++t) {
                const int32_t s = cand[t];
                if (static_cast<std::size_t>(s) == selfslot) continue;
                insert(D[s], order[bqv[s]], s, k, cnt, BD, BI, BP);
              }
              guess = BD[k - 1];
              for (int t = 0; t < k; ++t) R[t] = bqv[BP[t]];
              emit(p, R);
              continue;
            }
          }
        }
        // General expanding search. With a gathered block, its candidates seed the k best (the
        // block is shells 0 and 1), and the search goes on from shell 1's stopping test.
        int count = 0;
        int plo[3] = {1, 1, 1}, phi[3] = {0, 0, 0};  // previous shell's offset intervals (empty)
        int s0 = 0;
        const bool seeded = fast_ok && M > 0;
        if (seeded) {
          if (!have_d)
            need_image ? block_distances<true>(X, Y, Z, M, xi, yi, zi, LL, IL, -1.0, D, cand)
                       : block_distances<false>(X, Y, Z, M, xi, yi, zi, LL, IL, -1.0, D, cand);
          for (std::size_t q = 0; q < M; ++q)
            if (q != selfslot) insert(D[q], order[bqv[q]], bqv[q], k, count, BD, BI, BP);
          s0 = 1;
          for (int a = 0; a < 3; ++a) plo[a] = phi[a] = 0;  // shell 0's interval
        }
        for (int s = s0;; ++s) {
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
          for (int ox = lo[0]; ox <= hi[0] && !(seeded && s == 1); ++ox) {
            const bool inx = ox >= plo[0] && ox <= phi[0];
            const double gx = gap(0, ox), gx2 = gx * gx;
            if (count == k && gx2 > BD[k - 1] * (1 + 1e-9)) continue;
            int cx = c[0] + ox;
            if (cx < 0) cx += nc[0];
            else if (cx >= nc[0]) cx -= nc[0];
            for (int oy = lo[1]; oy <= hi[1]; ++oy) {
              const bool iny = oy >= plo[1] && oy <= phi[1];
              const double gy = gap(1, oy), gxy2 = gx2 + gy * gy;
              if (count == k && gxy2 > BD[k - 1] * (1 + 1e-9)) continue;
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
                if (count == k && gxy2 + gz * gz > BD[k - 1] * (1 + 1e-9)) continue;
                int cz = c[2] + oz;
                if (cz < 0) cz += nc[2];
                else if (cz >= nc[2]) cz -= nc[2];
                const std::size_t cell = row + static_cast<std::size_t>(cz) * nc[1] * nc[0];
                const std::size_t q0 = cbeg[cell], q1 = cend[cell];
                for (std::size_t q = q0; q < q1; ++q) {
                  const int32_t j = order[q];
                  if (j == self) continue;
                  double dx = sx[q] - xi, dy = sy[q] - yi, dz = sz[q] - zi;
                  if (px) dx -= Lx * std::nearbyint(dx * ilx);
                  if (py) dy -= Ly * std::nearbyint(dy * ily);
                  if (pz) dz -= Lz * std::nearbyint(dz * ilz);
                  const double d2 = dx * dx + dy * dy + dz * dz;
                  insert(d2, j, static_cast<int32_t>(q), k, count, BD, BI, BP);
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
            if (bnd > 0 && BD[k - 1] < bnd * bnd) break;
          }
        }
        emit(p, BP);
      }
    }
#pragma omp critical(gx_knn_zero_rows)
    zero_rows_of_thread.push_back(std::move(zeros));
  }
  for (const auto& z : zero_rows_of_thread) zero_rows_.insert(zero_rows_.end(), z.begin(), z.end());
  std::sort(zero_rows_.begin(), zero_rows_.end());
  zero_rows_valid_ = true;
}


int64_t NeighbourList::first_coincident() const {
  if (zero_rows_valid_) return zero_rows_.empty() ? -1 : zero_rows_.front();
  if (dist2_.size() != ids_.size()) throw UsageError("NeighbourList::first_coincident: list holds no distances");
  for (std::size_t i = 0; i < n_; ++i)
    if (dist2_[i * k_] == 0.0) return static_cast<int64_t>(i);
  return -1;
}

const std::vector<int32_t>& NeighbourList::coincident_rows() const {
  if (!zero_rows_valid_) throw UsageError("NeighbourList::coincident_rows: only a computed list has them");
  return zero_rows_;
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
