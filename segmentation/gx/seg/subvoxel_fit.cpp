#include "gx/seg/subvoxel_fit.hpp"

#include "gx/errors.hpp"

#include <Eigen/Dense>
#ifdef __SSE2__
#include <immintrin.h>
#endif

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <tuple>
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

bool FitDomain::ball_usable(double x, double y, double z, double r) const {
  if (has_fov && std::hypot(x - fov_x, y - fov_y) + r >= fov_r) return false;
  if (has_cylinder || has_plate) {
    if (std::abs(axis_dir.squaredNorm() - 1.0) > 1e-9) return false;  // the bounds below assume a unit axis
    const Vec3 d = Vec3(x, y, z) - axis_point;
    const double s = d.dot(axis_dir);
    if (has_plate && s - r <= s_min) return false;
    if (has_cylinder && (d - s * axis_dir).norm() + r >= r_limit) return false;
  }
  return true;
}

namespace {

constexpr double kSqrt2 = 1.4142135623730951, kSqrtPi = 1.7724538509055159, kSqrt2Pi = 2.5066282746310002;

// The profile and its derivatives from a = (R - d)/(sqrt2 sg), b = (R + d)/(sqrt2 sg),
// erf(a) + erf(b) and exp(-a^2), exp(-b^2): shared by the exact and the tabulated evaluation.
inline double blurred_ball_terms(double d, double sg, double a, double b, double erf_sum, double ea, double eb,
                                 double* dd, double* dR, double* dsg) {
  // Two reciprocals instead of a dozen divisions (the profile tables evaluate this per entry).
  const double id = 1.0 / d, isg = 1.0 / sg;
  const double T = sg * id * (1.0 / kSqrt2Pi) * (ea - eb);
  const double P = 0.5 * erf_sum - T;
  if (dd) {
    const double dT = -T * id + (a * ea + b * eb) * id * (1.0 / kSqrtPi);
    *dd = (eb - ea) * isg * (1.0 / kSqrt2Pi) - dT;
  }
  if (dR) *dR = (ea + eb) * isg * (1.0 / kSqrt2Pi) - (b * eb - a * ea) * id * (1.0 / kSqrtPi);
  if (dsg) {
    const double first = -(a * ea + b * eb) * isg * (1.0 / kSqrtPi);
    const double dT = ((ea - eb) + 2.0 * (a * a * ea - b * b * eb)) * id * (1.0 / kSqrt2Pi);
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
  const double u = 1.0 / (kSqrt2 * sg), a = (R - d) * u, b = (R + d) * u;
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
using Vec7 = Eigen::Matrix<double, kNp, 1>;
using Mat7 = Eigen::Matrix<double, kNp, kNp>;

// The samples of one fit, structure of arrays (the per-sample loops vectorise): position relative
// to the start centre c0, grey value, neighbour profile sum; and the rows of the gather (one per
// (j, k) line of voxels, samples [begin, end) in increasing x) for the neighbour sums.
struct Samples {
  std::vector<float> ex, ey, ez, g, nb;
  struct Row { float ey, ez; int begin, end; };
  std::vector<Row> rows;
  std::size_t n = 0;
  std::size_t size() const { return n; }
  void reserve(std::size_t cap) {
    if (ex.size() < cap) { ex.resize(cap); ey.resize(cap); ez.resize(cap); g.resize(cap); nb.resize(cap); }
  }
};

// The profile and its derivatives for fixed (R, sigma), tabulated every 1/32 voxel of d over the
// range [dmin, dmax] of the samples and linearly interpolated (error h^2/8 |P''| <= 3e-5 / sigma^2
// of the contrast, 0.008 grey at sigma 0.6 and 100 grey contrast, far below any scan noise, and
// radially symmetric, so no centre bias; the derivatives only steer the steps): one profile evaluation per table entry instead of per voxel. Each entry holds the
// values and the slopes to the next entry (one 32-byte load per voxel).
struct ProfileTable {
  static constexpr float kInvStep = 32.0f;
  struct Entry { float p, pd, pr, ps, sp, spd, spr, sps; };
  std::vector<Entry> t;
  int first = 0;  // index of t[0] on the full grid (d = (first + i) / kInvStep)
  // derivatives = false: p and sp only (for a cost-only evaluation).
  void build(double R, double sg, double dmin, double dmax, bool derivatives) {
    first = std::max(0, int(dmin * kInvStep) - 1);
    const int n = int(dmax * kInvStep) + 3 - first;
    t.resize(n);
    for (int i = 0; i < n; ++i) {
      double pd = 0, pr = 0, ps = 0;
      const double p = derivatives ? blurred_ball_fast((first + i) / double(kInvStep), R, sg, &pd, &pr, &ps)
                                   : blurred_ball_fast((first + i) / double(kInvStep), R, sg);
      t[i] = Entry{float(p), float(pd), float(pr), float(ps), 0, 0, 0, 0};
    }
    for (int i = 0; i + 1 < n; ++i) {
      t[i].sp = t[i + 1].p - t[i].p; t[i].spd = t[i + 1].pd - t[i].pd;
      t[i].spr = t[i + 1].pr - t[i].pr; t[i].sps = t[i + 1].ps - t[i].ps;
    }
  }
};

// x[t] = sqrt(x[t]) for t < n (x 16-byte aligned). std::sqrt does not vectorise (errno branch);
// SSE sqrtps rounds exactly as sqrtss / std::sqrt, so both paths give identical results.
inline void sqrt_in_place(float* x, int n) {
  int t = 0;
#ifdef __SSE2__
  for (; t + 4 <= n; t += 4) _mm_store_ps(x + t, _mm_sqrt_ps(_mm_load_ps(x + t)));
#endif
  for (; t < n; ++t) x[t] = std::sqrt(x[t]);
}

// Lane-wise dot products for the J^T J blocks: ac[l] += sum_t x[t + l] y[t + l] over t = 0, 16, ..
// < n (n a multiple of 16, arrays 16-byte aligned); dot16x2 does two rows x, z against one y (y
// loaded once). 16 partial sums = 4 independent SSE chains; lane by lane the same float operations
// as the scalar fallback.
inline void dot16(const float* x, const float* y, int n, float* ac) {
#ifdef __SSE2__
  __m128 a0 = _mm_load_ps(ac), a1 = _mm_load_ps(ac + 4), a2 = _mm_load_ps(ac + 8), a3 = _mm_load_ps(ac + 12);
  for (int t = 0; t < n; t += 16) {
    a0 = _mm_add_ps(a0, _mm_mul_ps(_mm_load_ps(x + t), _mm_load_ps(y + t)));
    a1 = _mm_add_ps(a1, _mm_mul_ps(_mm_load_ps(x + t + 4), _mm_load_ps(y + t + 4)));
    a2 = _mm_add_ps(a2, _mm_mul_ps(_mm_load_ps(x + t + 8), _mm_load_ps(y + t + 8)));
    a3 = _mm_add_ps(a3, _mm_mul_ps(_mm_load_ps(x + t + 12), _mm_load_ps(y + t + 12)));
  }
  _mm_store_ps(ac, a0); _mm_store_ps(ac + 4, a1); _mm_store_ps(ac + 8, a2); _mm_store_ps(ac + 12, a3);
#else
  for (int t = 0; t < n; t += 16)
    for (int l = 0; l < 16; ++l) ac[l] += x[t + l] * y[t + l];
#endif
}
inline void dot16x2(const float* x, const float* z, const float* y, int n, float* ac, float* ad) {
#ifdef __SSE2__
  __m128 a0 = _mm_load_ps(ac), a1 = _mm_load_ps(ac + 4), a2 = _mm_load_ps(ac + 8), a3 = _mm_load_ps(ac + 12);
  __m128 b0 = _mm_load_ps(ad), b1 = _mm_load_ps(ad + 4), b2 = _mm_load_ps(ad + 8), b3 = _mm_load_ps(ad + 12);
  for (int t = 0; t < n; t += 16) {
    const __m128 y0 = _mm_load_ps(y + t), y1 = _mm_load_ps(y + t + 4), y2 = _mm_load_ps(y + t + 8), y3 = _mm_load_ps(y + t + 12);
    a0 = _mm_add_ps(a0, _mm_mul_ps(_mm_load_ps(x + t), y0));
    a1 = _mm_add_ps(a1, _mm_mul_ps(_mm_load_ps(x + t + 4), y1));
    a2 = _mm_add_ps(a2, _mm_mul_ps(_mm_load_ps(x + t + 8), y2));
    a3 = _mm_add_ps(a3, _mm_mul_ps(_mm_load_ps(x + t + 12), y3));
    b0 = _mm_add_ps(b0, _mm_mul_ps(_mm_load_ps(z + t), y0));
    b1 = _mm_add_ps(b1, _mm_mul_ps(_mm_load_ps(z + t + 4), y1));
    b2 = _mm_add_ps(b2, _mm_mul_ps(_mm_load_ps(z + t + 8), y2));
    b3 = _mm_add_ps(b3, _mm_mul_ps(_mm_load_ps(z + t + 12), y3));
  }
  _mm_store_ps(ac, a0); _mm_store_ps(ac + 4, a1); _mm_store_ps(ac + 8, a2); _mm_store_ps(ac + 12, a3);
  _mm_store_ps(ad, b0); _mm_store_ps(ad + 4, b1); _mm_store_ps(ad + 8, b2); _mm_store_ps(ad + 12, b3);
#else
  for (int t = 0; t < n; t += 16)
    for (int l = 0; l < 16; ++l) {
      ac[l] += x[t + l] * y[t + l];
      ad[l] += z[t + l] * y[t + l];
    }
#endif
}

// Cost, J^T J and J^T r of the model at theta (JTJ null: the cost only, from the profile without
// derivatives). Per block of kB samples: distances and table positions (vectorised), the table
// look-ups (scalar), the model, residuals and Jacobian rows in float (vectorised), then J^T J,
// J^T r and the cost as the 66 dot products of the 11 rows (Jacobian + residual), each with 16
// float partial sums (independent SIMD chains, two rows per pass over a third), folded into
// double sums every 8 blocks.
double evaluate(const Samples& S, const Vec7& th, const Vec3& c0, double rmin, double reach, Mat7* JTJ, Vec7* JTr) {
  constexpr int kB = 128, kL = 16;  // block, partial sums per dot product (dot16: kL = 16, kB % kL == 0)
  constexpr int kR = kNp + 1;       // rows: Jacobian 0..9, residual 10
  constexpr int kPairs = kR * (kR + 1) / 2, kFold = 8;
  const bool jac = JTJ != nullptr;
  double H[kPairs] = {0};
  alignas(64) float acc[kPairs][kL];
  std::fill(&acc[0][0], &acc[0][0] + kPairs * kL, 0.0f);
  auto pair = [](int a, int b) { return a * kR - a * (a - 1) / 2 + (b - a); };  // a <= b
  int blocks = 0;
  auto fold = [&] {
    for (int o = 0; o < kPairs; ++o) {
      float h = 0;
      for (int l = 0; l < kL; ++l) h += acc[o][l];
      H[o] += h;
      std::fill(acc[o], acc[o] + kL, 0.0f);
    }
    blocks = 0;
  };
  thread_local ProfileTable table;
  const double oxd = th[0] - c0.x(), oyd = th[1] - c0.y(), ozd = th[2] - c0.z();
  const double off = std::sqrt(oxd * oxd + oyd * oyd + ozd * ozd);
  table.build(th[3], th[4], rmin - off - 1.0, reach + off + 2.0, jac);
  const ProfileTable::Entry* tab = table.t.data();
  const int last = int(table.t.size()) - 2, first = table.first;
  const float ox = float(oxd), oy = float(oyd), oz = float(ozd);
  const float lev = float(th[5] - th[6]), bg = float(th[6]), gx = float(th[7]), gy = float(th[8]), gz = float(th[9]);
  const std::size_t n = S.size();
  alignas(64) float J[kR][kB];
  alignas(64) float D[kB], F[kB], P[kB], Pd[kB], Pr[kB], Ps[kB];
  alignas(64) int I[kB];
  for (std::size_t s0 = 0; s0 < n; s0 += kB) {
    const int m = int(std::min<std::size_t>(kB, n - s0));
    const int mp = (m + kL - 1) / kL * kL;
    const float *ex = S.ex.data() + s0, *ey = S.ey.data() + s0, *ez = S.ez.data() + s0, *gv = S.g.data() + s0, *nbv = S.nb.data() + s0;
    for (int t = 0; t < m; ++t) {
      const float dx = ex[t] - ox, dy = ey[t] - oy, dz = ez[t] - oz;
      D[t] = dx * dx + dy * dy + dz * dz;
    }
    sqrt_in_place(D, m);
    for (int t = 0; t < m; ++t) {
      const float x = D[t] * ProfileTable::kInvStep;
      const int i = std::min(std::max(int(x) - first, 0), last);
      F[t] = x - float(i + first);
      I[t] = i;
    }
    float* r = J[kR - 1];
    if (!jac) {
      for (int t = 0; t < m; ++t) {
        const ProfileTable::Entry& A = tab[I[t]];
        P[t] = A.p + F[t] * A.sp;
      }
      for (int t = 0; t < m; ++t) {
        const float occ = P[t] + nbv[t], c = lev + gx * ex[t] + gy * ey[t] + gz * ez[t];
        r[t] = gv[t] - (bg + c * occ);
      }
      for (int t = m; t < mp; ++t) r[t] = 0.0f;
      dot16(r, r, mp, acc[kPairs - 1]);
      if (++blocks == kFold || s0 + kB >= n) fold();
      continue;
    }
    for (int t = 0; t < m; ++t) {
      const ProfileTable::Entry& A = tab[I[t]];
      const float f = F[t];
      P[t] = A.p + f * A.sp;
      Pd[t] = A.pd + f * A.spd;
      Pr[t] = A.pr + f * A.spr;
      Ps[t] = A.ps + f * A.sps;
    }
    for (int t = 0; t < m; ++t) {
      const float occ = P[t] + nbv[t], c = lev + gx * ex[t] + gy * ey[t] + gz * ez[t];
      const float q = -c * Pd[t] / std::max(D[t], 1e-3f);
      J[0][t] = q * (ex[t] - ox);
      J[1][t] = q * (ey[t] - oy);
      J[2][t] = q * (ez[t] - oz);
      J[3][t] = c * Pr[t];
      J[4][t] = c * Ps[t];
      J[5][t] = occ;
      J[6][t] = 1.0f - occ;
      J[7][t] = ex[t] * occ;
      J[8][t] = ey[t] * occ;
      J[9][t] = ez[t] * occ;
      r[t] = gv[t] - (bg + c * occ);
    }
    for (int a = 0; a < kR; ++a)
      for (int t = m; t < mp; ++t) J[a][t] = 0.0f;
    for (int a = 0; a < kR; a += 2) {
      const float* ja = J[a];
      dot16(ja, ja, mp, acc[pair(a, a)]);
      if (a + 1 == kR) break;
      const float* jc = J[a + 1];
      for (int b = a + 1; b < kR; ++b) dot16x2(ja, jc, J[b], mp, acc[pair(a, b)], acc[pair(a + 1, b)]);
    }
    if (++blocks == kFold || s0 + kB >= n) fold();
  }
  if (jac) {
    int o = 0;
    for (int a = 0; a < kNp; ++a) {
      for (int b = a; b < kNp; ++b, ++o) (*JTJ)(a, b) = (*JTJ)(b, a) = H[o];
      (*JTr)[a] = H[o++];
    }
  }
  return H[kPairs - 1];
}

}  // namespace

std::vector<SphereFit> SphereFitter::compute(const Volume& v, const FitDomain& dom, std::vector<SphereFit> cur,
                                             const std::vector<char>* active) const {
  const int n = int(cur.size());
  if (active && int(active->size()) != n) throw std::invalid_argument("SphereFitter::compute: active mask size");
  // The profile tables below are sized from the radii: a start that no bead of this volume can have
  // (a damaged scan's distance map) is bad input, before anything is allocated from it.
  const double dmax = std::max({v.nx, v.ny, v.nz, 1});
  for (const SphereFit& f : cur)
    if (!(f.radius > 0 && f.radius <= dmax) || !f.centre.allFinite())
      throw InputError("", "a bead start of radius " + std::to_string(f.radius) + " voxels does not fit a " +
                               std::to_string(v.nx) + "x" + std::to_string(v.ny) + "x" + std::to_string(v.nz) +
                               " volume (damaged scan?)");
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
    // Fitting order (results do not depend on it): per colour, the beads to fit in slices of
    // one diameter in z, then y, then by x, so that consecutive fits read overlapping voxel boxes
    // from cache instead of memory.
    std::vector<std::vector<int>> order(n_colours);
    {
      const double D = 2 * rmax;
      std::vector<std::tuple<int, int, double, int>> key;
      key.reserve(n);
      for (int q = 0; q < n; ++q) {
        if (active && !(*active)[q]) continue;
        const Vec3& c = cur[q].centre;
        key.emplace_back(int(std::floor(c.z() / D)), int(std::floor(c.y() / D)), c.x(), q);
      }
      std::sort(key.begin(), key.end());
      for (auto& k : key) order[colour[std::get<3>(k)]].push_back(std::get<3>(k));
    }
    for (int col = 0; col < n_colours; ++col) {
    const int n_col = int(order[col].size());
#pragma omp parallel for schedule(dynamic, 4)
    for (int ob = 0; ob < n_col; ++ob) {
      const int b = order[col][ob];
      const SphereFit& f0 = cur[b];
      const double sg0 = std::clamp(f0.sigma, 0.4, 4.0);
      const double w = shell_k_ > 0 ? shell_k_ * sg0 + shell_extra_ : 1e30;
      const double reach = f0.radius + std::min(3 * sg0 + 1.5, w);
      const double rmin = w < f0.radius ? f0.radius - w : 0.0, rin2 = rmin > 0 ? rmin * rmin : -1.0;
      std::vector<int> nbrs;
      grid.near(f0.centre, [&](int q) {
        if (q != b && (cur[q].centre - f0.centre).norm() < reach + nreach[q]) nbrs.push_back(q);
      });
      const int i0 = std::max(0, int(std::floor(f0.centre.x() - reach))), i1 = std::min(v.nx - 1, int(std::ceil(f0.centre.x() + reach)));
      const int j0 = std::max(0, int(std::floor(f0.centre.y() - reach))), j1 = std::min(v.ny - 1, int(std::ceil(f0.centre.y() + reach)));
      const int k0 = std::max(0, int(std::floor(f0.centre.z() - reach))), k1 = std::min(v.nz - 1, int(std::ceil(f0.centre.z() + reach)));
      const double zoff = v.z0;
      const double cx = f0.centre.x(), cy = f0.centre.y(), cz = f0.centre.z();
      // The voxels with rmin^2 <= |x - c|^2 <= reach^2, row by row: per (j, k) line only the span
      // of the outer sphere, minus the inside of the inner one, stepping by the stride; the domain
      // test only for beads whose reach the excluded region could touch.
      thread_local Samples S;
      S.n = 0;
      S.rows.clear();
      S.reserve(std::size_t(std::max(0, i1 - i0 + 1)) * std::max(0, j1 - j0 + 1) * std::max(0, k1 - k0 + 1));
      const bool check_dom = !dom.ball_usable(cx, cy, cz + zoff, reach + 1.0);
      const double R2 = reach * reach;
      const int st = stride_;
      for (int k = k0; k <= k1; ++k) {
        const double ez = k - cz;
        if (ez * ez > R2) continue;
        for (int j = j0; j <= j1; ++j) {
          const double ey = j - cy, r2 = ey * ey + ez * ez;
          if (r2 > R2) continue;
          // Conservative spans (one voxel of slack); the exact test below decides.
          const double h = std::sqrt(R2 - r2);
          const int ia = std::max(i0, int(std::floor(cx - h)) - 1), ib = std::min(i1, int(std::ceil(cx + h)) + 1);
          int ha = ib + 1, hb = ib;  // voxels surely inside the inner sphere (skipped)
          if (r2 < rin2) {
            const double hin = std::sqrt(rin2 - r2);
            ha = int(std::ceil(cx - hin)) + 1;
            hb = int(std::floor(cx + hin)) - 1;
          }
          const std::size_t begin = S.n;
          int i = ia;
          if (st > 1) i += (st - (ia + j + k) % st) % st;
          for (; i <= ib; i += st) {
            if (i >= ha && i <= hb) {
              i += (hb - i) / st * st;  // the last aligned index in the hole; the loop steps past it
              continue;
            }
            const double ex = i - cx;
            const double e2 = ex * ex + ey * ey + ez * ez;
            if (e2 > R2 || e2 < rin2) continue;
            if (check_dom && !dom.usable(i, j, k + zoff)) continue;
            const std::size_t t = S.n++;
            S.ex[t] = float(ex); S.ey[t] = float(ey); S.ez[t] = float(ez);
            S.g[t] = v.data[v.index(i, j, k)];
            S.nb[t] = 0.0f;
          }
          if (S.n > begin) S.rows.push_back({float(ey), float(ez), int(begin), int(S.n)});
        }
      }
      // Neighbour profile sums, one neighbour at a time over the rows within its reach (rows are
      // in page then row order: ez, then ey non-decreasing).
      const std::size_t ns = S.size();
      for (int q : nbrs) {
        const float qx = float(cur[q].centre.x() - cx), qy = float(cur[q].centre.y() - cy), qz = float(cur[q].centre.z() - cz);
        const float lim2 = float(nreach[q] * nreach[q]);
        const float* tq = ntab[q].data();
        const int tl = int(ntab[q].size()) - 2;
        float* nbv = S.nb.data();
        const float* sx = S.ex.data();
        const float zr = float(nreach[q]);
        auto row = std::lower_bound(S.rows.begin(), S.rows.end(), qz - zr, [](const Samples::Row& r, float z) { return r.ez < z; });
        for (; row != S.rows.end() && row->ez <= qz + zr; ++row) {
          const float ay = row->ey - qy, az = row->ez - qz;
          const float r2 = ay * ay + az * az;
          if (r2 >= lim2) continue;
          // Samples of the row are in increasing x: only those within the chord (half a voxel
          // of slack; the exact test decides).
          const float hx = std::sqrt(lim2 - r2) + 0.5f, xlo = qx - hx, xhi = qx + hx;
          int t = row->begin;
          while (t < row->end && sx[t] < xlo) ++t;
          int te = t;
          while (te < row->end && sx[te] <= xhi) ++te;
          for (; t < te; ++t) {
            const float ax = sx[t] - qx;
            const float d2 = ax * ax + ay * ay + az * az;
            if (d2 >= lim2) continue;
            const float x = std::sqrt(d2) * float(1.0 / kNStep);
            const int e = std::min(int(x), tl);
            nbv[t] += tq[e] + (x - float(e)) * (tq[e + 1] - tq[e]);
          }
        }
      }
      for (std::size_t t = 0; t < ns; ++t) S.nb[t] = std::min(S.nb[t], 1.0f);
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
        // A step below the tolerance ends the fit if it lowers the cost (default 0.001 voxel: far
        // below the noise-limited precision): then J^T J at tn is never used, the cost suffices.
        const double moved = (tn - th).head<4>().norm();
        const bool last_step = moved < tol_;
        const double costn = last_step ? evaluate(S, tn, c0, rmin, reach, nullptr, nullptr) : evaluate(S, tn, c0, rmin, reach, &JTJn, &JTrn);
        if (costn < cost) {
          th = tn; cost = costn;
          if (last_step) { ++it; break; }
          JTJ = JTJn; JTr = JTrn;
          lambda = std::max(1e-7, lambda * 0.3);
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
