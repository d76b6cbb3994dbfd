// The sphere-sphere contact law of contact_model.hpp (hertz_contact) written once over a lane type
// T, so that the force loop evaluates two contacts per SSE2 instruction (T = D2) and the rest one
// at a time (T = double) with the same operations in the same order: every lane of D2 rounds
// exactly as the scalar code (IEEE add/sub/mul/div/sqrt are correctly rounded in both, and
// x86-64-v2 has no FMA to contract them), so the result does not depend on how contacts are paired.
// The branches of the law (slip or stick, limit_force) become per-lane selects.
// Inputs per contact: d = x_i - x_j (m), r_i, r_j (m), v_i - v_j (m/s), w_i, w_j (rad/s), the
// tangential history xi (m, in/out); outputs F on i (N), c_i (e_n x F_t), c_j (e_n x F_t) (N m,
// subtracted from the torques of i and j) and the overlap delta (m).
#pragma once
#include <cmath>

#if defined(__SSE2__)
#include <emmintrin.h>
#define GX_SIM_HAVE_D2 1
#endif
#if defined(__SSE4_1__)
#include <smmintrin.h>  // blendv (x86-64-v2)
#endif

#include "gx/sim/contact_model.hpp"

// The force loop relies on these being inlined: lane structs passed through memory cost more than
// the arithmetic.
#define GX_SIM_INLINE inline __attribute__((always_inline))

namespace gx::sim::batch {

// Scalar lane operations.
GX_SIM_INLINE double vsqrt(double a) { return std::sqrt(a); }
GX_SIM_INLINE double vabs(double a) { return std::fabs(a); }
GX_SIM_INLINE bool vgt(double a, double b) { return a > b; }
GX_SIM_INLINE bool vlt(double a, double b) { return a < b; }
GX_SIM_INLINE bool vne0(double a) { return a != 0.0; }
GX_SIM_INLINE bool vand(bool a, bool b) { return a && b; }
GX_SIM_INLINE double vsel(bool m, double a, double b) { return m ? a : b; }
template <class T>
GX_SIM_INLINE T splat(double a);
template <>
GX_SIM_INLINE double splat<double>(double a) { return a; }

#if GX_SIM_HAVE_D2
// Two doubles, one per contact.
struct D2 {
  __m128d v;
  D2() = default;
  D2(__m128d x) : v(x) {}  // NOLINT: implicit on purpose (operator results)
};
GX_SIM_INLINE D2 operator+(D2 a, D2 b) { return _mm_add_pd(a.v, b.v); }
GX_SIM_INLINE D2 operator-(D2 a, D2 b) { return _mm_sub_pd(a.v, b.v); }
GX_SIM_INLINE D2 operator*(D2 a, D2 b) { return _mm_mul_pd(a.v, b.v); }
GX_SIM_INLINE D2 operator/(D2 a, D2 b) { return _mm_div_pd(a.v, b.v); }
GX_SIM_INLINE D2 operator-(D2 a) { return _mm_xor_pd(a.v, _mm_set1_pd(-0.0)); }
GX_SIM_INLINE D2& operator+=(D2& a, D2 b) { return a = a + b; }
GX_SIM_INLINE D2& operator-=(D2& a, D2 b) { return a = a - b; }
GX_SIM_INLINE D2& operator*=(D2& a, D2 b) { return a = a * b; }
template <>
GX_SIM_INLINE D2 splat<D2>(double a) { return _mm_set1_pd(a); }
GX_SIM_INLINE D2 vsqrt(D2 a) { return _mm_sqrt_pd(a.v); }
GX_SIM_INLINE D2 vabs(D2 a) { return _mm_andnot_pd(_mm_set1_pd(-0.0), a.v); }
struct M2 {
  __m128d v;
};
GX_SIM_INLINE M2 vgt(D2 a, D2 b) { return {_mm_cmpgt_pd(a.v, b.v)}; }
GX_SIM_INLINE M2 vlt(D2 a, D2 b) { return {_mm_cmplt_pd(a.v, b.v)}; }
GX_SIM_INLINE M2 vne0(D2 a) { return {_mm_cmpneq_pd(a.v, _mm_setzero_pd())}; }
GX_SIM_INLINE M2 vand(M2 a, M2 b) { return {_mm_and_pd(a.v, b.v)}; }
GX_SIM_INLINE D2 vsel(M2 m, D2 a, D2 b) {
#if defined(__SSE4_1__)
  return _mm_blendv_pd(b.v, a.v, m.v);
#else
  return _mm_or_pd(_mm_and_pd(m.v, a.v), _mm_andnot_pd(m.v, b.v));
#endif
}

// Four doubles as two SSE2 halves: every operation is issued for both halves back to back, so
// the two dependency chains (sqrt, div: long latencies) overlap in program order.
struct D4 {
  D2 lo, hi;
};
GX_SIM_INLINE D4 operator+(D4 a, D4 b) { return {a.lo + b.lo, a.hi + b.hi}; }
GX_SIM_INLINE D4 operator-(D4 a, D4 b) { return {a.lo - b.lo, a.hi - b.hi}; }
GX_SIM_INLINE D4 operator*(D4 a, D4 b) { return {a.lo * b.lo, a.hi * b.hi}; }
GX_SIM_INLINE D4 operator/(D4 a, D4 b) { return {a.lo / b.lo, a.hi / b.hi}; }
GX_SIM_INLINE D4 operator-(D4 a) { return {-a.lo, -a.hi}; }
template <>
GX_SIM_INLINE D4 splat<D4>(double a) { return {splat<D2>(a), splat<D2>(a)}; }
GX_SIM_INLINE D4 vsqrt(D4 a) { return {vsqrt(a.lo), vsqrt(a.hi)}; }
GX_SIM_INLINE D4 vabs(D4 a) { return {vabs(a.lo), vabs(a.hi)}; }
struct M4 {
  M2 lo, hi;
};
GX_SIM_INLINE M4 vgt(D4 a, D4 b) { return {vgt(a.lo, b.lo), vgt(a.hi, b.hi)}; }
GX_SIM_INLINE M4 vlt(D4 a, D4 b) { return {vlt(a.lo, b.lo), vlt(a.hi, b.hi)}; }
GX_SIM_INLINE M4 vne0(D4 a) { return {vne0(a.lo), vne0(a.hi)}; }
GX_SIM_INLINE M4 vand(M4 a, M4 b) { return {vand(a.lo, b.lo), vand(a.hi, b.hi)}; }
GX_SIM_INLINE D4 vsel(M4 m, D4 a, D4 b) { return {vsel(m.lo, a.lo, b.lo), vsel(m.hi, a.hi, b.hi)}; }
#endif

template <class T>
struct Vec3 {
  T x, y, z;
};

// Coefficients of one pair class, with the constant factors of hertz_contact folded exactly as
// C++ evaluates them there: (4/3 E*) sqrt(R* delta), (8 G*) sqrt(R* delta).
struct BatchCoefficients {
  double kn_c, kt_c, mu;
  // Damping prefactor factors: dn = (-2 sqrt(5/6) beta) sqrt(2 E* m*), dt = (...) sqrt(8 G* m*).
  double dn_c, dn_e, dt_e;
  bool limit_force, tangential_damping;
};
GX_SIM_INLINE BatchCoefficients batch_coefficients(const PairCoefficients& c, const ContactModelSpec& spec) {
  constexpr double kSqrtFiveOverSix = 0.91287092917527685576;
  return {(4.0 / 3.0) * c.e_eff, 8.0 * c.g_eff, c.mu, -2.0 * kSqrtFiveOverSix * c.beta, 2.0 * c.e_eff,
          8.0 * c.g_eff, spec.limit_force, spec.tangential_damping};
}

template <class T>
struct ContactOut {
  Vec3<T> f, ti, tj;  // force on i; c_i (e_n x F_t); c_j (e_n x F_t)
  T delta;
};

// The geometry of a contact in touch: e_n (from i's contact partner towards i), the overlap delta,
// sqrt(R* delta) and its square root (the damping's (R* delta)^(1/4)).
template <class T>
struct ContactGeometry {
  Vec3<T> en;
  T delta, sqrtval, quarter;
};
// Sphere-sphere: d = x_i - x_j, r^2 = |d|^2 < (r_i + r_j)^2.
template <class T>
GX_SIM_INLINE ContactGeometry<T> pair_geometry(Vec3<T> d, T rsq, T ri, T rj, T reff) {
  const T one = splat<T>(1.0);
  const T r = vsqrt(rsq), rinv = one / r;
  ContactGeometry<T> g;
  g.delta = (ri + rj) - r;
  g.en = {d.x * rinv, d.y * rinv, d.z * rinv};
  g.sqrtval = vsqrt(reff * g.delta);
  g.quarter = vsqrt(g.sqrtval);
  return g;
}

// The force of one contact (or two, T = D2; four, T = D4) from its geometry: hertz_contact<TM> of
// contact_model.hpp operation for operation (so the same bits), for spheres and walls alike.
// cri, crj: the contact radii r - delta / 2 (torques c_i (e_n x F_t), c_j (e_n x F_t)); wr:
// c_i w_i + c_j w_j (a wall: c_i w_i); dn, dtp: the damping prefactors (damping_prefactors()).
template <TangentialModel TM, class T, bool SameRadii = false>
GX_SIM_INLINE ContactOut<T> contact_force(const BatchCoefficients& bc, const ContactGeometry<T>& g, T cri, T crj,
                                          Vec3<T> vr, Vec3<T> wr, T dn, T dtp, T dth, Vec3<T>& xi) {
  const T delta = g.delta, sqrtval = g.sqrtval, quarter = g.quarter;
  const Vec3<T> en = g.en;
  const T kn = splat<T>(bc.kn_c) * sqrtval;
  const T gamman = dn * quarter;
  const T vn = vr.x * en.x + vr.y * en.y + vr.z * en.z;
  T fn = kn * delta - gamman * vn;
  const T zero = splat<T>(0.0);
  if (bc.limit_force) fn = vsel(vlt(fn, zero), zero, fn);
  ContactOut<T> o;
  o.delta = delta;
  o.f = {fn * en.x, fn * en.y, fn * en.z};
  if constexpr (TM == TangentialModel::history) {
    const T vt0 = vr.x - vn * en.x, vt1 = vr.y - vn * en.y, vt2 = vr.z - vn * en.z;
    const T vtr0 = vt0 + (en.y * wr.z - en.z * wr.y);
    const T vtr1 = vt1 + (en.z * wr.x - en.x * wr.z);
    const T vtr2 = vt2 + (en.x * wr.y - en.y * wr.x);
    T x0 = xi.x + vtr0 * dth, x1 = xi.y + vtr1 * dth, x2 = xi.z + vtr2 * dth;
    const T rsht = x0 * en.x + x1 * en.y + x2 * en.z;
    x0 = x0 - rsht * en.x;
    x1 = x1 - rsht * en.y;
    x2 = x2 - rsht * en.z;
    const T shrmag = vsqrt(x0 * x0 + x1 * x1 + x2 * x2);
    const T kt = splat<T>(bc.kt_c) * sqrtval;
    const T mkt = -kt;
    T ft0 = mkt * x0, ft1 = mkt * x1, ft2 = mkt * x2;
    const T ft_shear = kt * shrmag;
    const T ft_friction = splat<T>(bc.mu) * vabs(fn);
    // Slip. hertz_contact also tests shrmag != 0 (else F_t = 0): in IEEE arithmetic that case
    // cannot slip, since kt shrmag > mu |F_n| >= 0 needs shrmag != 0 (0 x finite kt = 0, 0 x inf
    // = NaN, and NaN > x is false), so one select per component gives the same bits.
    const auto slip = vgt(ft_shear, ft_friction);
    const T ratio = ft_friction / ft_shear;
    const T s0 = ft0 * ratio, s1 = ft1 * ratio, s2 = ft2 * ratio;
    T st0 = ft0, st1 = ft1, st2 = ft2;
    if (bc.tangential_damping) {
      const T gammat = dtp * quarter;
      st0 = ft0 - gammat * vtr0;
      st1 = ft1 - gammat * vtr1;
      st2 = ft2 - gammat * vtr2;
    }
    ft0 = vsel(slip, s0, st0);
    ft1 = vsel(slip, s1, st1);
    ft2 = vsel(slip, s2, st2);
    xi.x = vsel(slip, x0 * ratio, x0);  // = -F_t / k_t on the Coulomb limit (contact_model.hpp)
    xi.y = vsel(slip, x1 * ratio, x1);
    xi.z = vsel(slip, x2 * ratio, x2);
    o.f.x = o.f.x + ft0;
    o.f.y = o.f.y + ft1;
    o.f.z = o.f.z + ft2;
    const T tq0 = en.y * ft2 - en.z * ft1;
    const T tq1 = en.z * ft0 - en.x * ft2;
    const T tq2 = en.x * ft1 - en.y * ft0;
    o.ti = {cri * tq0, cri * tq1, cri * tq2};
    if constexpr (SameRadii) o.tj = o.ti;  // c_j == c_i: the same products
    else o.tj = {crj * tq0, crj * tq1, crj * tq2};
  } else {
    (void)cri;
    (void)crj;
    (void)wr;
    (void)dtp;
    (void)dth;
    (void)xi;
  }
  return o;
}

// One sphere-sphere contact (or two, T = D2; four, T = D4) in touch: r^2 = |d|^2 < (r_i + r_j)^2.
// reff: the pair's R*. Same arithmetic as dem_system's former per-contact loop plus
// hertz_contact<TM>.
// SameRadii: r_i == r_j for every lane (monodisperse), so c_j == c_i and its torque is c_i's.
template <TangentialModel TM, class T, bool SameRadii = false>
GX_SIM_INLINE ContactOut<T> contact(const BatchCoefficients& bc, Vec3<T> d, T rsq, T ri, T rj, Vec3<T> vr, Vec3<T> wi,
                                    Vec3<T> wj, T reff, T dn, T dtp, T dth, Vec3<T>& xi) {
  const ContactGeometry<T> g = pair_geometry<T>(d, rsq, ri, rj, reff);
  const T half = splat<T>(0.5);
  const T hd = half * g.delta;
  const T cri = ri - hd, crj = SameRadii ? cri : rj - hd;
  Vec3<T> wr{};
  if constexpr (TM == TangentialModel::history)
    wr = {cri * wi.x + crj * wj.x, cri * wi.y + crj * wj.y, cri * wi.z + crj * wj.z};
  return contact_force<TM, T, SameRadii>(bc, g, cri, crj, vr, wr, dn, dtp, dth, xi);
}

// R* = r_i r_j / (r_i + r_j) and the damping prefactors of m* = m_i m_j / (m_i + m_j), as
// damping_prefactors() (polydisperse beds).
template <class T>
GX_SIM_INLINE void pair_reff_damping(const BatchCoefficients& bc, T ri, T rj, T mi, T mj, T& reff, T& dn, T& dt) {
  reff = ri * rj / (ri + rj);
  const T meff = mi * mj / (mi + mj);
  const T c = splat<T>(bc.dn_c);
  dn = c * vsqrt(splat<T>(bc.dn_e) * meff);
  dt = c * vsqrt(splat<T>(bc.dt_e) * meff);
}

}  // namespace gx::sim::batch
