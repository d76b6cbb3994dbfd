#include "gx/seg/subvoxel_fit.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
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

double blurred_ball(double d, double R, double sg, double* dd, double* dR, double* dsg) {
  constexpr double kSqrt2 = 1.4142135623730951, kSqrtPi = 1.7724538509055159, kSqrt2Pi = 2.5066282746310002;
  d = std::max(d, 1e-3);
  const double a = (R - d) / (kSqrt2 * sg), b = (R + d) / (kSqrt2 * sg);
  const double ea = std::exp(-a * a), eb = b < 9 ? std::exp(-b * b) : 0.0;
  const double eb_erf = b < 6 ? std::erf(b) : 1.0;
  const double T = sg / (kSqrt2Pi * d) * (ea - eb);
  const double P = 0.5 * (std::erf(a) + eb_erf) - T;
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
using Vec7 = Eigen::Matrix<double, kNp, 1>;
using Mat7 = Eigen::Matrix<double, kNp, kNp>;

struct Sample {
  float x, y, z, g, nb;  // position, grey value, neighbour profile sum
};

// Cost, J^T J and J^T r of the model at theta = (cx, cy, cz, R, sigma, fg, bg).
// The profile and its derivatives for fixed (R, sigma), tabulated every 1/64 voxel of d and linearly
// interpolated (error ~ h^2/8 |P''| < 1e-4 of the contrast): one erf/exp set per table entry instead
// of per voxel, which is where the fit spends its time.
struct ProfileTable {
  static constexpr double kStep = 1.0 / 64;
  std::vector<double> p, pd, pr, ps;
  void build(double R, double sg, double dmax) {
    const int n = int(dmax / kStep) + 3;
    p.resize(n); pd.resize(n); pr.resize(n); ps.resize(n);
    for (int i = 0; i < n; ++i) p[i] = blurred_ball(i * kStep, R, sg, &pd[i], &pr[i], &ps[i]);
  }
  inline double at(double d, double* dd, double* dR, double* ds) const {
    const double x = d / kStep;
    const int i = std::min(int(x), int(p.size()) - 2);
    const double f = x - i;
    *dd = pd[i] + f * (pd[i + 1] - pd[i]);
    *dR = pr[i] + f * (pr[i + 1] - pr[i]);
    *ds = ps[i] + f * (ps[i + 1] - ps[i]);
    return p[i] + f * (p[i + 1] - p[i]);
  }
};

double evaluate(const std::vector<Sample>& S, const Vec7& th, const Vec3& c0, double reach, Mat7* JTJ, Vec7* JTr) {
  double cost = 0;
  if (JTJ) { JTJ->setZero(); JTr->setZero(); }
  Vec7 J;
  thread_local ProfileTable table;
  table.build(th[3], th[4], reach + (th.head<3>() - c0).norm() + 2.0);
  for (const Sample& s : S) {
    const double dx = s.x - th[0], dy = s.y - th[1], dz = s.z - th[2];
    const double d = std::sqrt(dx * dx + dy * dy + dz * dz);
    double pd, pR, ps;
    const double P = table.at(d, &pd, &pR, &ps);
    const double ex = s.x - c0.x(), ey = s.y - c0.y(), ez = s.z - c0.z();
    const double occ = P + s.nb, c = th[5] - th[6] + th[7] * ex + th[8] * ey + th[9] * ez;
    const double model = th[6] + c * occ;
    const double r = s.g - model;
    cost += r * r;
    if (JTJ) {
      const double inv = 1.0 / std::max(d, 1e-3);
      J[0] = -c * pd * dx * inv;
      J[1] = -c * pd * dy * inv;
      J[2] = -c * pd * dz * inv;
      J[3] = c * pR;
      J[4] = c * ps;
      J[5] = occ;
      J[6] = 1.0 - occ;
      J[7] = ex * occ;
      J[8] = ey * occ;
      J[9] = ez * occ;
      JTJ->selfadjointView<Eigen::Upper>().rankUpdate(J);
      *JTr += J * r;
    }
  }
  if (JTJ) *JTJ = JTJ->selfadjointView<Eigen::Upper>();
  return cost;
}

}  // namespace

std::vector<SphereFit> SphereFitter::compute(const Volume& v, const FitDomain& dom, std::vector<SphereFit> cur) const {
  const int n = int(cur.size());
  double rmax = 1;
  for (auto& f : cur) rmax = std::max(rmax, f.radius);
  for (int sweep = 0; sweep < sweeps_; ++sweep) {
    double smax = 1;
    for (auto& f : cur) smax = std::max(smax, std::min(f.sigma, 4.0));
    const double cell = 2 * rmax + 6 * smax + 4;
    Grid grid(cur, cell);
    std::vector<SphereFit> next(cur);
#pragma omp parallel for schedule(dynamic, 4)
    for (int b = 0; b < n; ++b) {
      const SphereFit& f0 = cur[b];
      const double sg0 = std::clamp(f0.sigma, 0.4, 4.0);
      const double reach = f0.radius + 3 * sg0 + 1.5;
      std::vector<int> nbrs;
      grid.near(f0.centre, [&](int q) {
        if (q != b && (cur[q].centre - f0.centre).norm() < reach + cur[q].radius + 3 * std::min(cur[q].sigma, 4.0)) nbrs.push_back(q);
      });
      // Neighbour profiles tabulated (P only, every 1/32 voxel) for the neighbour sums.
      constexpr double kNStep = 1.0 / 32;
      std::vector<std::vector<float>> ntab(nbrs.size());
      for (std::size_t t = 0; t < nbrs.size(); ++t) {
        const SphereFit& g = cur[nbrs[t]];
        const double sgq = std::clamp(g.sigma, 0.4, 4.0);
        const double dmax = g.radius + 4 * sgq + 1;
        ntab[t].resize(int(dmax / kNStep) + 2);
        for (std::size_t e = 0; e < ntab[t].size(); ++e) ntab[t][e] = float(blurred_ball(e * kNStep, g.radius, sgq));
      }
      std::vector<Sample> S;
      const int i0 = std::max(0, int(std::floor(f0.centre.x() - reach))), i1 = std::min(v.nx - 1, int(std::ceil(f0.centre.x() + reach)));
      const int j0 = std::max(0, int(std::floor(f0.centre.y() - reach))), j1 = std::min(v.ny - 1, int(std::ceil(f0.centre.y() + reach)));
      const int k0 = std::max(0, int(std::floor(f0.centre.z() - reach))), k1 = std::min(v.nz - 1, int(std::ceil(f0.centre.z() + reach)));
      const double zoff = v.z0;
      for (int k = k0; k <= k1; ++k)
        for (int j = j0; j <= j1; ++j)
          for (int i = i0; i <= i1; ++i) {
            const Vec3 p(i, j, k);
            if ((p - f0.centre).squaredNorm() > reach * reach) continue;
            if (!dom.usable(i, j, k + zoff)) continue;
            double nb = 0;
            for (std::size_t t = 0; t < nbrs.size(); ++t) {
              const SphereFit& g = cur[nbrs[t]];
              const double x = (p - g.centre).norm() / kNStep;
              const int e = int(x);
              if (e + 1 < int(ntab[t].size())) nb += ntab[t][e] + (x - e) * (ntab[t][e + 1] - ntab[t][e]);
            }
            S.push_back(Sample{float(i), float(j), float(k), v.data[v.index(i, j, k)], float(std::min(nb, 1.0))});
          }
      SphereFit out = f0;
      out.n_voxels = int(S.size());
      out.ok = false;
      if (S.size() < 50) { next[b] = out; continue; }
      Vec7 th;
      th << f0.centre.x(), f0.centre.y(), f0.centre.z(), f0.radius, sg0, f0.fg, f0.bg, 0, 0, 0;
      const Vec3 c0 = f0.centre;
      Mat7 JTJ, JTJn;
      Vec7 JTr, JTrn;
      double cost = evaluate(S, th, c0, reach, &JTJ, &JTr);
      double lambda = 1e-3;
      int it = 0;
      for (; it < max_iter_; ++it) {
        Mat7 A = JTJ;
        for (int q = 0; q < kNp; ++q) A(q, q) += lambda * std::max(JTJ(q, q), 1e-9);
        Vec7 step = A.ldlt().solve(JTr);
        if (!step.allFinite()) break;
        Vec7 tn = th + step;
        tn[3] = std::clamp(tn[3], 0.3 * f0.radius, 2.0 * f0.radius + 2);
        tn[4] = std::clamp(tn[4], 0.3, 5.0);
        const double costn = evaluate(S, tn, c0, reach, &JTJn, &JTrn);
        if (costn < cost) {
          const double moved = (tn - th).head<4>().norm();
          th = tn; cost = costn; JTJ = JTJn; JTr = JTrn;
          lambda = std::max(1e-7, lambda * 0.3);
          if (moved < 1e-3) { ++it; break; }  // 0.001 voxel: far below the noise-limited precision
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
      next[b] = out;
    }
    cur.swap(next);
  }
  return cur;
}

}  // namespace gx::seg
