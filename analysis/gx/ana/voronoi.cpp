#include "gx/ana/voronoi.hpp"

#include <Eigen/Geometry>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <type_traits>

#include "gx/errors.hpp"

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
// DualCell: the fast clipper. The cell is stored by its dual: planes, and one triangle (three
// plane indices, counter-clockwise seen from outside) per polyhedron vertex, with the three
// neighbouring triangles across its edges. A cut removes the triangles whose vertex is strictly
// outside, walks the boundary of the removed patch and fans it to the new plane: the work is
// local apart from one dot product per vertex. A vertex where more than three faces meet
// (lattices) is several triangles at one point, so degenerate cells need no special case.
// Any inconsistency (the removed patch is not a disk) reports failed(); the caller then redoes
// the cell with the face-list ConvexCell.
namespace {

constexpr int kNext3[3] = {1, 2, 0};

class DualCell {
 public:
  void init_box(const Vec3& lo, const Vec3& hi, const std::array<int64_t, 6>& labels, double eps) {
    eps_ = eps;
    empty_ = failed_ = false;
    planes_.clear();
    // Planes -x +x -y +y -z +z as n.x <= h.
    for (int a = 0; a < 3; ++a) {
      Vec3 n = Vec3::Zero();
      n[a] = -1;
      planes_.push_back({n, -lo[a], labels[2 * a]});
      n[a] = 1;
      planes_.push_back({n, hi[a], labels[2 * a + 1]});
    }
    tris_.clear();
    free_.clear();
    // The cube's 8 vertex triangles and their neighbours, built once.
    struct Table {
      int p[8][3];
      int nb[8][3];
      Table() {
        for (int k = 0; k < 8; ++k) {
          const int px = (k & 1) ? 1 : 0, py = (k & 2) ? 3 : 2, pz = (k & 4) ? 5 : 4;
          // Counter-clockwise seen from outside: det(n_a, n_b, n_c) > 0 for the axis normals.
          const int sgn = ((k & 1) ? 1 : -1) * ((k & 2) ? 1 : -1) * ((k & 4) ? 1 : -1);
          p[k][0] = px;
          p[k][1] = sgn > 0 ? py : pz;
          p[k][2] = sgn > 0 ? pz : py;
        }
        for (int t = 0; t < 8; ++t)
          for (int i = 0; i < 3; ++i) {
            const int a = p[t][i], b = p[t][(i + 1) % 3];
            for (int u = 0; u < 8; ++u)
              for (int j = 0; j < 3; ++j)
                if (p[u][j] == b && p[u][(j + 1) % 3] == a) nb[t][i] = u;
          }
      }
    };
    static const Table table;
    tris_.resize(8);
    for (int k = 0; k < 8; ++k) {
      Tri& t = tris_[k];
      t.v = Vec3((k & 1) ? hi.x() : lo.x(), (k & 2) ? hi.y() : lo.y(), (k & 4) ? hi.z() : lo.z());
      for (int i = 0; i < 3; ++i) {
        t.p[i] = table.p[k][i];
        t.nb[i] = table.nb[k][i];
      }
      t.s = 0;
      t.rm = -1;
      t.alive = true;
    }
    update_radius();
  }

  bool clip(const Vec3& n, double h, int64_t label) {
    if (empty_ || failed_) return false;
    const double e = eps_ * n.norm();
    // Cheap rejection: the plane misses the vertices' bounding box.
    double bound = -h;
    for (int a = 0; a < 3; ++a) bound += std::max(n[a] * bmin_[a], n[a] * bmax_[a]);
    if (bound <= e) return false;
    // One pass: signed distances and the removed set. Most planes that get here do cut.
    ++stamp_;
    removed_.clear();
    bool any_kept = false;
    double removed_r2 = 0;  // largest |v|^2 among removed vertices
    const int nt = static_cast<int>(tris_.size());
    for (int t = 0; t < nt; ++t) {
      Tri& tr = tris_[t];
      if (!tr.alive) continue;
      tr.s = n.x() * tr.v.x() + n.y() * tr.v.y() + n.z() * tr.v.z() - h;
      if (tr.s > e) {
        tr.rm = stamp_;
        removed_.push_back(t);
        removed_r2 = std::max(removed_r2, tr.v.squaredNorm());
      } else {
        any_kept = true;
      }
    }
    if (removed_.empty()) return false;
    if (!any_kept) {
      empty_ = true;
      return true;
    }
    // A boundary edge to start from.
    int t0 = -1, i0 = -1;
    for (int t : removed_) {
      for (int i = 0; i < 3; ++i)
        if (tris_[tris_[t].nb[i]].rm != stamp_) {
          t0 = t;
          i0 = i;
          break;
        }
      if (t0 >= 0) break;
    }
    if (t0 < 0) return fail();
    if (pstamp_.size() < planes_.size() + 1) pstamp_.resize(planes_.size() + 64, 0);
    cyc_.clear();
    int t = t0, i = i0;
    const int limit = 6 * static_cast<int>(removed_.size()) + 6;
    int steps = 0;
    do {
      const Tri& tr = tris_[t];
      const int a = tr.p[i];
      if (pstamp_[a] == stamp_) return fail();  // a plane twice on the boundary: not a disk
      pstamp_[a] = stamp_;
      cyc_.push_back({t, i});
      // Next boundary edge starts at b = p[i+1]: rotate around b through removed triangles.
      const int b = tr.p[kNext3[i]];
      int ct = t, cj = kNext3[i];
      while (true) {
        if (++steps > limit) return fail();
        const int u = tris_[ct].nb[cj];
        if (tris_[u].rm != stamp_) break;
        const Tri& ut = tris_[u];
        cj = ut.p[0] == b ? 0 : (ut.p[1] == b ? 1 : (ut.p[2] == b ? 2 : -1));
        if (cj < 0) return fail();
        ct = u;
      }
      t = ct;
      i = cj;
    } while (!(t == t0 && i == i0));
    const int np = static_cast<int>(cyc_.size());
    if (np < 3) return fail();
    const int P = static_cast<int>(planes_.size());
    planes_.push_back({n, h, label});
    // New triangles: data first (the removed slots are reused).
    if (newt_.size() < static_cast<std::size_t>(np)) {
      newt_.resize(np + 16);
      oldt_.resize(np + 16);
      idx_.resize(np + 16);
    }
    for (int k = 0; k < np; ++k) {
      const Tri& tr = tris_[cyc_[k].first];
      const int ie = cyc_[k].second;
      const int u = tr.nb[ie];
      const Tri& ut = tris_[u];
      double lam = ut.s / (ut.s - tr.s);
      lam = std::clamp(lam, 0.0, 1.0);
      Tri& nt2 = newt_[k];
      nt2.p[0] = tr.p[ie];
      nt2.p[1] = tr.p[kNext3[ie]];
      nt2.p[2] = P;
      nt2.nb[0] = u;
      nt2.v = ut.v + lam * (tr.v - ut.v);
      nt2.rm = -1;
      oldt_[k] = cyc_[k].first;
    }
    for (int r : removed_) {
      tris_[r].alive = false;
      free_.push_back(r);
    }
    {
      const int reuse = std::min<int>(np, static_cast<int>(free_.size()));
      for (int k = 0; k < reuse; ++k) {
        idx_[k] = free_.back();
        free_.pop_back();
      }
      if (reuse < np) {
        const int base = static_cast<int>(tris_.size());
        tris_.resize(base + (np - reuse));
        for (int k = reuse; k < np; ++k) idx_[k] = base + (k - reuse);
      }
    }
    for (int k = 0; k < np; ++k) {
      Tri& nt2 = newt_[k];
      nt2.nb[1] = idx_[k + 1 < np ? k + 1 : 0];
      nt2.nb[2] = idx_[k > 0 ? k - 1 : np - 1];
      nt2.alive = true;
      // The kept neighbour holds the twin edge (p[1] -> p[0]).
      Tri& u = tris_[nt2.nb[0]];
      for (int j = 0; j < 3; ++j)
        if (u.p[j] == nt2.p[1] && u.p[kNext3[j]] == nt2.p[0]) u.nb[j] = idx_[k];
    }
    for (int k = 0; k < np; ++k) tris_[idx_[k]] = newt_[k];
    // New vertices lie on edges of the old cell, inside its bounding sphere and box: those stay
    // valid bounds. Recompute them only when the farthest vertex went (its |v|^2 is bitwise the
    // one max_r2_ was taken from), so the 2 R_max stopping test stays tight.
    if (removed_r2 >= max_r2_) update_radius();
    return true;
  }

  double max_radius2() const { return max_r2_; }
  bool empty() const { return empty_; }
  bool failed() const { return failed_; }
  template <class F>
  void for_each_vertex(F&& f) const {
    for (const auto& t : tris_)
      if (t.alive) f(t.v);
  }

  // Per-plane pyramid volumes (origin apex): face f's polygon fanned from its foot point F_f.
  // At triangle t = (f, g, h) the neighbour across edge (f -> g) is the previous vertex of face f
  // (counter-clockwise from outside), so V_f += det(F_f, V_prev, V_t) / 6, each edge once.
  double volume() {
    pvol_.assign(planes_.size(), 0.0);
    feet_.resize(planes_.size());
    for (std::size_t f = 0; f < planes_.size(); ++f) feet_[f] = (planes_[f].h / planes_[f].n.squaredNorm()) * planes_[f].n;
    double vol = 0;
    for (const auto& t : tris_) {
      if (!t.alive) continue;
      for (int c = 0; c < 3; ++c) {
        const int f = t.p[c];
        const double x = feet_[f].dot(tris_[t.nb[c]].v.cross(t.v));
        pvol_[f] += x;
        vol += x;
      }
    }
    return vol / 6.0;
  }
  // After volume(): (label, area) of the faces, area = 3 V_f / distance(f).
  void faces(std::vector<std::pair<int64_t, double>>& out) const {
    out.clear();
    for (std::size_t f = 0; f < planes_.size(); ++f) {
      if (pvol_[f] == 0) continue;
      const double nn = planes_[f].n.norm();
      const double dist = planes_[f].h / nn;
      if (!(dist > 0)) continue;
      out.push_back({planes_[f].label, 3.0 * (pvol_[f] / 6.0) / dist});
    }
  }

 private:
  struct Plane {
    Vec3 n;
    double h;
    int64_t label;
  };
  struct Tri {
    int p[3];
    int nb[3];
    Vec3 v;
    double s = 0;
    int rm = -1;
    bool alive = true;
  };
  bool fail() {
    failed_ = true;
    return true;
  }
  void update_radius() {
    max_r2_ = 0;
    bmin_ = Vec3::Constant(std::numeric_limits<double>::infinity());
    bmax_ = -bmin_;
    for (const auto& t : tris_)
      if (t.alive) {
        max_r2_ = std::max(max_r2_, t.v.squaredNorm());
        bmin_ = bmin_.cwiseMin(t.v);
        bmax_ = bmax_.cwiseMax(t.v);
      }
  }

  std::vector<Plane> planes_;
  std::vector<Tri> tris_, newt_;
  std::vector<int> free_, removed_, idx_, oldt_, pstamp_;
  std::vector<std::pair<int, int>> cyc_;
  std::vector<double> pvol_;
  Vec3List feet_;
  Vec3 bmin_ = Vec3::Zero(), bmax_ = Vec3::Zero();
  double eps_ = 0, max_r2_ = 0;
  int stamp_ = 0;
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

  const int nseg = cylinder_segments_;
  const double dphi = nseg > 0 ? 2.0 * kPi / nseg : 0.0;
  const int coarse_step = nseg / 1024;
  const bool store = options_.store_neighbours;
  const int nthreads = options_.threads > 0 ? options_.threads : omp_get_max_threads();
  std::vector<std::vector<FaceRecord>> records(store ? nthreads : 0);

  // Block offsets up to Chebyshev distance kOrderedShells, by smallest possible distance.
  struct Offset {
    int d[3];
    double c2;
  };
  constexpr int kOrderedShells = 3;
  std::vector<Offset> offsets;
  for (int dz = -kOrderedShells; dz <= kOrderedShells; ++dz)
    for (int dy = -kOrderedShells; dy <= kOrderedShells; ++dy)
      for (int dx = -kOrderedShells; dx <= kOrderedShells; ++dx) {
        Offset o{{dx, dy, dz}, 0.0};
        for (int a = 0; a < 3; ++a) {
          const double g = std::max(0, std::abs(o.d[a]) - 1) * hblk[a];
          o.c2 += g * g;
        }
        offsets.push_back(o);
      }
  std::stable_sort(offsets.begin(), offsets.end(), [](const Offset& a, const Offset& b) { return a.c2 < b.c2; });
  // Per-cell table of the block offsets -kOrderedShells..kOrderedShells on each axis: block
  // coordinate (-1: outside a wall), periodic image shift and squared gap from the centre to the
  // block slab, so that one block's distance bound is three look-ups.
  constexpr int kSpan = 2 * kOrderedShells + 1;
  struct AxisTable {
    int c[3][kSpan];
    double shift[3][kSpan];
    double g2[3][kSpan];
  };
  auto make_table = [&](const Vec3& x, const int* bc, AxisTable& tb) {
    for (int a = 0; a < 3; ++a)
      for (int d = -kOrderedShells; d <= kOrderedShells; ++d) {
        const int k = d + kOrderedShells;
        int c = bc[a] + d;
        double sh = 0;
        if (per[a]) {
          const int w = (c >= 0) ? c / nb[a] : -((-c + nb[a] - 1) / nb[a]);
          c -= w * nb[a];
          sh = w * ext[a];
        } else if (c < 0 || c >= nb[a]) {
          c = -1;
        }
        tb.c[a][k] = c;
        tb.shift[a][k] = sh;
        double g = 0;
        if (c >= 0) {
          const double blo = dlo[a] + c * hblk[a] + sh;
          g = std::max({0.0, blo - x[a], x[a] - blo - hblk[a]});
        }
        tb.g2[a][k] = g * g;
      }
  };
  // Candidates of one block offset (periodic images by shift) closer than sqrt(lim2).
  auto gather = [&](const Offset& o, const AxisTable& tb, const Vec3& x, int64_t q, double lim2,
                    std::vector<Candidate>& out) {
    const int kx = o.d[0] + kOrderedShells, ky = o.d[1] + kOrderedShells, kz = o.d[2] + kOrderedShells;
    const int cx = tb.c[0][kx], cy = tb.c[1][ky], cz = tb.c[2][kz];
    if ((cx | cy | cz) < 0) return;
    const double bd2 = tb.g2[0][kx] + tb.g2[1][ky] + tb.g2[2][kz];
    if (bd2 >= lim2) return;
    const int64_t b = cx + nb[0] * (cy + static_cast<int64_t>(nb[1]) * cz);
    const Vec3 shift(tb.shift[0][kx], tb.shift[1][ky], tb.shift[2][kz]);
    const bool self_image = shift.isZero();
    for (int64_t m = bstart[b]; m < bstart[b + 1]; ++m) {
      if (m == q && self_image) continue;
      const Vec3 p = spos[m] + shift - x;
      const double d2 = p.squaredNorm();
      if (d2 < lim2) out.push_back({d2, p, sidx[m]});
    }
  };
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

  // Builds cell q into `cell` (ConvexCell or DualCell); returns false when cut by the unknown
  // boundary (Kind::none) was established early.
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
    int k_first = 0;
    if constexpr (std::is_same_v<std::decay_t<decltype(cell)>, DualCell>) {
      // Blocks in order of their smallest possible distance (voro++'s worklist idea): the 27
      // nearest blocks sorted by distance, then block by block until the next block's smallest
      // distance reaches 2 R_max. Covers the shells 0..kOrderedShells; the shell loop goes on.
      bool done = false;
      cands.clear();
      std::size_t m0 = 0;
      AxisTable tb;
      make_table(x, bc, tb);
      for (; m0 < offsets.size() && offsets[m0].c2 == 0; ++m0) gather(offsets[m0], tb, x, q, 4.0 * cell.max_radius2(), cands);
      clip_sorted(cell, cands);
      for (std::size_t m = m0; m < offsets.size() && !cell.empty() && !cell.failed(); ++m) {
        if (offsets[m].c2 >= 4.0 * cell.max_radius2()) {
          done = true;
          break;
        }
        cands.clear();
        gather(offsets[m], tb, x, q, 4.0 * cell.max_radius2(), cands);
        for (const auto& c : cands) {
          if (c.d2 >= 4.0 * cell.max_radius2()) continue;
          if (c.d2 == 0) {
            cell.clip(Vec3(1, 0, 0), -1.0, kFaceArtificial);
            break;
          }
          cell.clip(c.p, 0.5 * c.d2, c.j);
          if (cell.empty() || cell.failed()) break;
        }
      }
      if (cell.empty() || cell.failed()) done = true;
      if (!per[0] && !per[1] && !per[2] && kOrderedShells >= reach) done = true;
      k_first = done ? -1 : kOrderedShells + 1;
    }
    for (int k = k_first; k >= 0; ++k) {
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
    // Cylindrical wall: tangent planes of the N-gon where the cell leaves the circle.
    if (is_cyl && !cut_unknown && !cell.empty() && !cell.failed()) {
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

  std::size_t fallbacks = 0;
#pragma omp parallel num_threads(nthreads) reduction(+ : fallbacks)
  {
    ConvexCell robust;
    DualCell fast;
    std::vector<std::pair<int64_t, double>> flist;
    std::vector<std::pair<int64_t, double>> walls;
    const int tid = omp_get_thread_num();
#pragma omp for schedule(dynamic, 64)
    for (int64_t q = 0; q < static_cast<int64_t>(n); ++q) {
      const int64_t i = sidx[q];
      if (!inside[i]) continue;  // status stays failed
      bool cut_unknown = false, bad = true;
      double v = 0;
      if (!is_none && !options_.face_clipper) {
        build(fast, q, cut_unknown);
        if (!fast.failed() && !fast.empty()) {
          v = fast.volume();
          fast.faces(flist);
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
      if (st == CellStatus::ok || st == CellStatus::estimated_boundary) {
        // Faces: particle faces of non-zero area, walls merged per label.
        const double amin = 1e-14 * d_mean * d_mean;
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
