// Material constants and the effective quantities of the Hertz-Mindlin contact law as LIGGGHTS 3.8
// (`pair_style gran model hertz tangential history`, normal_model_hertz.h, global_properties.cpp)
// defines them. SI units throughout.
//
//   E*  = 1 / ((1 - nu_i^2)/E_i + (1 - nu_j^2)/E_j)                      (Yeff)
//   G*  = 1 / (2 (2 - nu_i)(1 + nu_i)/E_i + 2 (2 - nu_j)(1 + nu_j)/E_j)  (Geff)
//   R*  = r_i r_j / (r_i + r_j)   (wall: r_i),   m* = m_i m_j / (m_i + m_j)   (wall: m_i)
//   beta = ln e / sqrt(ln^2 e + pi^2)
//   S_n = 2 E* sqrt(R* delta),  S_t = 8 G* sqrt(R* delta)
//   k_n = 4/3 E* sqrt(R* delta),  k_t = S_t
//   gamma_n = -2 sqrt(5/6) beta sqrt(S_n m*),  gamma_t = -2 sqrt(5/6) beta sqrt(S_t m*)
// Walls are made of the same material as the spheres (the paper's container: same E, nu, e, mu).
#pragma once
#include <cmath>

namespace gx::sim {

struct Material {
  double youngs_modulus = 63e9;  // E (Pa), Table 1
  double poisson_ratio = 0.2;    // nu, Table 1
  double density = 2230.0;       // rho (kg/m^3), Table 1
  double restitution = 0.6;      // e, Table 1
  double friction = 0.0;         // mu (sliding), Table 1: 0, 0.2, 0.5
};

inline constexpr double kPi = 3.14159265358979323846;

inline double effective_youngs_modulus(const Material& a, const Material& b) {
  return 1.0 / ((1.0 - a.poisson_ratio * a.poisson_ratio) / a.youngs_modulus +
                (1.0 - b.poisson_ratio * b.poisson_ratio) / b.youngs_modulus);
}
inline double effective_shear_modulus(const Material& a, const Material& b) {
  return 1.0 / (2.0 * (2.0 - a.poisson_ratio) * (1.0 + a.poisson_ratio) / a.youngs_modulus +
                2.0 * (2.0 - b.poisson_ratio) * (1.0 + b.poisson_ratio) / b.youngs_modulus);
}
// LIGGGHTS betaeff; 0 for e = 1 (no damping). e must be in (0, 1].
inline double restitution_beta(double e) {
  if (e >= 1.0) return 0.0;
  const double l = std::log(e);
  return l / std::sqrt(l * l + kPi * kPi);
}

// Shear modulus of one material, G = E / (2 (1 + nu)).
inline double shear_modulus(const Material& m) { return m.youngs_modulus / (2.0 * (1.0 + m.poisson_ratio)); }

// Rayleigh time T_R = pi r sqrt(rho / G) / (0.1631 nu + 0.8766) (s): the time step bound of DEM
// practice (LIGGGHTS warns when dt exceeds a fraction of it).
inline double rayleigh_time(double radius, const Material& m) {
  return kPi * radius * std::sqrt(m.density / shear_modulus(m)) / (0.1631 * m.poisson_ratio + 0.8766);
}

// Undamped Hertz impact at normal relative speed v: maximum overlap
// delta_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5) (m) and contact duration
// t_c = 2 I delta_max / v with I = int_0^1 (1 - x^(5/2))^(-1/2) dx = (2/5) B(2/5, 1/2) = 1.4716...
inline double hertz_max_overlap(double m_eff, double r_eff, double e_eff, double v) {
  return std::pow(15.0 * m_eff * v * v / (16.0 * e_eff * std::sqrt(r_eff)), 0.4);
}
inline double hertz_duration_integral() {
  return 0.4 * std::tgamma(0.4) * std::tgamma(0.5) / std::tgamma(0.9);
}
inline double hertz_contact_duration(double m_eff, double r_eff, double e_eff, double v) {
  return 2.0 * hertz_duration_integral() * hertz_max_overlap(m_eff, r_eff, e_eff, v) / v;
}

}  // namespace gx::sim
