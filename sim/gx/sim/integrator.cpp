#include "gx/sim/integrator.hpp"

#include <algorithm>

namespace gx::sim {

double initial_integrate(ParticleData& p, FreeLid& lid, double dt, int threads, const std::vector<double>& reference) {
  const double dtf = 0.5 * dt;
  const long n = static_cast<long>(p.size());
  double* x = p.x.data(); double* y = p.y.data(); double* z = p.z.data();
  double* vx = p.vx.data(); double* vy = p.vy.data(); double* vz = p.vz.data();
  double* wx = p.wx.data(); double* wy = p.wy.data(); double* wz = p.wz.data();
  const double* fx = p.fx.data(); const double* fy = p.fy.data(); const double* fz = p.fz.data();
  const double* tx = p.tx.data(); const double* ty = p.ty.data(); const double* tz = p.tz.data();
  const double* im = p.inv_mass.data(); const double* ii = p.inv_inertia.data();
  const bool check = reference.size() == 3 * static_cast<std::size_t>(n);
  const double* ref = reference.data();
  double moved2 = 0.0;
#pragma omp parallel for schedule(static) num_threads(threads) if (threads > 1) reduction(max : moved2)
  for (long i = 0; i < n; ++i) {
    const double a = dtf * im[i];
    vx[i] += a * fx[i]; vy[i] += a * fy[i]; vz[i] += a * fz[i];
    x[i] += dt * vx[i]; y[i] += dt * vy[i]; z[i] += dt * vz[i];
    const double b = dtf * ii[i];
    wx[i] += b * tx[i]; wy[i] += b * ty[i]; wz[i] += b * tz[i];
    if (check) {
      const double dx = x[i] - ref[3 * i], dy = y[i] - ref[3 * i + 1], dz = z[i] - ref[3 * i + 2];
      moved2 = std::max(moved2, dx * dx + dy * dy + dz * dz);
    }
  }
  if (lid.present) {
    lid.v += dtf * lid.f / lid.mass;
    lid.z += dt * lid.v;
  }
  return moved2;
}

void final_integrate(ParticleData& p, FreeLid& lid, double dt, int threads) {
  const double dtf = 0.5 * dt;
  const long n = static_cast<long>(p.size());
  double* vx = p.vx.data(); double* vy = p.vy.data(); double* vz = p.vz.data();
  double* wx = p.wx.data(); double* wy = p.wy.data(); double* wz = p.wz.data();
  const double* fx = p.fx.data(); const double* fy = p.fy.data(); const double* fz = p.fz.data();
  const double* tx = p.tx.data(); const double* ty = p.ty.data(); const double* tz = p.tz.data();
  const double* im = p.inv_mass.data(); const double* ii = p.inv_inertia.data();
#pragma omp parallel for schedule(static) num_threads(threads) if (threads > 1)
  for (long i = 0; i < n; ++i) {
    const double a = dtf * im[i];
    vx[i] += a * fx[i]; vy[i] += a * fy[i]; vz[i] += a * fz[i];
    const double b = dtf * ii[i];
    wx[i] += b * tx[i]; wy[i] += b * ty[i]; wz[i] += b * tz[i];
  }
  if (lid.present) lid.v += dtf * lid.f / lid.mass;
}

}  // namespace gx::sim
