// Small helpers for the DEM tests: one- and two-sphere systems with the Table 1 material.
#pragma once
#include "gx/sim/dem_system.hpp"

namespace gx::sim::test {

inline Material table1(double e = 0.6, double mu = 0.0, double E = 63e9) {
  Material m;
  m.youngs_modulus = E;
  m.poisson_ratio = 0.2;
  m.density = 2230.0;
  m.restitution = e;
  m.friction = mu;
  return m;
}

inline SystemParams params(const Material& m, double dt_fraction = 0.02, double gravity = 0.0) {
  SystemParams p;
  p.material = m;
  p.gravity = gravity;
  p.dt = dt_fraction * rayleigh_time(1.15e-3, m);
  p.threads = 1;
  return p;
}

// Container far away: a cylinder of 1 m radius, bottom plate 1 m below.
inline Walls far_walls() {
  Walls w;
  w.cylinder.radius = 1.0;
  return w;
}

}  // namespace gx::sim::test
