#include "gx/ana/voronoi.hpp"

#include <Eigen/Geometry>
#include <omp.h>

#include <algorithm>
#include <cstring>
#include <cmath>
#include <string>
#include <type_traits>

#include "gx/errors.hpp"

#ifdef __SSE2__
#include <emmintrin.h>
#endif


namespace gx::ana {

const char* cell_status_name(CellStatus s) {
  switch (s) {
    case CellStatus::ok: return "ok";
    case CellStatus::estimated_boundary: return "estimated_boundary";
    case CellStatus::cut_unknown: return "cut_unknown";
    case CellStatus::failed: return "failed";
  }
  return "?";
}

// ---------------------------------------------------------------------------------------------
// ConvexCell

void ConvexCell::init_box(const Vec3& lo, const Vec3& hi, const std::array<int64_t, 6>& labels, double eps) {
  eps_ = eps;
  empty_ = false;
  failed_ = false;
  v_.resize(8);
  for (int k = 0; k < 8; ++k)
    v_[k] = Vec3((k & 1) ? hi.x() : lo.x(), (k & 2) ? hi.y() : lo.y(), (k & 4) ? hi.z() : lo.z());
  // Faces counter-clockwise seen from outside (outward normals -x +x -y +y -z +z).
  static const int kFaces[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4},
                                   {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
  fv_.clear();
  fstart_.assign(1, 0);
  flabel_.clear();
  for (int f = 0; f < 6; ++f) {
    for (int k = 0; k < 4; ++k) fv_.push_back(kFaces[f][k]);
    fstart_.push_back(static_cast<int>(fv_.size()));
    flabel_.push_back(labels[f]);
  }
  max_r2_ = 0;
  for (const auto& p : v_) max_r2_ = std::max(max_r2_, p.squaredNorm());
}

bool ConvexCell::cuts(const Vec3& n, double h) const {
  if (empty_) return false;
  const double e = eps_ * n.norm();
  for (const auto& p : v_)
    if (n.dot(p) - h > e) return true;
  return false;
}

bool ConvexCell::clip(const Vec3& n, double h, int64_t label) {
  if (empty_ || failed_) return false;
  const double e = eps_ * n.norm();
  const int nv = static_cast<int>(v_.size());
  s_.resize(nv);
  bool any_out = false, any_in = false;
  for (int k = 0; k < nv; ++k) {
    const double s = n.dot(v_[k]) - h;
    s_[k] = s;
    if (s > e)
      any_out = true;
    else
      any_in = true;
  }
  if (!any_out) return false;
  if (!any_in) {
    empty_ = true;
    v_.clear();
    fv_.clear();
    fstart_.assign(1, 0);
    flabel_.clear();
    max_r2_ = 0;
    return true;
  }
  xcache_.clear();
  newedges_.clear();
  fv2_.clear();
  fstart2_.assign(1, 0);
  flabel2_.clear();
  const int nf = static_cast<int>(flabel_.size());
  for (int f = 0; f < nf; ++f) {
    const int b = fstart_[f], en = fstart_[f + 1];
    bool fout = false;
    for (int k = b; k < en; ++k)
      if (s_[fv_[k]] > e) {
        fout = true;
        break;
      }
    const int start = static_cast<int>(fv2_.size());
    if (!fout) {
      for (int k = b; k < en; ++k) fv2_.push_back(fv_[k]);
    } else {
      for (int k = b; k < en; ++k) {
        const int a = fv_[k];
        const int c = fv_[k + 1 < en ? k + 1 : b];
        const double sa = s_[a], sc = s_[c];
        if (sa <= e) fv2_.push_back(a);
        if ((sa < -e && sc > e) || (sa > e && sc < -e)) {
          const int in = sa < -e ? a : c;
          const int out = sa < -e ? c : a;
          int idx = -1;
          for (const auto& x : xcache_)
            if (x[0] == in && x[1] == out) {
              idx = x[2];
              break;
            }
          if (idx < 0) {
            const double si = s_[in], so = s_[out];
            const double t = si / (si - so);
            const Vec3 pin = v_[in], pout = v_[out];
            idx = static_cast<int>(v_.size());
            v_.push_back(pin + t * (pout - pin));
            s_.push_back(0.0);
            xcache_.push_back({in, out, idx});
          }
          fv2_.push_back(idx);
        }
      }
    }
    const int m = static_cast<int>(fv2_.size()) - start;
    bool all_on = true;
    for (int k = start; k < start + m; ++k)
      if (std::abs(s_[fv2_[k]]) > e) {
        all_on = false;
        break;
      }
    if (m < 3 || all_on) {
      fv2_.resize(start);
      continue;
    }
    // Edges of this face lying on the cut plane bound the new face (traversed the other way).
    for (int k = start; k < start + m; ++k) {
      const int a = fv2_[k];
      const int c = fv2_[k + 1 < start + m ? k + 1 : start];
      if (std::abs(s_[a]) <= e && std::abs(s_[c]) <= e) newedges_.push_back({c, a});
    }
    fstart2_.push_back(static_cast<int>(fv2_.size()));
    flabel2_.push_back(flabel_[f]);
  }
  // Chain the new face.
  const int ne = static_cast<int>(newedges_.size());
  if (ne < 3) {
    failed_ = true;
    return true;
  }
  chain_.clear();
  const int first = newedges_[0][0];
  int cur = first;
  for (int step = 0; step < ne; ++step) {
    chain_.push_back(cur);
    int nxt = -1;
    for (const auto& ed : newedges_)
      if (ed[0] == cur) {
        nxt = ed[1];
        break;
      }
    if (nxt < 0) {
      failed_ = true;
      return true;
    }
    cur = nxt;
    if (cur == first) break;
  }
  if (cur != first || static_cast<int>(chain_.size()) != ne) {
    failed_ = true;
    return true;
  }
  for (int x : chain_) fv2_.push_back(x);
  fstart2_.push_back(static_cast<int>(fv2_.size()));
  flabel2_.push_back(label);
  // Compact the vertices.
  const int nv2 = static_cast<int>(v_.size());
  remap_.assign(nv2, -1);
  v2_.clear();
  max_r2_ = 0;
  for (int& x : fv2_) {
    if (remap_[x] < 0) {
      remap_[x] = static_cast<int>(v2_.size());
      v2_.push_back(v_[x]);
      max_r2_ = std::max(max_r2_, v_[x].squaredNorm());
    }
    x = remap_[x];
  }
  v_.swap(v2_);
  fv_.swap(fv2_);
  fstart_.swap(fstart2_);
  flabel_.swap(flabel2_);
  return true;
}

double ConvexCell::volume() const {
  if (empty_) return 0.0;
  double vol = 0;
  const int nf = static_cast<int>(flabel_.size());
  for (int f = 0; f < nf; ++f) {
    const int b = fstart_[f], en = fstart_[f + 1];
    const Vec3& p0 = v_[fv_[b]];
    for (int k = b + 1; k + 1 < en; ++k) vol += p0.dot(v_[fv_[k]].cross(v_[fv_[k + 1]]));
  }
  return vol / 6.0;
}

double ConvexCell::face_area(int f) const {
  const int b = fstart_[f], en = fstart_[f + 1];
  const Vec3& p0 = v_[fv_[b]];
  Vec3 a = Vec3::Zero();
  for (int k = b + 1; k + 1 < en; ++k) a += (v_[fv_[k]] - p0).cross(v_[fv_[k + 1]] - p0);
  return 0.5 * a.norm();
}

void ConvexCell::faces(std::vector<std::pair<int64_t, double>>& out) const {
  out.clear();
  for (int f = 0; f < num_faces(); ++f) out.push_back({flabel_[f], face_area(f)});
}

double ConvexCell::face_distance(int f) const {
  const int b = fstart_[f], en = fstart_[f + 1];
  const Vec3& p0 = v_[fv_[b]];
  Vec3 a = Vec3::Zero();
  for (int k = b + 1; k + 1 < en; ++k) a += (v_[fv_[k]] - p0).cross(v_[fv_[k + 1]] - p0);
  const double an = a.norm();
  double best = std::numeric_limits<double>::infinity();
  if (an > 0) {
    const Vec3 nrm = a / an;
    const double hp = nrm.dot(p0);
    const Vec3 q = hp * nrm;
    bool inside = true;
    for (int k = b; k < en; ++k) {
      const Vec3& pa = v_[fv_[k]];
      const Vec3& pc = v_[fv_[k + 1 < en ? k + 1 : b]];
      if ((pc - pa).cross(q - pa).dot(nrm) < 0) {
        inside = false;
        break;
      }
    }
    if (inside) return std::abs(hp);
  }
  for (int k = b; k < en; ++k) {
    const Vec3& pa = v_[fv_[k]];
    const Vec3& pc = v_[fv_[k + 1 < en ? k + 1 : b]];
    const Vec3 ab = pc - pa;
    const double l2 = ab.squaredNorm();
    double t = l2 > 0 ? -pa.dot(ab) / l2 : 0.0;
    t = std::clamp(t, 0.0, 1.0);
    best = std::min(best, (pa + t * ab).norm());
  }
  return best;
}

// ---------------------------------------------------------------------------------------------
// FastCell: the fast clipper (the dual representation of Ray, Sokolov, Lefebvre & Levy 2018,
// "Meshless Voronoi on the GPU", and of geogram's ConvexCell). The cell is stored as its planes
// and one triangle per polyhedron vertex: three plane indices, counter-clockwise seen from
// outside, the three neighbouring triangles across its edges (slot i: the edge p[i] -> p[i+1])
// and the cached vertex position. Arrays are structures of arrays, so that the one pass every
// plane costs (a signed distance per vertex) runs two vertices per SSE2 instruction. A cut
// removes the triangles whose vertex lies strictly outside, reads the boundary of the removed
// patch off their edges (one "next plane" entry per boundary edge), and fans that loop to the
// new plane; new vertices are interpolated on the cut edges. A vertex where more than three
// faces meet (lattices) is several triangles at one point, so degenerate cells need no special
// case. Any inconsistency (the removed patch is not a disk) reports failed(); the caller then
// redoes the cell with the face-list ConvexCell. Storage is per thread and only grows.
namespace {

class FastCell {
 public:
  FastCell() { grow(256, 128); }

  void init_box(const Vec3& lo, const Vec3& hi, const std::array<int64_t, 6>& labels, double eps) {
    eps_ = eps;
    empty_ = failed_ = false;
    // Planes -x +x -y +y -z +z as n.x <= h.
    for (int p = 0; p < 6; ++p) {
      const int a = p >> 1;
      const bool up = p & 1;
      pnx_[p] = a == 0 ? (up ? 1.0 : -1.0) : 0.0;
      pny_[p] = a == 1 ? (up ? 1.0 : -1.0) : 0.0;
      pnz_[p] = a == 2 ? (up ? 1.0 : -1.0) : 0.0;
      ph_[p] = up ? hi[a] : -lo[a];
      plab_[p] = labels[p];
      for (int c = 0; c < 3; ++c) fx_[3 * p + c] = c == a ? (up ? hi[a] : lo[a]) : 0.0;
    }
    np_ = 6;
    // The cube's 8 vertex triangles and their neighbours, built once in the layout of tp_ and
    // tn_ (four entries per triangle), so that a cell starts with two copies.
    struct Table {
      uint16_t tp[32];
      uint32_t tn[32];
      Table() {
        uint16_t p[8][3];
        for (int k = 0; k < 8; ++k) {
          const int px = (k & 1) ? 1 : 0, py = (k & 2) ? 3 : 2, pz = (k & 4) ? 5 : 4;
          // Counter-clockwise seen from outside: det(n_a, n_b, n_c) > 0 for the axis normals.
          const int sgn = ((k & 1) ? 1 : -1) * ((k & 2) ? 1 : -1) * ((k & 4) ? 1 : -1);
          p[k][0] = static_cast<uint16_t>(px);
          p[k][1] = static_cast<uint16_t>(sgn > 0 ? py : pz);
          p[k][2] = static_cast<uint16_t>(sgn > 0 ? pz : py);
          for (int i = 0; i < 3; ++i) tp[4 * k + i] = p[k][i];
          tp[4 * k + 3] = p[k][0];  // so that tp_[sl + 1] is the plane after slot sl
          tn[4 * k + 3] = 0;
        }
        for (int t = 0; t < 8; ++t)
          for (int i = 0; i < 3; ++i) {
            const int a = p[t][i], b = p[t][(i + 1) % 3];
            for (int u = 0; u < 8; ++u)
              for (int j = 0; j < 3; ++j)
                if (p[u][j] == b && p[u][(j + 1) % 3] == a) tn[4 * t + i] = static_cast<uint32_t>(u << 2 | j);
          }
      }
    };
    static const Table table;
    std::memcpy(tp_.data(), table.tp, sizeof table.tp);
    std::memcpy(tn_.data(), table.tn, sizeof table.tn);  // (triangle << 2) | slot
    max_r2_ = 0;
    for (int k = 0; k < 8; ++k) {
      vx_[k] = (k & 1) ? hi.x() : lo.x();
      vy_[k] = (k & 2) ? hi.y() : lo.y();
      vz_[k] = (k & 4) ? hi.z() : lo.z();
      r2_[k] = vx_[k] * vx_[k] + vy_[k] * vy_[k] + vz_[k] * vz_[k];
      max_r2_ = std::max(max_r2_, r2_[k]);
    }
    nt_ = 8;
  }

  // Keeps {x : n.x <= h}; the tolerance is eps * |n| (vertices within it count as on the plane).
  void clip(const Vec3& n, double h, int64_t label) { clip(n.x(), n.y(), n.z(), h, eps_ * n.norm(), label); }

  // Same with the tolerance e given (already scaled by |n|).
  // Not inlined into the candidate loop: it has its own registers then (measured: no slower).
  __attribute__((noinline)) void clip(double nx, double ny, double nz, double h, double e, int64_t label) {
    if (empty_ || failed_) return;
    if (nt_ + np_ + 4 > cap_t_ || np_ + 2 > cap_p_) {
      grow(2 * (nt_ + np_ + 4), 2 * (np_ + 2));
      if (failed_) return;
    }
    const int T = nt_;
    double* __restrict s = s_.data();
    double* __restrict X = vx_.data();
    double* __restrict Y = vy_.data();
    double* __restrict Z = vz_.data();
    uint64_t* __restrict mask = mask_.data();
    double* __restrict R2 = r2_.data();
    // Signed distances, two vertices per SSE2 instruction; the outside ones as a bit mask. The
    // same pass takes the largest |v|^2 of the vertices that stay: with the new vertices' it is
    // the new max_r2_, exactly, without a data-dependent recompute pass after the cut. The
    // padding lanes past T (their entries are dead) get R2 = 0, so that they add nothing.
    std::memset(R2 + T, 0, 4 * sizeof(double));
    uint64_t any = 0;
    double keep_r2 = 0;
    for (int base = 0; base < T; base += 64) {
      const int end = std::min(T, base + 64);
      uint64_t acc = 0;
      int t = base;
#ifdef __SSE2__
      const __m128d NX = _mm_set1_pd(nx), NY = _mm_set1_pd(ny), NZ = _mm_set1_pd(nz), H = _mm_set1_pd(h),
                    E = _mm_set1_pd(e);
      // One accumulator: with two, the sixteen xmm registers run out and one lives on the stack.
      __m128d K = _mm_setzero_pd();
      auto dist2 = [&](int i) {
        return _mm_sub_pd(_mm_add_pd(_mm_add_pd(_mm_mul_pd(NX, _mm_loadu_pd(X + i)),
                                                _mm_mul_pd(NY, _mm_loadu_pd(Y + i))),
                                     _mm_mul_pd(NZ, _mm_loadu_pd(Z + i))),
                          H);
      };
      // Four vertices per iteration up to end rounded up (the arrays are padded by 4 and hold
      // finite values there); the lanes past end are masked off: no tail loops.
      for (; t < end; t += 4) {
        const __m128d v0 = dist2(t), v1 = dist2(t + 2);
        _mm_storeu_pd(s + t, v0);
        _mm_storeu_pd(s + t + 2, v1);
        const __m128d o0 = _mm_cmpgt_pd(v0, E), o1 = _mm_cmpgt_pd(v1, E);
        K = _mm_max_pd(K, _mm_max_pd(_mm_andnot_pd(o0, _mm_loadu_pd(R2 + t)),
                                      _mm_andnot_pd(o1, _mm_loadu_pd(R2 + t + 2))));
        const int mm = _mm_movemask_pd(o0) | _mm_movemask_pd(o1) << 2;
        acc |= static_cast<uint64_t>(mm) << (t - base);
      }
      if (end - base < 64) acc &= (uint64_t{1} << (end - base)) - 1;
      keep_r2 = std::max(keep_r2, std::max(_mm_cvtsd_f64(K), _mm_cvtsd_f64(_mm_unpackhi_pd(K, K))));
#endif
      for (; t < end; ++t) {
        s[t] = nx * X[t] + ny * Y[t] + nz * Z[t] - h;
        acc |= static_cast<uint64_t>(s[t] > e ? 1 : 0) << (t - base);
        if (!(s[t] > e)) keep_r2 = std::max(keep_r2, R2[t]);
      }
      mask[base >> 6] = acc;
      any |= acc;
    }
    if (any == 0) return;
    // Boundary edges of the removed patch: slot i of a removed triangle whose neighbour stays.
    // Each plane may start at most one boundary edge (else the patch is not a disk).
    if (++stamp_ == 0) {
      for (auto& p : pscr_) p.stamp = 0;
      stamp_ = 1;
    }
    const uint32_t stamp = stamp_;
    PlaneScratch* __restrict ps = pscr_.data();
    EdgeScratch* __restrict es = escr_.data();
    uint16_t* __restrict rem = rem_.data();
    uint16_t* __restrict tp = tp_.data();
    uint32_t* __restrict tn = tn_.data();
    int k = 0, nbd = 0;
    int bad = 0;
    // Three passes: the first lists the boundary slots (tr << 2 | i) without a data-dependent
    // branch (whether a neighbour is removed too is a coin flip); the second computes the new
    // vertices and links the boundary planes; the third writes the new triangles.
    uint32_t* __restrict bnd = bnd_.data();
    if (T <= 64) {
      // One mask word: whether a neighbour stays is a bit test of it, not a load of its s.
      const uint64_t out = mask[0];
      uint64_t bits = out;
      while (bits) {
        const int tr = __builtin_ctzll(bits);
        bits &= bits - 1;
        rem[k++] = static_cast<uint16_t>(tr);
        for (int i = 0; i < 3; ++i) {
          const uint32_t sl = static_cast<uint32_t>(tr) << 2 | static_cast<uint32_t>(i);
          bnd[nbd] = sl;
          nbd += static_cast<int>(!((out >> (tn[sl] >> 2)) & 1));
        }
      }
    } else {
      for (int w = 0; w * 64 < T; ++w) {
        uint64_t bits = mask[w];
        while (bits) {
          const int tr = w * 64 + __builtin_ctzll(bits);
          bits &= bits - 1;
          rem[k++] = static_cast<uint16_t>(tr);
          for (int i = 0; i < 3; ++i) {
            const uint32_t sl = static_cast<uint32_t>(tr) << 2 | static_cast<uint32_t>(i);
            bnd[nbd] = sl;
            nbd += static_cast<int>(!(s[tn[sl] >> 2] > e));
          }
        }
      }
    }
    if (k == T) {
      empty_ = true;
      return;
    }
    if (nbd < 3) return fail();
    // A consistent cut starts each boundary edge at a distinct plane, so nbd <= np_ and, by the
    // capacity test above, T + nbd - k + 4 <= cap_t_. The loop check comes only after the fan
    // (below); this keeps an inconsistent cut's writes in range until then.
    if (T + (nbd - k) + 4 > cap_t_) return fail();
    // Boundary edge r becomes new triangle rem[r]: the removed slots first, then new ones at
    // the end. (A plain loop: nbd - k is small, mostly 2, and a vectorised fill costs more than
    // it saves.)
    for (int j = k, id = T; j < nbd; ++j, ++id) {
      __asm__("" : "+r"(id));  // keeps the vectoriser off this loop
      rem[j] = static_cast<uint16_t>(id);
    }
    // Per boundary edge r (plane a -> plane b): the new vertex (on the edge, at the cut
    // plane), the link to the kept side, and per plane a the edge's next plane and triangle.
    // All scratch is written before any triangle is, as the new triangles reuse removed slots.
    for (int r = 0; r < nbd; ++r) {
      const uint32_t sl = bnd[r];  // slot index: (tr << 2) | i
      const int tr = static_cast<int>(sl >> 2);
      const uint32_t link = tn[sl];
      const int u = static_cast<int>(link >> 2);
      const double su = s[u], st = s[tr];
      const int a = tp[sl];
      ps[a] = PlaneScratch{stamp, tp[sl + 1], rem[r]};
      // lam = clamp(su / (su - st), 0, 1) by SSE maxsd/minsd: std::clamp and std::max compile
      // to a branch on the division's result.
#ifdef __SSE2__
      const double lam = _mm_cvtsd_f64(
          _mm_min_sd(_mm_max_sd(_mm_set_sd(su / (su - st)), _mm_setzero_pd()), _mm_set_sd(1.0)));
#else
      const double lam = std::clamp(su / (su - st), 0.0, 1.0);
#endif
      es[r] = EdgeScratch{X[u] + lam * (X[tr] - X[u]), Y[u] + lam * (Y[tr] - Y[u]), Z[u] + lam * (Z[tr] - Z[u]),
                          link, static_cast<uint32_t>(a)};
    }
    const int P = np_++;
    pnx_[P] = nx;
    pny_[P] = ny;
    pnz_[P] = nz;
    ph_[P] = h;
    plab_[P] = label;
    {
      const double sc = h / (nx * nx + ny * ny + nz * nz);
      fx_[3 * P] = sc * nx;
      fx_[3 * P + 1] = sc * ny;
      fx_[3 * P + 2] = sc * nz;
    }
    // Fan the boundary loop to the new plane: the triangle of edge a -> b is (a, b, P); its
    // edge 0 faces the kept neighbour, edge 1 the next new triangle (that one's edge 2). The
    // triangles are written from the per-plane links, independently of each other.
    // The boundary must be one loop through nbd distinct planes of this cut (a plane starting
    // two boundary edges fails this too: fewer than nbd planes are stamped). Walking it (aw) is
    // a chain of dependent loads, so it only feeds the check after the loop; before the check
    // the indices stay in range (see the test of nbd above), and a failed cut leaves a cell
    // that is given up anyway.
    double new_r2 = 0;
    const int a0 = static_cast<int>(es[0].plane);
    int aw = a0, back = 0;
    for (int r = 0; r < nbd; ++r) {
      bad |= static_cast<int>(ps[aw].stamp != stamp);
      aw = ps[aw].next;
      back += static_cast<int>(aw == a0);
      const int id_cur = rem[r];
      const EdgeScratch& ed = es[r];
      const int a = static_cast<int>(ed.plane), b = ps[a].next;
      const int id_next = ps[b].tri;
      const double x = ed.x, y = ed.y, z = ed.z;
      X[id_cur] = x;
      Y[id_cur] = y;
      Z[id_cur] = z;
      const double rr = x * x + y * y + z * z;
      R2[id_cur] = rr;
      new_r2 = std::max(new_r2, rr);
      const uint64_t planes = static_cast<uint64_t>(a) | static_cast<uint64_t>(b) << 16 |
                              static_cast<uint64_t>(P) << 32 | static_cast<uint64_t>(a) << 48;
      std::memcpy(tp + 4 * id_cur, &planes, sizeof planes);  // (a, b, P, a), one store
      const uint32_t link = ed.link;
      tn[4 * id_cur] = link;
      tn[4 * id_cur + 1] = static_cast<uint32_t>(id_next) << 2 | 2u;
      tn[4 * id_next + 2] = static_cast<uint32_t>(id_cur) << 2 | 1u;
      tn[link] = static_cast<uint32_t>(id_cur) << 2;
    }
    bad |= static_cast<int>(back != 1) | static_cast<int>(aw != a0);
    if (bad) return fail();
    if (nbd >= k) {
      nt_ = T + (nbd - k);
    } else {
      // Fewer new vertices than removed ones (whole faces went): move the last triangles into
      // the holes so that the arrays stay dense.
      uint8_t* hole = hole_.data();
      for (int r = nbd; r < k; ++r) hole[rem[r]] = 1;
      int Tn = T;
      for (int r = nbd; r < k; ++r) {
        const int hs = rem[r];
        while (Tn > 0 && hole[Tn - 1]) hole[--Tn] = 0;
        if (hs >= Tn) continue;
        const int from = --Tn;
        X[hs] = X[from];
        Y[hs] = Y[from];
        Z[hs] = Z[from];
        R2[hs] = R2[from];
        std::memcpy(tp + 4 * hs, tp + 4 * from, 4 * sizeof(uint16_t));
        std::memcpy(tn + 4 * hs, tn + 4 * from, 4 * sizeof(uint32_t));
        for (int i = 0; i < 3; ++i) {
          const uint32_t link = tn[4 * hs + i];
          tn[link] = static_cast<uint32_t>(hs) << 2 | static_cast<uint32_t>(i);
        }
        hole[hs] = 0;
      }
      nt_ = Tn;
    }
    max_r2_ = std::max(keep_r2, new_r2);
  }

  double max_radius2() const { return max_r2_; }
  bool empty() const { return empty_; }
  bool failed() const { return failed_; }
  void set_failed() { failed_ = true; }
  template <class F>
  void for_each_vertex(F&& f) const {
    for (int t = 0; t < nt_; ++t) f(Vec3(vx_[t], vy_[t], vz_[t]));
  }

  // Per-plane pyramid volumes (origin apex): face f's polygon fanned from its foot point F_f
  // (stored with the plane). At triangle t = (f, g, h) the neighbour across edge (f -> g) is the
  // previous vertex of face f (counter-clockwise from outside), so 6 V_f += F_f . (V_prev x V_t),
  // each edge of f once. Even and odd triangles add into separate arrays: consecutive triangles
  // (one fan) share planes, and one array would chain every add through a store and a load.
  double volume() {
    double* pa = pv_.data();
    double* pb = pv2_.data();
    const double* fx = fx_.data();
    for (int f = 0; f < np_; ++f) pa[f] = pb[f] = 0;
    const double* X = vx_.data();
    const double* Y = vy_.data();
    const double* Z = vz_.data();
    auto tri = [&](int t, double* pv) {
      const double x = X[t], y = Y[t], z = Z[t];
      for (int c = 0; c < 3; ++c) {
        const int f = tp_[4 * t + c], u = static_cast<int>(tn_[4 * t + c] >> 2);
        const double ux = X[u], uy = Y[u], uz = Z[u];
        const double cx = uy * z - uz * y, cy = uz * x - ux * z, cz = ux * y - uy * x;
        pv[f] += fx[3 * f] * cx + fx[3 * f + 1] * cy + fx[3 * f + 2] * cz;
      }
    };
    int t = 0;
    for (; t + 2 <= nt_; t += 2) {
      tri(t, pa);
      tri(t + 1, pb);
    }
    if (t < nt_) tri(t, pa);
    double vol = 0;
    for (int f = 0; f < np_; ++f) {
      pa[f] += pb[f];
      vol += pa[f];
    }
    return vol / 6.0;
  }
  // After volume(): (label, area) of the faces, area = 3 V_f / distance(f).
  void faces(std::vector<std::pair<int64_t, double>>& out) const {
    out.clear();
    for (int f = 0; f < np_; ++f) {
      if (pv_[f] == 0) continue;
      const double nn = std::sqrt(pnx_[f] * pnx_[f] + pny_[f] * pny_[f] + pnz_[f] * pnz_[f]);
      const double dist = ph_[f] / nn;
      if (!(dist > 0)) continue;
      out.push_back({plab_[f], 3.0 * (pv_[f] / 6.0) / dist});
    }
  }

  // After volume(), without building the list: `present` has bit -label set for every wall
  // label that faces() would list, and nfaces is the face count compute() reports from that
  // list (particle faces of area > amin, plus the wall labels with a face of area > amin).
  void summary(double amin, uint32_t& present, int& nfaces) const {
    uint32_t have = 0, walls = 0;
    int nf = 0;
    for (int f = 0; f < np_; ++f) {
      if (pv_[f] == 0) continue;
      const double nn = std::sqrt(pnx_[f] * pnx_[f] + pny_[f] * pny_[f] + pnz_[f] * pnz_[f]);
      const double dist = ph_[f] / nn;
      if (!(dist > 0)) continue;
      const double area = 3.0 * (pv_[f] / 6.0) / dist;  // the same arithmetic as faces()
      const int64_t lb = plab_[f];
      const bool big = area > amin;
      if (lb >= 0) {
        nf += big ? 1 : 0;
      } else {
        const uint32_t bit = 1u << static_cast<unsigned>(-lb & 31);
        have |= bit;
        walls |= big ? bit : 0u;
      }
    }
    present = have;
    nfaces = nf + __builtin_popcount(walls);
  }

 private:
  void fail() { failed_ = true; }
  void grow(int ct, int cp) {
    ct = std::min(std::max(ct, cap_t_), 16000);  // links keep the triangle in 30 bits; rem_ in 16
    cp = std::min(std::max(cp, cap_p_), 32000);
    if (nt_ + np_ + 4 > ct || np_ + 2 > cp) {  // beyond the 16-bit indices: give up this cell
      failed_ = true;
      return;
    }
    cap_t_ = ct;
    cap_p_ = cp;
    for (auto* v : {&vx_, &vy_, &vz_, &r2_, &s_}) v->resize(ct + 4, 0.0);
    tp_.resize(4 * (ct + 2));
    tn_.resize(4 * (ct + 2));
    rem_.resize(ct + 2);
    bnd_.resize(3 * (ct + 2));
    hole_.resize(ct + 2, 0);
    for (auto* v : {&pnx_, &pny_, &pnz_, &ph_, &pv_, &pv2_}) v->resize(cp + 2, 0.0);
    fx_.resize(3 * (cp + 2));
    plab_.resize(cp + 2);
    pscr_.resize(cp + 2, PlaneScratch{0, 0, 0});
    escr_.resize(3 * (ct + 2));
    mask_.resize(ct / 64 + 2);
  }

  int nt_ = 0, np_ = 0, cap_t_ = 0, cap_p_ = 0;
  std::vector<double> vx_, vy_, vz_, r2_, s_;
  // Per triangle t, four entries from 4 t, so that a link (u << 2) | j is the index of slot j
  // of triangle u; tp_'s fourth entry repeats the first (tp_[sl + 1]: the plane after slot sl).
  std::vector<uint16_t> tp_;  // plane indices
  std::vector<uint32_t> tn_;  // neighbour across edge i: (triangle << 2) | its slot
  std::vector<uint64_t> mask_;               // outside vertices of the current cut
  std::vector<double> pnx_, pny_, pnz_, ph_, pv_, pv2_, fx_;  // fx_: foot point (h / |n|^2) n
  std::vector<int64_t> plab_;
  // Scratch of a cut, as small structures so that each is one pointer (the cut's loops run
  // short of registers): per plane on the boundary (stamped with the cut) the plane after it
  // on the boundary loop and its new triangle; per boundary edge the new vertex, the link to
  // the kept side and the plane the edge starts.
  struct PlaneScratch {
    uint32_t stamp;
    uint16_t next, tri;
  };
  struct EdgeScratch {
    double x, y, z;
    uint32_t link, plane;
  };
  std::vector<PlaneScratch> pscr_;
  std::vector<EdgeScratch> escr_;
  std::vector<uint16_t> rem_;
  std::vector<uint32_t> bnd_;  // boundary slots of the current cut
  std::vector<uint8_t> hole_;
  double eps_ = 0, max_r2_ = 0;
  uint32_t stamp_ = 0;
  bool empty_ = false, failed_ = false;
};

}  // namespace

// ---------------------------------------------------------------------------------------------
// VoronoiCells

namespace {

struct Candidate {
  double d2;
  Vec3 p;
  int64_t j;
};

struct FaceRecord {
  int64_t i;
  int64_t label;
  double area;
};

// Neighbour candidates of one cell (relative positions, squared distances, labels).
// Neighbour candidates of one cell: squared distance, index into the block-sorted positions and
// the run (periodic image shift) it came from; the relative position is recomputed, with the same
// arithmetic, only for the few candidates that are clipped.
constexpr int kRunShift = 40;  // positions index < 2^40
struct CandBuf {
  std::vector<double> d2;
  std::vector<int64_t> m;  // index | run << kRunShift
  std::vector<uint32_t> order;
  std::vector<uint16_t> bkt;
  std::vector<int> cnt;
  std::vector<double> rsx, rsy, rsz;  // image shift of each run
  int n = 0, nrun = 0;
  void reserve(int c0) {
    if (c0 <= static_cast<int>(d2.size())) return;
    const std::size_t c = std::max<std::size_t>(2 * static_cast<std::size_t>(c0), 256);
    d2.resize(c);
    m.resize(c);
    bkt.resize(c);
    order.resize(c);
  }
  int add_run(double x, double y, double z) {
    if (nrun >= static_cast<int>(rsx.size())) {
      const std::size_t c = std::max<std::size_t>(2 * rsx.size(), 64);
      rsx.resize(c);
      rsy.resize(c);
      rsz.resize(c);
    }
    rsx[nrun] = x;
    rsy[nrun] = y;
    rsz[nrun] = z;
    return nrun++;
  }
};

// Per-thread scratch of the fast path.
struct FastScratch {
  FastCell cell;
  CandBuf cb;
  std::vector<int> ax_c[3];
  std::vector<double> ax_g2[3], ax_f2[3], ax_sh[3];
  std::vector<int64_t> rows;  // gather_ball: point range [m0, m1) per row of blocks
};

constexpr double kPi = 3.14159265358979323846;

bool finite3(const Vec3& p) { return std::isfinite(p.x()) && std::isfinite(p.y()) && std::isfinite(p.z()); }

}  // namespace

VoronoiCells::VoronoiCells(VoronoiOptions options) : options_(options) {
  if (!(options_.cylinder_gap > 0) || !std::isfinite(options_.cylinder_gap))
    throw UsageError("voronoi: cylinder_gap must be a positive number");
}

std::size_t VoronoiCells::count(CellStatus s) const {
  return static_cast<std::size_t>(std::count(status_.begin(), status_.end(), s));
}

void VoronoiCells::compute(const Vec3List& positions, const std::vector<double>& radii,
                           const Container& container) {
  const std::size_t n = positions.size();
  if (radii.size() != n)
    throw InputError("", "voronoi: " + std::to_string(n) + " positions but " + std::to_string(radii.size()) +
                             " radii");
  double rsum = 0, rmax = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!finite3(positions[i]))
      throw InputError("", "voronoi: particle " + std::to_string(i) + " has a non-finite position");
    if (!(radii[i] > 0) || !std::isfinite(radii[i]))
      throw InputError("", "voronoi: particle " + std::to_string(i) + " has a non-positive radius");
    rsum += radii[i];
    rmax = std::max(rmax, radii[i]);
  }
  volume_.assign(n, std::numeric_limits<double>::quiet_NaN());
  phi_.assign(n, std::numeric_limits<double>::quiet_NaN());
  faces_.assign(n, 0);
  status_.assign(n, CellStatus::failed);
  nb_offsets_.assign(n + 1, 0);
  nb_labels_.clear();
  nb_areas_.clear();
  cylinder_segments_ = 0;
  top_z_used_ = std::numeric_limits<double>::quiet_NaN();
  if (n == 0) return;
  const double d_mean = 2.0 * rsum / static_cast<double>(n);

  // Domain box, face labels, periodicity.
  Vec3 dlo, dhi;
  std::array<int64_t, 6> labels{};
  std::array<bool, 3> per{false, false, false};
  double cyl_r = 0;
  const bool is_cyl = container.kind == Container::Kind::cylinder;
  const bool is_none = container.kind == Container::Kind::none;
  if (is_cyl) {
    cyl_r = container.cylinder.radius;
    if (!(cyl_r > 0) || !std::isfinite(cyl_r))
      throw InputError("", "voronoi: cylinder radius must be positive");
    double top;
    int64_t top_label;
    if (std::isfinite(options_.top_z)) {
      top = options_.top_z;
      top_label = kFaceLid;
    } else if (std::isfinite(container.cylinder.lid_z)) {
      top = container.cylinder.lid_z;
      top_label = kFaceLid;
    } else {
      top = -std::numeric_limits<double>::infinity();
      for (std::size_t i = 0; i < n; ++i) top = std::max(top, positions[i].z() + radii[i]);
      top_label = kFaceEstimatedTop;
    }
    if (!(top > 0)) throw InputError("", "voronoi: the top plane must lie above the bottom plate z = 0");
    top_z_used_ = top;
    dlo = Vec3(-cyl_r, -cyl_r, 0);
    dhi = Vec3(cyl_r, cyl_r, top);
    labels = {kFaceCylinder, kFaceCylinder, kFaceCylinder, kFaceCylinder, kFaceBottom, top_label};
    const double gap = options_.cylinder_gap * d_mean;
    const double half_angle = std::acos(cyl_r / (cyl_r + gap));
    double segs = std::ceil(kPi / std::max(half_angle, 1e-12) / 1024.0) * 1024.0;
    segs = std::min(segs, 1024.0 * 4096.0);
    cylinder_segments_ = static_cast<int>(segs);
  } else if (container.kind == Container::Kind::box) {
    dlo = container.box.lo;
    dhi = container.box.hi;
    per = container.box.periodic;
    for (int a = 0; a < 3; ++a) {
      if (!(dhi[a] > dlo[a]) || !std::isfinite(dhi[a] - dlo[a]))
        throw InputError("", "voronoi: box hi must exceed lo on every axis");
      labels[2 * a] = labels[2 * a + 1] = per[a] ? kFaceArtificial : kFaceBoxWall;
    }
  } else {
    dlo = dhi = positions[0];
    for (const auto& p : positions) {
      dlo = dlo.cwiseMin(p);
      dhi = dhi.cwiseMax(p);
    }
    dlo.array() -= rmax;
    dhi.array() += rmax;
    labels.fill(kFaceUnknown);
  }
  const Vec3 ext = dhi - dlo;

  // Positions used (periodic axes wrapped) and whether the centre lies inside the container.
  Vec3List pos(positions.begin(), positions.end());
  std::vector<uint8_t> inside(n, 1);
  for (std::size_t i = 0; i < n; ++i) {
    for (int a = 0; a < 3; ++a) {
      if (per[a]) {
        double x = std::fmod(pos[i][a] - dlo[a], ext[a]);
        if (x < 0) x += ext[a];
        if (x >= ext[a]) x = 0;
        pos[i][a] = dlo[a] + x;
      } else if (pos[i][a] < dlo[a] || pos[i][a] > dhi[a]) {
        inside[i] = 0;
      }
    }
    if (is_cyl && std::hypot(pos[i].x(), pos[i].y()) > cyl_r) inside[i] = 0;
  }

  // Block grid: about 3 particles per block, at most ~N blocks (memory linear in N).
  const double vol_dom = ext.x() * ext.y() * ext.z();
  const double hb = std::cbrt(vol_dom * 3.0 / static_cast<double>(n));
  std::array<int, 3> nb{};
  Vec3 hblk;
  for (int a = 0; a < 3; ++a) {
    double cnt = std::floor(ext[a] / hb);
    cnt = std::clamp(cnt, 1.0, 1024.0);
    nb[a] = static_cast<int>(cnt);
    hblk[a] = ext[a] / nb[a];
  }
  const double hmin = hblk.minCoeff();
  const double eps = 1e-10 * std::min(hmin, d_mean);
  const std::size_t nblocks = static_cast<std::size_t>(nb[0]) * nb[1] * nb[2];
  auto block_coord = [&](const Vec3& p, int a) {
    int b = static_cast<int>(std::floor((p[a] - dlo[a]) / hblk[a]));
    return std::clamp(b, 0, nb[a] - 1);
  };
  std::vector<int64_t> bstart(nblocks + 1, 0);
  std::vector<int64_t> pblock(n);
  for (std::size_t i = 0; i < n; ++i) {
    const int64_t b = block_coord(pos[i], 0) + nb[0] * (block_coord(pos[i], 1) + static_cast<int64_t>(nb[1]) *
                                                                               block_coord(pos[i], 2));
    pblock[i] = b;
    ++bstart[b + 1];
  }
  for (std::size_t b = 0; b < nblocks; ++b) bstart[b + 1] += bstart[b];
  Vec3List spos(n);
  std::vector<int64_t> sidx(n);
  {
    std::vector<int64_t> fill(bstart.begin(), bstart.end() - 1);
    for (std::size_t i = 0; i < n; ++i) {
      const int64_t q = fill[pblock[i]]++;
      spos[q] = pos[i];
      sidx[q] = static_cast<int64_t>(i);
    }
  }
  // The same positions as structure of arrays (padded by one) for the vectorised distances.
  std::vector<double> sx(n + 1, 0.0), sy(n + 1, 0.0), sz(n + 1, 0.0);
  for (std::size_t q = 0; q < n; ++q) {
    sx[q] = spos[q].x();
    sy[q] = spos[q].y();
    sz[q] = spos[q].z();
  }

  const int nseg = cylinder_segments_;
  const double dphi = nseg > 0 ? 2.0 * kPi / nseg : 0.0;
  const int coarse_step = nseg / 1024;
  const bool store = options_.store_neighbours;
  const int nthreads = options_.threads > 0 ? options_.threads : omp_get_max_threads();
  std::vector<std::vector<FaceRecord>> records(store ? nthreads : 0);

  // Clip by candidates nearest first: the nearest ~20 in order, then the rest filtered by the
  // shrunken cell before sorting (most fail the 2 R_max test). Returns false to stop.
  auto clip_sorted = [&](auto& cell, std::vector<Candidate>& cands) {
    auto by_d2 = [](const Candidate& a, const Candidate& b) { return a.d2 < b.d2; };
    std::size_t head = cands.size();
    if (head > 24) {
      head = 20;
      std::nth_element(cands.begin(), cands.begin() + head, cands.end(), by_d2);
    }
    std::sort(cands.begin(), cands.begin() + head, by_d2);
    for (int phase = 0; phase < 2; ++phase) {
      std::size_t b0 = 0, b1 = head;
      if (phase == 1) {
        const double l2 = 4.0 * cell.max_radius2();
        std::size_t w = head;
        for (std::size_t m = head; m < cands.size(); ++m)
          if (cands[m].d2 < l2) cands[w++] = cands[m];
        std::sort(cands.begin() + head, cands.begin() + w, by_d2);
        b0 = head;
        b1 = w;
      }
      for (std::size_t m = b0; m < b1; ++m) {
        const Candidate& c = cands[m];
        if (c.d2 >= 4.0 * cell.max_radius2()) {
          if (phase == 1) return false;
          break;
        }
        if (c.d2 == 0) {  // coincident particles: no bisector
          cell.clip(Vec3(1, 0, 0), -1.0, kFaceArtificial);
          return false;
        }
        cell.clip(c.p, 0.5 * c.d2, c.j);
        if (cell.empty() || cell.failed()) return false;
      }
    }
    return true;
  };

  // Cylindrical wall: tangent planes of the N-gon where the cell leaves the circle (a coarse
  // pass with every (N/1024)-th plane, then the planes in between where still needed).
  auto clip_walls = [&](auto& cell, const Vec3& x) {
    if (cell.empty() || cell.failed()) return;
    {
      const double theta_ref = std::atan2(x.y(), x.x());
      auto pass = [&](int step) {
        double amin = std::numeric_limits<double>::infinity(), amax = -amin;
        cell.for_each_vertex([&](const Vec3& v) {
          const Vec3 pv = v + x;
          const double rho = std::hypot(pv.x(), pv.y());
          if (rho <= cyl_r + eps) return;
          const double beta = std::acos(cyl_r / rho);
          const double th = std::remainder(std::atan2(pv.y(), pv.x()) - theta_ref, 2.0 * kPi);
          amin = std::min(amin, th - beta);
          amax = std::max(amax, th + beta);
        });
        if (!(amax >= amin)) return;
        const double st = step * dphi;
        int64_t k0, k1;
        if (amax - amin > kPi) {
          k0 = 0;
          k1 = nseg / step - 1;
        } else {
          k0 = static_cast<int64_t>(std::ceil((theta_ref + amin) / st));
          k1 = static_cast<int64_t>(std::floor((theta_ref + amax) / st));
        }
        for (int64_t kk = k0; kk <= k1; ++kk) {
          if (step == 1 && coarse_step > 0 && kk % coarse_step == 0) continue;  // done in the coarse pass
          const double ph = kk * st;
          const Vec3 nrm(std::cos(ph), std::sin(ph), 0.0);
          cell.clip(nrm, cyl_r - nrm.dot(x), kFaceCylinder);
          if (cell.empty() || cell.failed()) return;
        }
      };
      pass(coarse_step);
      if (!cell.empty() && !cell.failed()) pass(1);
    }
  };

  // Builds cell q into the face-list ConvexCell by shells of blocks (the robust path: Kind::none,
  // face_clipper, and the cells the FastCell gives up on). Sets cut_unknown when a cut by the
  // unknown boundary (Kind::none) was established early.
  auto build = [&](auto& cell, int64_t q, bool& cut_unknown) {
    const Vec3 x = spos[q];
    Vec3 lo = dlo - x, hi = dhi - x;
    for (int a = 0; a < 3; ++a)
      if (per[a]) {
        lo[a] = -ext[a];
        hi[a] = ext[a];
      }
    cell.init_box(lo, hi, labels, eps);
    int bc[3];
    for (int a = 0; a < 3; ++a) bc[a] = block_coord(x, a);
    cut_unknown = false;
    int reach = 0;  // largest shell that still meets the grid (non-periodic axes)
    for (int a = 0; a < 3; ++a) reach = std::max(reach, std::max(bc[a], nb[a] - 1 - bc[a]));
    thread_local std::vector<Candidate> cands;
    for (int k = 0;; ++k) {
      const double lim2 = 4.0 * cell.max_radius2();
      cands.clear();
      int lo_o[3], hi_o[3];
      for (int a = 0; a < 3; ++a) {
        lo_o[a] = per[a] ? -k : std::max(-k, -bc[a]);
        hi_o[a] = per[a] ? k : std::min(k, nb[a] - 1 - bc[a]);
      }
      for (int dz = lo_o[2]; dz <= hi_o[2]; ++dz)
        for (int dy = lo_o[1]; dy <= hi_o[1]; ++dy) {
          const bool face_yz = std::abs(dz) == k || std::abs(dy) == k;
          for (int dx = lo_o[0]; dx <= hi_o[0]; ++dx) {
            if (!face_yz && std::abs(dx) != k) {
              if (dx < k) dx = k - 1;  // interior of the shell: jump to the far side
              continue;
            }
            const int off[3] = {dx, dy, dz};
            int cb[3];
            Vec3 shift = Vec3::Zero();
            double bd2 = 0;
            for (int a = 0; a < 3; ++a) {
              int c = bc[a] + off[a];
              if (per[a]) {
                const int w = (c >= 0) ? c / nb[a] : -((-c + nb[a] - 1) / nb[a]);
                c -= w * nb[a];
                shift[a] = w * ext[a];
              }
              cb[a] = c;
              const double blo = dlo[a] + c * hblk[a] + shift[a];
              const double bhi = blo + hblk[a];
              const double g = std::max({0.0, blo - x[a], x[a] - bhi});
              bd2 += g * g;
            }
            if (bd2 >= lim2) continue;
            const int64_t b = cb[0] + nb[0] * (cb[1] + static_cast<int64_t>(nb[1]) * cb[2]);
            const bool self_image = shift.isZero();
            for (int64_t m = bstart[b]; m < bstart[b + 1]; ++m) {
              if (m == q && self_image) continue;
              const Vec3 p = spos[m] + shift - x;
              const double d2 = p.squaredNorm();
              if (d2 < lim2) cands.push_back({d2, p, sidx[m]});
            }
          }
        }
      clip_sorted(cell, cands);
      if (cell.empty() || cell.failed()) break;
      const double covered = k * hmin;
      if (covered * covered >= 4.0 * cell.max_radius2()) break;
      if (!per[0] && !per[1] && !per[2] && k >= reach) break;
      if constexpr (std::is_same_v<std::decay_t<decltype(cell)>, ConvexCell>) {
        if (is_none) {
          // Within covered/2 of the centre the current cell is final: an unknown face there stays.
          for (int f = 0; f < cell.num_faces(); ++f)
            if (cell.face_label(f) == kFaceUnknown && cell.face_distance(f) <= 0.5 * covered) {
              cut_unknown = true;
              break;
            }
          if (cut_unknown) break;
        }
      }
      if (k > 100000) {
        cell.clip(Vec3(1, 0, 0), -1.0, kFaceArtificial);
        break;
      }
    }
    if (is_cyl && !cut_unknown) clip_walls(cell, x);
  };

  // ---- Fast path: FastCell, candidates by squared distance in two stages.
  // Stage 1: every point within r_1 = kStage1 * (mean spacing) (about 30 points), sorted, nearest
  // first; each bisector is skipped once the candidate lies beyond 2 R_max (R_max = largest vertex
  // distance of the current cell: its bisector cannot reach the cell), which ends the list.
  // Cylinder walls next. Stage 2 (cells still larger than r_1 / 2: walls, sparse regions):
  // the points with r_1 <= d < 2 R_max, in shells of doubling radius. The cell only shrinks, so
  // once the shells reach 2 R_max every point whose bisector can cut it has been applied.
  constexpr double kStage1 = 1.9;
  const double spacing = std::cbrt(vol_dom / static_cast<double>(n));
  const double stage1_r2 = kStage1 * kStage1 * spacing * spacing;
  // Without periodic axes: the points with lo2 <= d^2 < hi2 from x (q itself too if lo2 = 0)
  // to S.cb.
  // Per row of blocks (y, z) the x range is the chord of the ball at the row's nearest point,
  // so no per-block tests; the radius margin keeps every block the per-point test needs.
  auto gather_ball = [&](FastScratch& S, const Vec3& x, int64_t q, double lo2, double hi2) {
    CandBuf& cb = S.cb;
    cb.n = 0;
    cb.nrun = 0;
    cb.add_run(0.0, 0.0, 0.0);
    const double L = std::sqrt(hi2);
    const double hi2m = hi2 * (1 + 1e-12);
    int r0[3], r1[3];
    for (int a = 0; a < 3; ++a) {
      const double f0 = std::floor((x[a] - L - dlo[a]) / hblk[a]), f1 = std::floor((x[a] + L - dlo[a]) / hblk[a]);
      r0[a] = static_cast<int>(std::clamp(f0, 0.0, static_cast<double>(nb[a] - 1)));
      r1[a] = static_cast<int>(std::clamp(f1, 0.0, static_cast<double>(nb[a] - 1)));
    }
    for (int a = 1; a < 3; ++a) {
      const std::size_t m = static_cast<std::size_t>(r1[a] - r0[a] + 1);
      if (S.ax_g2[a].size() < m) S.ax_g2[a].resize(m);
      for (int i = r0[a]; i <= r1[a]; ++i) {
        const double blo = dlo[a] + i * hblk[a], bhi = blo + hblk[a];
        const double g = std::max({0.0, blo - x[a], x[a] - bhi});
        S.ax_g2[a][static_cast<std::size_t>(i - r0[a])] = g * g;
      }
    }
    const double x0 = x.x(), y0 = x.y(), z0 = x.z();
    const double inv_hx = 1.0 / hblk[0], ox = x0 - dlo[0];
    // Two passes: first the point range of every row of blocks, then the points. A row's range
    // is at the end of a long chain (square root, floor, conversion, two loads), and the exit
    // of its point loop (2-3 pairs) is often mispredicted: in one pass that miss would only be
    // found at the end of the chain, after ~50 cycles; here the ranges are ready by then.
    const std::size_t maxrows = static_cast<std::size_t>(r1[1] - r0[1] + 1) * static_cast<std::size_t>(r1[2] - r0[2] + 1);
    if (S.rows.size() < 2 * maxrows) S.rows.resize(2 * maxrows);
    int64_t* __restrict rows = S.rows.data();
    int nr = 0;
    int64_t total = 0;
    for (int iz = r0[2]; iz <= r1[2]; ++iz) {
      const double gz = S.ax_g2[2][static_cast<std::size_t>(iz - r0[2])];
      if (gz >= hi2m) continue;
      for (int iy = r0[1]; iy <= r1[1]; ++iy) {
        const double gyz = gz + S.ax_g2[1][static_cast<std::size_t>(iy - r0[1])];
        // Blocks whose x gap to the centre is below the half chord w (a relative 1e-12 wider
        // than needed: far more than the rounding of the block coordinates). A row the ball
        // misses (gyz >= hi2m) gets an empty range, without a branch.
        const double w2 = hi2m - gyz;
#ifdef __SSE2__
        const double w = std::sqrt(_mm_cvtsd_f64(_mm_max_sd(_mm_set_sd(w2), _mm_setzero_pd())));
#else
        const double w = std::sqrt(std::max(w2, 0.0));
#endif
        const int ix0 = std::max(r0[0], static_cast<int>(std::floor((ox - w) * inv_hx)));
        const int ix1 = std::min(r1[0], static_cast<int>(std::floor((ox + w) * inv_hx)));
        // ix0 <= ix1 + 1 (x lies in [r0, r1]; ix0 = ix1 + 1 only for x at the upper face and w ~ 0),
        // so the range [m0, m1) below is empty there, never inverted.
        const int64_t brow = nb[0] * (iy + static_cast<int64_t>(nb[1]) * iz);
        const int64_t m0 = bstart[brow + ix0];
        const int64_t m1 = w2 > 0 ? bstart[brow + ix1 + 1] : m0;
        rows[2 * nr] = m0;
        rows[2 * nr + 1] = m1;
        nr += static_cast<int>(m1 > m0);
        total += m1 - m0;
      }
    }
    cb.reserve(static_cast<int>(total) + 2);
    double* __restrict d2v = cb.d2.data();
    int64_t* __restrict mv = cb.m.data();
    int cn = 0;
    // Branch free: every point is written at cn, which advances for the points kept. The
    // particle itself is kept too (d2 = 0, first in the sorted list): clip_list skips it, which
    // costs less than a test per point here.
    auto put = [&](int64_t m, double d2, int in) {
      d2v[cn] = d2;
      mv[cn] = m;
      cn += in;
    };
    // shell: also drop the points with d^2 < lo2 (a separate copy, so stage 1 pays no test).
    auto scan = [&](auto shell) {
      for (int r = 0; r < nr; ++r) {
        int64_t m = rows[2 * r];
        const int64_t m1 = rows[2 * r + 1];
#ifdef __SSE2__
        const __m128d X0 = _mm_set1_pd(x0), Y0 = _mm_set1_pd(y0), Z0 = _mm_set1_pd(z0);
        const __m128d HI = _mm_set1_pd(hi2), LO = _mm_set1_pd(lo2);
        // Pairs up to m1 rounded up (sx, sy, sz are padded by one); the lane past m1 is masked.
        for (; m < m1; m += 2) {
          const __m128d px = _mm_sub_pd(_mm_loadu_pd(&sx[m]), X0);
          const __m128d py = _mm_sub_pd(_mm_loadu_pd(&sy[m]), Y0);
          const __m128d pz = _mm_sub_pd(_mm_loadu_pd(&sz[m]), Z0);
          const __m128d d2 = _mm_add_pd(_mm_add_pd(_mm_mul_pd(px, px), _mm_mul_pd(py, py)), _mm_mul_pd(pz, pz));
          __m128d keep = _mm_cmplt_pd(d2, HI);
          if constexpr (decltype(shell)::value) keep = _mm_and_pd(keep, _mm_cmpge_pd(d2, LO));
          const int msk = _mm_movemask_pd(keep);
          put(m, _mm_cvtsd_f64(d2), msk & 1);
          put(m + 1, _mm_cvtsd_f64(_mm_unpackhi_pd(d2, d2)), (msk >> 1) & static_cast<int>(m + 1 < m1));
        }
#endif
        for (; m < m1; ++m) {
          const double px = sx[m] - x0, py = sy[m] - y0, pz = sz[m] - z0;
          const double d2 = px * px + py * py + pz * pz;
          put(m, d2, static_cast<int>(d2 < hi2) & static_cast<int>(!decltype(shell)::value || d2 >= lo2));
        }
      }
    };
    if (lo2 > 0)
      scan(std::true_type{});
    else
      scan(std::false_type{});
    cb.n = cn;
  };
  // Adds the points (and periodic images) with lo2 <= d^2 < hi2 from x to S.cb.
  auto gather_range = [&](FastScratch& S, const Vec3& x, int64_t q, double lo2, double hi2) {
    CandBuf& cb = S.cb;
    cb.n = 0;
    cb.nrun = 0;
    const double L = std::sqrt(hi2);
    int64_t r0[3], r1[3];
    for (int a = 0; a < 3; ++a) {
      double f0 = std::floor((x[a] - L - dlo[a]) / hblk[a]), f1 = std::floor((x[a] + L - dlo[a]) / hblk[a]);
      if (!per[a]) {
        f0 = std::max(f0, 0.0);
        f1 = std::min(f1, static_cast<double>(nb[a] - 1));
      } else {
        // A few periods at most: the cell lies within +-ext of its centre, so 2 R_max <= 2 sqrt(3) ext.
        f0 = std::max(f0, -6.0 * nb[a]);
        f1 = std::min(f1, 7.0 * nb[a]);
      }
      r0[a] = static_cast<int64_t>(f0);
      r1[a] = static_cast<int64_t>(f1);
      const std::size_t m = r1[a] >= r0[a] ? static_cast<std::size_t>(r1[a] - r0[a] + 1) : 0;
      if (S.ax_c[a].size() < m) {
        S.ax_c[a].resize(m);
        S.ax_g2[a].resize(m);
        S.ax_f2[a].resize(m);
        S.ax_sh[a].resize(m);
      }
      for (int64_t i = r0[a]; i <= r1[a]; ++i) {
        const std::size_t k = static_cast<std::size_t>(i - r0[a]);
        int64_t c = i, w = 0;
        if (per[a]) {
          w = (c >= 0) ? c / nb[a] : -((-c + nb[a] - 1) / nb[a]);
          c -= w * nb[a];
        }
        const double sh = w * ext[a];
        const double blo = dlo[a] + c * hblk[a] + sh, bhi = blo + hblk[a];
        const double g = std::max({0.0, blo - x[a], x[a] - bhi});
        const double f = std::max(std::abs(blo - x[a]), std::abs(bhi - x[a]));
        S.ax_c[a][k] = static_cast<int>(c);
        S.ax_sh[a][k] = sh;
        S.ax_g2[a][k] = g * g;
        S.ax_f2[a][k] = f * f;
      }
    }
    // Block tests with a relative margin, so that rounding can never drop a point that the
    // exact per-point test (the same arithmetic in both stages) would keep.
    const double hi2m = hi2 * (1 + 1e-12), lo2m = lo2 * (1 - 1e-12);
    const double x0 = x.x(), y0 = x.y(), z0 = x.z();
    for (int64_t iz = r0[2]; iz <= r1[2]; ++iz) {
      const std::size_t kz = static_cast<std::size_t>(iz - r0[2]);
      const double gz = S.ax_g2[2][kz];
      if (gz >= hi2m) continue;
      for (int64_t iy = r0[1]; iy <= r1[1]; ++iy) {
        const std::size_t ky = static_cast<std::size_t>(iy - r0[1]);
        const double gyz = gz + S.ax_g2[1][ky];
        if (gyz >= hi2m) continue;
        const double fyz = S.ax_f2[1][ky] + S.ax_f2[2][kz];
        const int64_t brow = nb[0] * (S.ax_c[1][ky] + static_cast<int64_t>(nb[1]) * S.ax_c[2][kz]);
        const double shy = S.ax_sh[1][ky], shz = S.ax_sh[2][kz];
        // Runs of consecutive blocks along x (contiguous in memory, one image shift).
        int64_t ix = r0[0];
        // A full ball on a non-periodic x axis: the blocks passing the test form one interval
        // (the gap to the blocks first shrinks, then grows), so trim it from both ends.
        const bool one_run = !per[0] && !(lo2 > 0);
        int64_t rx1 = r1[0];
        if (one_run) {
          const double* g2x = S.ax_g2[0].data() - r0[0];
          while (ix <= rx1 && gyz + g2x[ix] >= hi2m) ++ix;
          while (rx1 > ix && gyz + g2x[rx1] >= hi2m) --rx1;
        }
        while (ix <= rx1) {
          std::size_t kx = static_cast<std::size_t>(ix - r0[0]);
          int64_t ie;
          if (one_run) {
            ie = rx1 + 1;
          } else {
            if (gyz + S.ax_g2[0][kx] >= hi2m || (lo2 > 0 && S.ax_f2[0][kx] + fyz < lo2m)) {
              ++ix;
              continue;
            }
            const double shx0 = S.ax_sh[0][kx];
            ie = ix + 1;
            for (; ie <= rx1; ++ie) {
              const std::size_t ke = static_cast<std::size_t>(ie - r0[0]);
              if (S.ax_sh[0][ke] != shx0 || gyz + S.ax_g2[0][ke] >= hi2m ||
                  (lo2 > 0 && S.ax_f2[0][ke] + fyz < lo2m))
                break;
            }
          }
          const double shx = S.ax_sh[0][kx];
          const int64_t m0 = bstart[brow + S.ax_c[0][kx]];
          const int64_t m1 = bstart[brow + S.ax_c[0][static_cast<std::size_t>(ie - 1 - r0[0])] + 1];
          ix = ie;
          if (m0 == m1) continue;
          const bool self_image = shx == 0 && shy == 0 && shz == 0;
          cb.reserve(cb.n + static_cast<int>(m1 - m0) + 2);
          const int run = cb.add_run(shx, shy, shz);
          int cn = cb.n;
          double* __restrict d2v = cb.d2.data();
          int64_t* __restrict mv = cb.m.data();
          const int64_t rbits = static_cast<int64_t>(run) << kRunShift;
          // Branch-free compaction: every point is written at cn, which advances only for the
          // points kept (in range, and not the particle itself), so no data-dependent branch.
          const int64_t qs = self_image ? q : -1;
          auto put = [&](int64_t m, double d2, int in) {
            d2v[cn] = d2;
            mv[cn] = m | rbits;
            cn += in & static_cast<int>(m != qs);
          };
          int64_t m = m0;
#ifdef __SSE2__
          {
            const __m128d SX = _mm_set1_pd(shx), SY = _mm_set1_pd(shy), SZ = _mm_set1_pd(shz);
            const __m128d X0 = _mm_set1_pd(x0), Y0 = _mm_set1_pd(y0), Z0 = _mm_set1_pd(z0);
            const __m128d HI = _mm_set1_pd(hi2), LO = _mm_set1_pd(lo2);
            // Pairs up to m1 rounded up (sx, sy, sz are padded by one): the lane past m1 is
            // masked off, and there is no scalar tail loop with its unpredictable exit.
            for (; m < m1; m += 2) {
              const __m128d px = _mm_sub_pd(_mm_add_pd(_mm_loadu_pd(&sx[m]), SX), X0);
              const __m128d py = _mm_sub_pd(_mm_add_pd(_mm_loadu_pd(&sy[m]), SY), Y0);
              const __m128d pz = _mm_sub_pd(_mm_add_pd(_mm_loadu_pd(&sz[m]), SZ), Z0);
              const __m128d d2 =
                  _mm_add_pd(_mm_add_pd(_mm_mul_pd(px, px), _mm_mul_pd(py, py)), _mm_mul_pd(pz, pz));
              const int msk = _mm_movemask_pd(_mm_and_pd(_mm_cmplt_pd(d2, HI), _mm_cmpge_pd(d2, LO)));
              put(m, _mm_cvtsd_f64(d2), msk & 1);
              put(m + 1, _mm_cvtsd_f64(_mm_unpackhi_pd(d2, d2)), (msk >> 1) & static_cast<int>(m + 1 < m1));
            }
          }
#endif
          for (; m < m1; ++m) {
            const double px = (sx[m] + shx) - x0, py = (sy[m] + shy) - y0, pz = (sz[m] + shz) - z0;
            const double d2 = px * px + py * py + pz * pz;
            put(m, d2, static_cast<int>(d2 < hi2) & static_cast<int>(d2 >= lo2));
          }
          cb.n = cn;
        }
      }
    }
  };
  // Clips S.cell by the candidates in S.cb, nearest first, until one lies beyond 2 R_max.
  auto clip_list = [&](FastScratch& S, const Vec3& x, int64_t q, double lim2) {
    CandBuf& cb = S.cb;
    FastCell& cell = S.cell;
    const int nc = cb.n;
    if (nc == 0 || cell.empty() || cell.failed()) return;
    uint32_t* order = cb.order.data();
    // Nearest first, by a counting sort on buckets of d^2 in [0, lim2) (32, or about one per
    // candidate for long lists; the order inside a bucket does not matter). A candidate beyond
    // 2 R_max is skipped; the list ends once a bucket's lower edge (with a margin for rounding)
    // reaches 4 R_max^2, as every later candidate is at least as far.
    const int nbk = std::clamp(nc, 32, 4096);
    if (cb.cnt.size() < static_cast<std::size_t>(nbk + 1)) cb.cnt.resize(nbk + 1);
    int* cnt = cb.cnt.data();
    std::fill(cnt, cnt + nbk + 1, 0);
    const double inv = nbk / lim2;
    uint16_t* bkt = cb.bkt.data();
    for (int k = 0; k < nc; ++k) {
      const int bk = std::min(nbk - 1, static_cast<int>(cb.d2[k] * inv));
      bkt[k] = static_cast<uint16_t>(bk);
      ++cnt[bk + 1];
    }
    // Exclusive prefix sums with the running total in a register (cnt[b + 1] += cnt[b] would
    // chain every step through a store and a load).
    for (int b = 0, run = 0; b < nbk; ++b) {
      const int c = cnt[b + 1];
      cnt[b] = run;
      run += c;
    }
    for (int k = 0; k < nc; ++k) order[cnt[bkt[k]]++] = static_cast<uint32_t>(k);
    const double edge = (1 - 1e-12) * lim2 / nbk;
    const bool no_shift = !per[0] && !per[1] && !per[2];  // every run has a zero shift
    for (int r = 0; r < nc; ++r) {
      const int k = static_cast<int>(order[r]);
      const double lim = 4.0 * cell.max_radius2();
      if (bkt[k] * edge >= lim) break;
      const double d2 = cb.d2[k];
      if (d2 >= lim) continue;
      // The same arithmetic as in the gathering, so d2 belongs to exactly this vector (without
      // image shifts: (s + 0) - x0 = s - x0).
      const int64_t m = cb.m[k] & ((int64_t{1} << kRunShift) - 1);
      if (d2 == 0) {
        if (m == q) continue;  // the particle itself (an image of it has d2 > 0)
        cell.set_failed();     // coincident particles: no bisector
        return;
      }
      double px, py, pz;
      if (no_shift) {
        px = sx[m] - x.x();
        py = sy[m] - x.y();
        pz = sz[m] - x.z();
      } else {
        const int rn = static_cast<int>(cb.m[k] >> kRunShift);
        px = (sx[m] + cb.rsx[rn]) - x.x();
        py = (sy[m] + cb.rsy[rn]) - x.y();
        pz = (sz[m] + cb.rsz[rn]) - x.z();
      }
      cell.clip(px, py, pz, 0.5 * d2, eps * std::sqrt(d2), sidx[m]);
      if (cell.empty() || cell.failed()) return;
    }
  };
  auto build_fast = [&](FastScratch& S, int64_t q) {
    const Vec3 x = spos[q];
    Vec3 lo = dlo - x, hi = dhi - x;
    for (int a = 0; a < 3; ++a)
      if (per[a]) {
        lo[a] = -ext[a];
        hi[a] = ext[a];
      }
    FastCell& cell = S.cell;
    cell.init_box(lo, hi, labels, eps);
    const double r2c = std::min(stage1_r2, 4.0 * cell.max_radius2());
    if (!per[0] && !per[1] && !per[2])
      gather_ball(S, x, q, 0.0, r2c);
    else
      gather_range(S, x, q, 0.0, r2c);
    clip_list(S, x, q, r2c);
    if (cell.empty() || cell.failed()) return;
    if (is_cyl && std::hypot(x.x(), x.y()) + std::sqrt(cell.max_radius2()) > cyl_r) clip_walls(cell, x);
    if (cell.empty() || cell.failed()) return;
    // Stage 2 in shells of doubling radius, so that a cell left open by stage 1 (a sparse
    // region) shrinks before farther points are gathered.
    double lo2 = r2c;
    while (!cell.empty() && !cell.failed() && 4.0 * cell.max_radius2() > lo2) {
      const double hi2 = std::min(4.0 * cell.max_radius2(), 4.0 * lo2);
      if (!per[0] && !per[1] && !per[2])
        gather_ball(S, x, q, lo2, hi2);  // the chord ranges of the outer ball; the inner one is <= 1/8 of it
      else
        gather_range(S, x, q, lo2, hi2);
      clip_list(S, x, q, hi2);
      lo2 = hi2;
    }
  };

  std::size_t fallbacks = 0;
#pragma omp parallel num_threads(nthreads) reduction(+ : fallbacks)
  {
    ConvexCell robust;
    FastScratch fs;
    FastCell& fast = fs.cell;
    std::vector<std::pair<int64_t, double>> flist;
    std::vector<std::pair<int64_t, double>> walls;
    const int tid = omp_get_thread_num();
#pragma omp for schedule(dynamic, 64)
    for (int64_t q = 0; q < static_cast<int64_t>(n); ++q) {
      const int64_t i = sidx[q];
      if (!inside[i]) continue;  // status stays failed
      bool cut_unknown = false, bad = true;
      double v = 0;
      const double amin = 1e-14 * d_mean * d_mean;  // faces of smaller area are not counted
      // Fast path without stored face lists: status and face count straight from the cell.
      bool summarised = false;
      uint32_t wall_bits = 0;
      int nfaces_fast = 0;
      if (!is_none && !options_.face_clipper) {
        build_fast(fs, q);
        if (!fast.failed() && !fast.empty()) {
          v = fast.volume();
          if (store) {
            fast.faces(flist);
          } else {
            fast.summary(amin, wall_bits, nfaces_fast);
            summarised = true;
          }
          bad = false;
        }
      }
      if (bad) {
        if (!is_none && !options_.face_clipper) ++fallbacks;
        build(robust, q, cut_unknown);
        bad = robust.failed() || robust.empty();
        if (!bad && !cut_unknown) {
          v = robust.volume();
          robust.faces(flist);
        }
      }
      CellStatus st = CellStatus::ok;
      if (cut_unknown) {
        st = CellStatus::cut_unknown;
      } else if (bad) {
        st = CellStatus::failed;
      } else if (summarised) {
        auto has = [&](int64_t lb) { return (wall_bits >> static_cast<unsigned>(-lb & 31)) & 1u; };
        if (has(kFaceUnknown)) st = std::max(st, CellStatus::cut_unknown);
        if (has(kFaceArtificial)) st = CellStatus::failed;
        if (has(kFaceEstimatedTop)) st = std::max(st, CellStatus::estimated_boundary);
      } else {
        for (const auto& fl : flist) {
          if (fl.first == kFaceUnknown) st = std::max(st, CellStatus::cut_unknown);
          if (fl.first == kFaceArtificial) st = CellStatus::failed;
          if (fl.first == kFaceEstimatedTop) st = std::max(st, CellStatus::estimated_boundary);
        }
      }
      if (st == CellStatus::ok || st == CellStatus::estimated_boundary) {
        if (v > 0 && std::isfinite(v)) {
          volume_[i] = v;
          phi_[i] = (4.0 / 3.0) * kPi * radii[i] * radii[i] * radii[i] / v;
        } else {
          st = CellStatus::failed;
        }
      }
      status_[i] = st;
      if (summarised && (st == CellStatus::ok || st == CellStatus::estimated_boundary)) {
        faces_[i] = nfaces_fast;
      } else if (st == CellStatus::ok || st == CellStatus::estimated_boundary) {
        // Faces: particle faces of non-zero area, walls merged per label.
        walls.clear();
        int nfaces = 0;
        for (const auto& fl : flist) {
          const double ar = fl.second;
          if (!(ar > amin)) continue;
          const int64_t lb = fl.first;
          if (lb >= 0) {
            ++nfaces;
            if (store) records[tid].push_back({i, lb, ar});
          } else {
            auto it = std::find_if(walls.begin(), walls.end(), [&](const auto& w) { return w.first == lb; });
            if (it == walls.end())
              walls.push_back({lb, ar});
            else
              it->second += ar;
          }
        }
        nfaces += static_cast<int>(walls.size());
        if (store)
          for (const auto& w : walls) records[tid].push_back({i, w.first, w.second});
        faces_[i] = nfaces;
      }
    }
  }
  fallbacks_ = fallbacks;
  if (store) {
    for (const auto& rv : records)
      for (const auto& r : rv) ++nb_offsets_[r.i + 1];
    for (std::size_t i = 0; i < n; ++i) nb_offsets_[i + 1] += nb_offsets_[i];
    nb_labels_.resize(nb_offsets_[n]);
    nb_areas_.resize(nb_offsets_[n]);
    std::vector<int64_t> fill(nb_offsets_.begin(), nb_offsets_.end() - 1);
    for (const auto& rv : records)
      for (const auto& r : rv) {
        const int64_t k = fill[r.i]++;
        nb_labels_[k] = r.label;
        nb_areas_[k] = r.area;
      }
  }
}

}  // namespace gx::ana
