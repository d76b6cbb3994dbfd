#include "gx/seg/subvoxel_fit.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <unordered_map>

namespace gx::seg {

bool FitDomain::usable(double x, double y, double z) const {
  if (has_fov && (x - fov_x) * (x - fov_x) + (y - fov_y) * (y - fov_y) >= fov_r * fov_r) return false;
  if (has_cylinder || has_plate) {
    const Vec3 d = Vec3(x, y, z) - axis_point;
    const double s = d.dot(axis_dir);
    if (has_plate && s <= s_min) return false;
    if (has_cylinder && (d - s * axis_dir).squaredNorm() >= r_limit * r_limit) return false;
  }
  return true;
}

namespace {

constexpr double kSqrt2 = 1.4142135623730951, kSqrtPi = 1.7724538509055159, kSqrt2Pi = 2.5066282746310002;

// The profile and its derivatives from a = (R - d)/(sqrt2 sg), b = (R + d)/(sqrt2 sg),
// erf(a) + erf(b) and exp(-a^2), exp(-b^2): shared by the exact and the tabulated evaluation.
inline double blurred_ball_terms(double d, double sg, double a, double b, double erf_sum, double ea, double eb,
                                 double* dd, double* dR, double* dsg) {
  const double T = sg / (kSqrt2Pi * d) * (ea - eb);
  const double P = 0.5 * erf_sum - T;
  if (dd) {
    const double dT = -T / d + (a * ea + b * eb) / (kSqrtPi * d);
    *dd = (eb - ea) / (kSqrt2Pi * sg) - dT;
  }
  if (dR) *dR = (ea + eb) / (kSqrt2Pi * sg) - (b * eb - a * ea) / (kSqrtPi * d);
  if (dsg) {
    const double first = -(a * ea + b * eb) / (kSqrtPi * sg);
    const double dT = (ea - eb) / (kSqrt2Pi * d) + 2.0 / (kSqrt2Pi * d) * (a * a * ea - b * b * eb);
    *dsg = first - dT;
  }
  return P;
}

}  // namespace

double blurred_ball(double d, double R, double sg, double* dd, double* dR, double* dsg) {
  d = std::max(d, 1e-3);
  const double a = (R - d) / (kSqrt2 * sg), b = (R + d) / (kSqrt2 * sg);
  const double ea = std::exp(-a * a), eb = b < 9 ? std::exp(-b * b) : 0.0;
  const double eb_erf = b < 6 ? std::erf(b) : 1.0;
  return blurred_ball_terms(d, sg, a, b, std::erf(a) + eb_erf, ea, eb, dd, dR, dsg);
}

namespace {

// erf(x) and exp(-x^2) tabulated every 1/256 on [0, 6] and linearly interpolated: errors <= 7e-6
// and 4e-6 (h^2/8 max|f''|), i.e. < 1e-3 grey for any contrast of an 8-bit scan; exact beyond 6
// (erf = 1, exp < 3e-16). std::erf/std::exp per tabulated profile entry were a fifth of the fit.
struct ErfExpTable {
  static constexpr double kInv = 256.0, kMax = 6.0;
  static constexpr int kN = int(kMax * kInv) + 2;
  double erf_[kN], ex_[kN];
  ErfExpTable() {
    for (int i = 0; i < kN; ++i) {
      const double x = i / kInv;
      erf_[i] = std::erf(x);
      ex_[i] = std::exp(-x * x);
    }
  }
};
const ErfExpTable& erf_exp_table() {
  static const ErfExpTable t;
  return t;
}
inline void erf_exp(const ErfExpTable& t, double x, double& e, double& g) {
  const double ax = std::abs(x);
  if (ax >= ErfExpTable::kMax) { e = x > 0 ? 1.0 : -1.0; g = 0.0; return; }
  const double u = ax * ErfExpTable::kInv;
  const int i = int(u);
  const double f = u - i;
  e = t.erf_[i] + f * (t.erf_[i + 1] - t.erf_[i]);
  g = t.ex_[i] + f * (t.ex_[i + 1] - t.ex_[i]);
  if (x < 0) e = -e;
}

}  // namespace

double blurred_ball_fast(double d, double R, double sg, double* dd, double* dR, double* dsg) {
  // Near the centre the T term is a difference of nearly equal exponentials divided by d: the
  // table's absolute error would be amplified by 1/d there, so the few voxels with d < 1 are exact.
  if (d < 1.0) return blurred_ball(d, R, sg, dd, dR, dsg);
  const ErfExpTable& t = erf_exp_table();
  const double a = (R - d) / (kSqrt2 * sg), b = (R + d) / (kSqrt2 * sg);
  double erfa, ea, erfb, eb;
  erf_exp(t, a, erfa, ea);
  erf_exp(t, b, erfb, eb);
  return blurred_ball_terms(d, sg, a, b, erfa + erfb, ea, eb, dd, dR, dsg);
}

namespace {

struct Grid {
  double cell;
  std::unordered_map<long long, std::vector<int>> m;
  static long long key(int a, int b, int c) { return ((long long)(a + 100000) * 200003 + (b + 100000)) * 200003 + (c + 100000); }
  Grid(const std::vector<SphereFit>& s, double cell_) : cell(cell_) {
    for (int i = 0; i < int(s.size()); ++i) {
      const Vec3& c = s[i].centre;
      m[key(int(std::floor(c.x() / cell)), int(std::floor(c.y() / cell)), int(std::floor(c.z() / cell)))].push_back(i);
    }
  }
  template <typename F>
  void near(const Vec3& c, F&& f) const {
    const int a = int(std::floor(c.x() / cell)), b = int(std::floor(c.y() / cell)), cc = int(std::floor(c.z() / cell));
    for (int i = -1; i <= 1; ++i)
      for (int j = -1; j <= 1; ++j)
        for (int k = -1; k <= 1; ++k) {
          auto it = m.find(key(a + i, b + j, cc + k));
          if (it != m.end()) for (int q : it->second) f(q);
        }
  }
};

// theta = (cx, cy, cz, R, sigma, fg, bg, gx, gy, gz): the bead level varies linearly across the bead
// (g, per voxel from the start centre c0) so that cupping / beam hardening does not shift the centre.
constexpr int kNp = 10;
constexpr int kNh = kNp * (kNp + 1) / 2;  // packed upper triangle of J^T J
using Vec7 = Eigen::Matrix<double, kNp, 1>;
using Mat7 = Eigen::Matrix<double, kNp, kNp>;

// The samples of one fit, structure of arrays (the per-sample loops vectorise): position relative
// to the start centre c0, grey value, neighbour profile sum.
struct Samples {
  std::vector<float> ex, ey, ez, g, nb;
  std::size_t size() const { return g.size(); }
  void clear() { ex.clear(); ey.clear(); ez.clear(); g.clear(); nb.clear(); }
  void push(float x, float y, float z, float gv, float n) {
    ex.push_back(x); ey.push_back(y); ez.push_back(z); g.push_back(gv); nb.push_back(n);
  }
};

// The profile and its derivatives for fixed (R, sigma), tabulated every 1/64 voxel of d over the
// range [dmin, dmax] of the samples and linearly interpolated (error ~ h^2/8 |P''| < 1e-4 of the
// contrast): one profile evaluation per table entry instead of per voxel.
struct ProfileTable {
  static constexpr float kInvStep = 64.0f;
  struct Entry { float p, pd, pr, ps; };
  std::vector<Entry> t;
  int first = 0;  // index of t[0] on the full grid (d = (first + i) / kInvStep)
  void build(double R, double sg, double dmin, double dmax) {
    first = std::max(0, int(dmin * kInvStep) - 1);
    const int n = int(dmax * kInvStep) + 3 - first;
    t.resize(n);
    for (int i = 0; i < n; ++i) {
      double pd, pr, ps;
      const double p = blurred_ball_fast((first + i) / double(kInvStep), R, sg, &pd, &pr, &ps);
      t[i] = Entry{float(p), float(pd), float(pr), float(ps)};
    }
  }
};

// Cost, J^T J and J^T r of the model at theta. Per block of 64 samples the Jacobian rows are
// computed in float, then J^T J is accumulated as 55 block dot products (SIMD) into double sums:
// a 10x10 rank-1 update per voxel was most of the run time.
double evaluate(const Samples& S, const Vec7& th, const Vec3& c0, double rmin, double reach, Mat7* JTJ, Vec7* JTr) {
  constexpr int kB = 64;
  double cost = 0;
  double H[kNh] = {0}, G[kNp] = {0};
  thread_local ProfileTable table;
  const double oxd = th[0] - c0.x(), oyd = th[1] - c0.y(), ozd = th[2] - c0.z();
  const double off = std::sqrt(oxd * oxd + oyd * oyd + ozd * ozd);
  table.build(th[3], th[4], rmin - off - 1.0, reach + off + 2.0);
  const ProfileTable::Entry* tab = table.t.data();
  const int last = int(table.t.size()) - 2, first = table.first;
  const float ox = float(oxd), oy = float(oyd), oz = float(ozd);
  const float lev = float(th[5] - th[6]), bg = float(th[6]), gx = float(th[7]), gy = float(th[8]), gz = float(th[9]);
  const std::size_t n = S.size();
  alignas(64) float J[kNp][kB];
  alignas(64) float Rr[kB];
  for (std::size_t s0 = 0; s0 < n; s0 += kB) {
    const int m = int(std::min<std::size_t>(kB, n - s0));
    const float *ex = S.ex.data() + s0, *ey = S.ey.data() + s0, *ez = S.ez.data() + s0, *gv = S.g.data() + s0, *nbv = S.nb.data() + s0;
    float csum = 0;
    for (int t = 0; t < m; ++t) {
      const float dx = ex[t] - ox, dy = ey[t] - oy, dz = ez[t] - oz;
      const float d = std::sqrt(dx * dx + dy * dy + dz * dz);
      const float x = d * ProfileTable::kInvStep;
      const int i = std::clamp(int(x) - first, 0, last);
      const float f = x - float(i + first);
      const ProfileTable::Entry& A = tab[i];
      const ProfileTable::Entry& B = tab[i + 1];
      const float P = A.p + f * (B.p - A.p), pd = A.pd + f * (B.pd - A.pd);
      const float pR = A.pr + f * (B.pr - A.pr), ps = A.ps + f * (B.ps - A.ps);
      const float occ = P + nbv[t], c = lev + gx * ex[t] + gy * ey[t] + gz * ez[t];
      const float r = gv[t] - (bg + c * occ);
      csum += r * r;
      Rr[t] = r;
      const float q = -c * pd / std::max(d, 1e-3f);
      J[0][t] = q * dx;
      J[1][t] = q * dy;
      J[2][t] = q * dz;
      J[3][t] = c * pR;
      J[4][t] = c * ps;
      J[5][t] = occ;
      J[6][t] = 1.0f - occ;
      J[7][t] = ex[t] * occ;
      J[8][t] = ey[t] * occ;
      J[9][t] = ez[t] * occ;
    }
    cost += csum;
    if (!JTJ) continue;
    int o = 0;
    for (int a = 0; a < kNp; ++a) {
      const float* ja = J[a];
      float acc = 0;
#pragma omp simd reduction(+ : acc)
      for (int t = 0; t < m; ++t) acc += ja[t] * Rr[t];
      G[a] += acc;
      for (int b = a; b < kNp; ++b, ++o) {
        const float* jb = J[b];
        float h = 0;
#pragma omp simd reduction(+ : h)
        for (int t = 0; t < m; ++t) h += ja[t] * jb[t];
        H[o] += h;
      }
    }
  }
  if (JTJ) {
    int o = 0;
    for (int a = 0; a < kNp; ++a) {
      (*JTr)[a] = G[a];
      for (int b = a; b < kNp; ++b, ++o) (*JTJ)(a, b) = (*JTJ)(b, a) = H[o];
    }
  }
  return cost;
}

}  // namespace

std::vector<SphereFit> SphereFitter::compute(const Volume& v, const FitDomain& dom, std::vector<SphereFit> cur,
                                             const std::vector<char>* active) const {
  const int n = int(cur.size());
  if (active && int(active->size()) != n) throw std::invalid_argument("SphereFitter::compute: active mask size");
  double rmax = 1;
  for (auto& f : cur) rmax = std::max(rmax, f.radius);
  for (auto& f : cur) f.change = 0;
  for (int sweep = 0; sweep < sweeps_; ++sweep) {
    double smax = 1;
    for (auto& f : cur) smax = std::max(smax, std::min(f.sigma, 4.0));
    const double cell = 2 * rmax + 6 * smax + 4;
    Grid grid(cur, cell);
    // Every bead's profile P (every 1/32 voxel, out to R + 4 sigma + 1) for the neighbour sums, once
    // per sweep (each bead is a neighbour of ~12 others).
    constexpr double kNStep = 1.0 / 32;
    std::vector<std::vector<float>> ntab(n);
    std::vector<double> nreach(n);
    auto build_tab = [&](int q) {
      const SphereFit& g = cur[q];
      const double sgq = std::clamp(g.sigma, 0.4, 4.0);
      nreach[q] = g.radius + 4 * sgq + 1;
      ntab[q].resize(int(nreach[q] / kNStep) + 2);
      for (std::size_t e = 0; e < ntab[q].size(); ++e) ntab[q][e] = float(blurred_ball_fast(e * kNStep, g.radius, sgq));
    };
#pragma omp parallel for schedule(static)
    for (int q = 0; q < n; ++q) build_tab(q);
    // Gauss-Seidel: 8 colour classes by the parity of a grid cell at least one interaction range
    // wide (two beads of one class are a full cell apart, so they are fitted independently in
    // parallel); each class sees the classes fitted before it in this sweep.
    std::vector<unsigned char> colour(n, 0);
    const int n_colours = gauss_seidel_ ? 8 : 1;
    if (gauss_seidel_) {
      const double C = 2 * rmax + 7 * smax + 5;
      for (int q = 0; q < n; ++q) {
        const Vec3& c = cur[q].centre;
        colour[q] = (int(std::floor(c.x() / C)) & 1) | ((int(std::floor(c.y() / C)) & 1) << 1) | ((int(std::floor(c.z() / C)) & 1) << 2);
      }
    }
    std::vector<SphereFit> next(cur);
    for (int col = 0; col < n_colours; ++col) {
#pragma omp parallel for schedule(dynamic, 4)
    for (int b = 0; b < n; ++b) {
      if (active && !(*active)[b]) continue;
      if (colour[b] != col) continue;
      const SphereFit& f0 = cur[b];
      const double sg0 = std::clamp(f0.sigma, 0.4, 4.0);
      const double w = shell_k_ > 0 ? shell_k_ * sg0 + shell_extra_ : 1e30;
      const double reach = f0.radius + std::min(3 * sg0 + 1.5, w);
      const double rmin = w < f0.radius ? f0.radius - w : 0.0, rin2 = rmin > 0 ? rmin * rmin : -1.0;
      std::vector<int> nbrs;
      grid.near(f0.centre, [&](int q) {
        if (q != b && (cur[q].centre - f0.centre).norm() < reach + nreach[q]) nbrs.push_back(q);
      });
      thread_local Samples S;
      S.clear();
      const int i0 = std::max(0, int(std::floor(f0.centre.x() - reach))), i1 = std::min(v.nx - 1, int(std::ceil(f0.centre.x() + reach)));
      const int j0 = std::max(0, int(std::floor(f0.centre.y() - reach))), j1 = std::min(v.ny - 1, int(std::ceil(f0.centre.y() + reach)));
      const int k0 = std::max(0, int(std::floor(f0.centre.z() - reach))), k1 = std::min(v.nz - 1, int(std::ceil(f0.centre.z() + reach)));
      const double zoff = v.z0;
      const double cx = f0.centre.x(), cy = f0.centre.y(), cz = f0.centre.z();
      for (int k = k0; k <= k1; ++k)
        for (int j = j0; j <= j1; ++j)
          for (int i = i0; i <= i1; ++i) {
            if (stride_ > 1 && (i + j + k) % stride_ != 0) continue;
            const double ex = i - cx, ey = j - cy, ez = k - cz;
            const double e2 = ex * ex + ey * ey + ez * ez;
            if (e2 > reach * reach || e2 < rin2) continue;
            if (!dom.usable(i, j, k + zoff)) continue;
            S.push(float(ex), float(ey), float(ez), v.data[v.index(i, j, k)], 0.0f);
          }
      // Neighbour profile sums, one neighbour at a time over all samples (contiguous loops).
      const std::size_t ns = S.size();
      for (int q : nbrs) {
        const float qx = float(cur[q].centre.x() - cx), qy = float(cur[q].centre.y() - cy), qz = float(cur[q].centre.z() - cz);
        const float lim2 = float(nreach[q] * nreach[q]);
        const float* tq = ntab[q].data();
        const int tl = int(ntab[q].size()) - 2;
        float* nbv = S.nb.data();
        const float *sx = S.ex.data(), *sy = S.ey.data(), *sz = S.ez.data();
        // Samples are in page order (ez non-decreasing): only the pages within reach of q.
        const float zr = float(nreach[q]);
        const std::size_t ta = std::size_t(std::lower_bound(sz, sz + ns, qz - zr) - sz);
        const std::size_t tb = std::size_t(std::upper_bound(sz + ta, sz + ns, qz + zr) - sz);
        for (std::size_t t = ta; t < tb; ++t) {
          const float ax = sx[t] - qx, ay = sy[t] - qy, az = sz[t] - qz;
          const float d2 = ax * ax + ay * ay + az * az;
          if (d2 >= lim2) continue;
          const float x = std::sqrt(d2) * float(1.0 / kNStep);
          const int e = std::min(int(x), tl);
          nbv[t] += tq[e] + (x - float(e)) * (tq[e + 1] - tq[e]);
        }
      }
      for (float& x : S.nb) x = std::min(x, 1.0f);
      SphereFit out = f0;
      out.n_voxels = int(S.size());
      out.ok = false;
      if (S.size() < 50) { next[b] = out; continue; }
      Vec7 th;
      th << f0.centre.x(), f0.centre.y(), f0.centre.z(), f0.radius, sg0, f0.fg, f0.bg, 0, 0, 0;
      const Vec3 c0 = f0.centre;
      Mat7 JTJ, JTJn;
      Vec7 JTr, JTrn;
      double cost = evaluate(S, th, c0, rmin, reach, &JTJ, &JTr);
      double lambda = 1e-3;
      int it = 0;
      for (; it < max_iter_; ++it) {
        Mat7 A = JTJ;
        for (int q = 0; q < kNp; ++q) A(q, q) += lambda * std::max(JTJ(q, q), 1e-9);
        Vec7 step = A.ldlt().solve(JTr);
        if (!step.allFinite()) break;
        if (lambda < 1e-2 && step.head<4>().norm() < 0.5 * tol_) {
          // Converged: the (nearly Gauss-Newton) step left is far below the tolerance; taking it
          // without another evaluation saves one pass over the voxels (cost/rms from the last one).
          th += step;
          ++it;
          break;
        }
        Vec7 tn = th + step;
        tn[3] = std::clamp(tn[3], 0.3 * f0.radius, 2.0 * f0.radius + 2);
        tn[4] = std::clamp(tn[4], 0.3, 5.0);
        const double costn = evaluate(S, tn, c0, rmin, reach, &JTJn, &JTrn);
        if (costn < cost) {
          const double moved = (tn - th).head<4>().norm();
          th = tn; cost = costn; JTJ = JTJn; JTr = JTrn;
          lambda = std::max(1e-7, lambda * 0.3);
          if (moved < tol_) { ++it; break; }  // default 0.001 voxel: far below the noise-limited precision
        } else {
          lambda *= 8;
          if (lambda > 1e6) break;
        }
      }
      out.centre = th.head<3>();
      out.radius = th[3];
      out.sigma = th[4];
      out.fg = th[5];
      out.bg = th[6];
      out.iterations = it;
      out.rms = std::sqrt(cost / double(S.size()));
      out.quality = std::abs(out.fg - out.bg) / std::max(out.rms, 1e-9);
      out.ok = std::isfinite(cost) && (out.centre - f0.centre).norm() < std::max(2.0, 0.6 * f0.radius) && out.radius > 0.35 * f0.radius &&
               out.fg > out.bg;
      if (!out.ok) out.centre = f0.centre, out.radius = f0.radius;  // keep the start for neighbours
      out.change = std::max({(out.centre - f0.centre).norm(), std::abs(out.radius - f0.radius), 0.25 * std::abs(out.sigma - f0.sigma)});
      next[b] = out;
    }
    if (gauss_seidel_) {
#pragma omp parallel for schedule(static)
      for (int q = 0; q < n; ++q)
        if (colour[q] == col && (!active || (*active)[q])) { cur[q] = next[q]; build_tab(q); }
    }
    }
    cur.swap(next);
  }
  return cur;
}

}  // namespace gx::seg
