// One sphere-sphere or sphere-wall contact of LIGGGHTS 3.8 `pair_style gran model hertz tangential
// history` (normal_model_hertz.h x tangential_model_history.h, surface_model_default.h), composed
// from a normal part (Hertz spring + viscoelastic dashpot) and a tangential part (none, or the
// Mindlin spring with contact history, Coulomb-limited, damped while sticking).
//
//   F_n   = k_n delta - gamma_n v_n                      (paper eq 1; v_n = (v_i - v_j).e_n < 0 approaching)
//   xi   += v_t,rel dt, then projected onto the tangent plane (rotation of the history)
//   F_t   = -k_t xi; if |F_t| > mu |F_n|: F_t *= mu|F_n|/|F_t|, xi = -F_t/k_t; else F_t -= gamma_t v_t,rel
//   v_t,rel = v_t + e_n x (c_i w_i + c_j w_j),  c = r - delta/2 (contact radius, LIGGGHTS cri/crj)
//   torque_i = -c_i e_n x F_t,  torque_j = -c_j e_n x F_t
// k_n, gamma_n, k_t, gamma_t: see material.hpp. e_n points from j (or the wall) to i.
// Like LIGGGHTS (limitForce off by default), F_n may turn slightly attractive at the end of a
// damped contact; `limit_force` clamps it at 0.
#pragma once
#include <cmath>
#include <string>

namespace gx::sim {

enum class NormalModel { hertz };
enum class TangentialModel { none, history };

// The explicit model table: names as in LIGGGHTS (`model hertz tangential history`).
struct ContactModelSpec {
  NormalModel normal = NormalModel::hertz;
  TangentialModel tangential = TangentialModel::history;
  bool tangential_damping = true;  // LIGGGHTS default: tangential_damping on
  bool limit_force = false;        // LIGGGHTS default: limitForce off
};
// Throws gx::UsageError naming the unknown model.
NormalModel parse_normal_model(const std::string& name);
TangentialModel parse_tangential_model(const std::string& name);
const char* normal_model_name(NormalModel m);
const char* tangential_model_name(TangentialModel m);

// Per interaction class (sphere-sphere, sphere-wall): E*, G*, beta, mu.
struct PairCoefficients {
  double e_eff = 0, g_eff = 0, beta = 0, mu = 0;
};

// Computes the contact force on i (f, N) and the vector e_n x F_t (tq, N) whose scaled negatives are
// the torques, and updates the tangential history xi (m). delta > 0 (m), en unit (j -> i),
// vr = v_i - v_j (m/s), wr = c_i w_i + c_j w_j (m/s), dp = damping_prefactors(c, m*). Returns F_n (N).
// Damping prefactors, so that gamma_n = dn sqrt(sqrt(R* delta)) and gamma_t = dt sqrt(sqrt(R* delta)):
// gamma_n = -2 sqrt(5/6) beta sqrt(S_n m*) = -2 sqrt(5/6) beta sqrt(2 E* m*) (R* delta)^(1/4), same for t
// with 8 G*. Precomputed per pair type for monodisperse beds (one sqrt less per contact).
struct DampingPrefactors {
  double dn = 0, dt = 0;
};
inline DampingPrefactors damping_prefactors(const PairCoefficients& c, double m_eff) {
  constexpr double kSqrtFiveOverSix = 0.91287092917527685576;
  return {-2.0 * kSqrtFiveOverSix * c.beta * std::sqrt(2.0 * c.e_eff * m_eff),
          -2.0 * kSqrtFiveOverSix * c.beta * std::sqrt(8.0 * c.g_eff * m_eff)};
}

template <TangentialModel TM>
inline double hertz_contact(const PairCoefficients& c, const ContactModelSpec& spec, double delta, double r_eff,
                            const DampingPrefactors& dp, const double en[3], const double vr[3], const double wr[3],
                            double dt, double xi[3], double f[3], double tq[3]) {
  const double sqrtval = std::sqrt(r_eff * delta);
  const double quarter = std::sqrt(sqrtval);
  const double kn = (4.0 / 3.0) * c.e_eff * sqrtval;
  const double gamman = dp.dn * quarter;
  const double vn = vr[0] * en[0] + vr[1] * en[1] + vr[2] * en[2];
  double fn = kn * delta - gamman * vn;
  if (spec.limit_force && fn < 0.0) fn = 0.0;
  f[0] = fn * en[0];
  f[1] = fn * en[1];
  f[2] = fn * en[2];
  tq[0] = tq[1] = tq[2] = 0.0;
  if constexpr (TM == TangentialModel::history) {
    const double vt0 = vr[0] - vn * en[0], vt1 = vr[1] - vn * en[1], vt2 = vr[2] - vn * en[2];
    // Contact-point velocity of i relative to j: v_t + e_n x (c_i w_i + c_j w_j).
    const double vtr0 = vt0 + (en[1] * wr[2] - en[2] * wr[1]);
    const double vtr1 = vt1 + (en[2] * wr[0] - en[0] * wr[2]);
    const double vtr2 = vt2 + (en[0] * wr[1] - en[1] * wr[0]);
    xi[0] += vtr0 * dt;
    xi[1] += vtr1 * dt;
    xi[2] += vtr2 * dt;
    const double rsht = xi[0] * en[0] + xi[1] * en[1] + xi[2] * en[2];
    xi[0] -= rsht * en[0];
    xi[1] -= rsht * en[1];
    xi[2] -= rsht * en[2];
    const double shrmag = std::sqrt(xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2]);
    const double kt = 8.0 * c.g_eff * sqrtval;
    double ft0 = -kt * xi[0], ft1 = -kt * xi[1], ft2 = -kt * xi[2];
    const double ft_shear = kt * shrmag;
    const double ft_friction = c.mu * std::fabs(fn);
    if (ft_shear > ft_friction) {
      if (shrmag != 0.0) {
        const double ratio = ft_friction / ft_shear;
        ft0 *= ratio;
        ft1 *= ratio;
        ft2 *= ratio;
        // LIGGGHTS writes xi = -F_t / k_t; that is xi * ratio exactly (F_t = -k_t xi ratio),
        // without three divisions per contact; the two differ by rounding only.
        xi[0] *= ratio;
        xi[1] *= ratio;
        xi[2] *= ratio;
      } else {
        ft0 = ft1 = ft2 = 0.0;
      }
    } else if (spec.tangential_damping) {
      const double gammat = dp.dt * quarter;
      ft0 -= gammat * vtr0;
      ft1 -= gammat * vtr1;
      ft2 -= gammat * vtr2;
    }
    f[0] += ft0;
    f[1] += ft1;
    f[2] += ft2;
    tq[0] = en[1] * ft2 - en[2] * ft1;
    tq[1] = en[2] * ft0 - en[0] * ft2;
    tq[2] = en[0] * ft1 - en[1] * ft0;
  } else {
    (void)wr;
    (void)dt;
    (void)xi;
  }
  return fn;
}

// Elastic energy stored in a Hertz contact, U = (8/15) E* sqrt(R*) delta^(5/2) (J).
inline double hertz_elastic_energy(double e_eff, double r_eff, double delta) {
  return (8.0 / 15.0) * e_eff * std::sqrt(r_eff) * std::pow(delta, 2.5);
}

}  // namespace gx::sim
