#include "gx/sim/dem_system.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>

#include "gx/errors.hpp"
#include "gx/sim/integrator.hpp"

namespace gx::sim {

DemSystem::DemSystem(SystemParams params, Walls walls) : params_(params), walls_(walls) {
  if (!(params_.dt > 0.0)) throw UsageError("time step must be > 0");
  if (params_.threads < 1) throw UsageError("threads must be >= 1");
  const Material& m = params_.material;
  pp_.e_eff = effective_youngs_modulus(m, m);
  pp_.g_eff = effective_shear_modulus(m, m);
  pp_.beta = restitution_beta(m.restitution);
  pp_.mu = m.friction;
  pw_ = pp_;  // walls of the same material
  if (m.friction == 0.0) params_.model.tangential = TangentialModel::none;  // F_t == 0 exactly (LIGGGHTS: mu|Fn| = 0)
}

void DemSystem::set_threads(int t) {
  if (t < 1) throw UsageError("threads must be >= 1");
  params_.threads = t;
}

void DemSystem::initialise() {
  const std::size_t n = p_.size();
  if (params_.skin <= 0.0) {
    double rmax = 0.0;
    for (double r : p_.radius) rmax = std::max(rmax, r);
    params_.skin = 0.2 * rmax;
  }
  list_.set_skin(params_.skin);
  update_uniformity();
  if (hist_.wall_xi.size() != static_cast<std::size_t>(kWallCount) * 3 * n) hist_.resize_particles(n);
  rebuild();
  compute_forces(false);
}

void DemSystem::update_uniformity() {
  mono_ = true;
  for (std::size_t i = 1; i < p_.size() && mono_; ++i) mono_ = p_.radius[i] == p_.radius[0] && p_.mass[i] == p_.mass[0];
}

void DemSystem::rebuild() {
  const std::vector<uint32_t> order = list_.spatial_order(p_);
  bool identity = true;
  for (std::size_t k = 0; k < order.size(); ++k)
    if (order[k] != k) {
      identity = false;
      break;
    }
  const std::vector<uint32_t> old_start = list_.start(), old_nbr = list_.neighbours();
  if (!identity) {
    p_.permute(order);
    hist_.permute_walls(order);
  }
  list_.build(p_);
  if (params_.model.tangential == TangentialModel::history) {
    std::vector<uint32_t> perm = order;
    hist_.remap_pairs(old_start, old_nbr, list_.start(), list_.neighbours(), perm);
  } else {
    hist_.pair_xi.clear();
  }
}

void DemSystem::compute_forces(bool advance_history) {
  const double dth = advance_history ? params_.dt : 0.0;
  if (params_.model.tangential == TangentialModel::history)
    compute_forces_impl<TangentialModel::history>(dth);
  else
    compute_forces_impl<TangentialModel::none>(dth);
}

void DemSystem::step() {
  const double moved2 = initial_integrate(p_, walls_.lid, params_.dt, params_.threads, list_.reference_mut());
  time_ += params_.dt;
  ++step_;
  if (moved2 > 0.25 * list_.skin() * list_.skin() || list_.reference_mut().size() != 3 * p_.size()) rebuild();
  // Forces at t + dt with the second half-kick fused into the reduction pass.
  final_kick_ = true;
  compute_forces(true);
  final_kick_ = false;
  if (walls_.lid.present) walls_.lid.v += 0.5 * params_.dt * walls_.lid.f / walls_.lid.mass;
}

template <TangentialModel TM>
void DemSystem::compute_forces_impl(double dth) {
  const std::size_t n = p_.size();
  const int nt = params_.threads;
  if (tbuf_.size() != static_cast<std::size_t>(nt)) tbuf_.assign(nt, {});
  tlid_.assign(nt, 0.0);
  tmax_.assign(nt, 0.0);
  tcontacts_.assign(nt, 0);
  const double* x = p_.x.data(); const double* y = p_.y.data(); const double* z = p_.z.data();
  const double* vx = p_.vx.data(); const double* vy = p_.vy.data(); const double* vz = p_.vz.data();
  const double* wx = p_.wx.data(); const double* wy = p_.wy.data(); const double* wz = p_.wz.data();
  const double* rad = p_.radius.data(); const double* mass = p_.mass.data();
  const uint32_t* start = list_.start().data();
  const uint32_t* nbr = list_.neighbours().data();
  double* pxi = hist_.pair_xi.data();
  double* wxi = hist_.wall_xi.data();
  const ContactModelSpec spec = params_.model;
  const PairCoefficients pp = pp_, pw = pw_;
  const bool walls_on = params_.walls_enabled;
  const double R = walls_.cylinder.radius;
  const double zb = walls_.bottom.z(time_), vb = walls_.bottom.v(time_);
  const bool lid_on = walls_.lid.present;
  const double zl = walls_.lid.z, vl = walls_.lid.v;
  const double g = params_.gravity, visc = params_.viscous;
  const bool kick = final_kick_;
  // Monodisperse: R*, m* and the damping prefactors are the same for every pair.
  const bool mono = mono_ && n > 0;
  const double reff_pp = n ? 0.5 * rad[0] : 0.0;
  const DampingPrefactors dp_pp = damping_prefactors(pp_, n ? 0.5 * mass[0] : 0.0);
  const DampingPrefactors dp_pw = damping_prefactors(pw_, n ? mass[0] : 0.0);
  const double dtf = 0.5 * params_.dt;
  const double* inv_mass = p_.inv_mass.data(); const double* inv_inertia = p_.inv_inertia.data();
  double* vxm = p_.vx.data(); double* vym = p_.vy.data(); double* vzm = p_.vz.data();
  double* wxm = p_.wx.data(); double* wym = p_.wy.data(); double* wzm = p_.wz.data();
  const double rin2_base = R;  // cylinder pre-test below
  (void)rin2_base;

#pragma omp parallel num_threads(nt) if (nt > 1)
  {
    const int t = omp_get_thread_num();
    std::vector<double>& buf = tbuf_[t];
    buf.assign(6 * n, 0.0);
    double* fx = buf.data(); double* fy = fx + n; double* fz = fy + n;
    double* tx = fz + n; double* ty = tx + n; double* tz = ty + n;
    double lidf = 0.0, maxov = 0.0;
    std::size_t ncontacts = 0;
#pragma omp for schedule(static)
    for (long li = 0; li < static_cast<long>(n); ++li) {
      const std::size_t i = static_cast<std::size_t>(li);
      const double xi_ = x[i], yi_ = y[i], zi_ = z[i], ri = rad[i], mi = mass[i];
      double fxi = 0, fyi = 0, fzi = 0, txi = 0, tyi = 0, tzi = 0;
      for (uint32_t k = start[i]; k < start[i + 1]; ++k) {
        const uint32_t j = nbr[k];
        const double dx = xi_ - x[j], dy = yi_ - y[j], dz = zi_ - z[j];
        const double rsum = ri + rad[j];
        const double rsq = dx * dx + dy * dy + dz * dz;
        if (rsq >= rsum * rsum) {
          // Contact lost: forget its history (read first: most entries are zero already).
          if constexpr (TM == TangentialModel::history)
            if (pxi[3 * k] != 0.0 || pxi[3 * k + 1] != 0.0 || pxi[3 * k + 2] != 0.0)
              pxi[3 * k] = pxi[3 * k + 1] = pxi[3 * k + 2] = 0.0;
          continue;
        }
        const double r = std::sqrt(rsq), rinv = 1.0 / r;
        const double delta = rsum - r;
        const double en[3] = {dx * rinv, dy * rinv, dz * rinv};
        const double vr[3] = {vx[i] - vx[j], vy[i] - vy[j], vz[i] - vz[j]};
        const double rj = rad[j], mj = mass[j];
        const double cri = ri - 0.5 * delta, crj = rj - 0.5 * delta;
        double wr[3] = {0, 0, 0};
        if constexpr (TM == TangentialModel::history) {
          wr[0] = cri * wx[i] + crj * wx[j];
          wr[1] = cri * wy[i] + crj * wy[j];
          wr[2] = cri * wz[i] + crj * wz[j];
        }
        double f[3], tq[3];
        if (mono) {
          hertz_contact<TM>(pp, spec, delta, reff_pp, dp_pp, en, vr, wr, dth, pxi + 3 * k, f, tq);
        } else {
          const DampingPrefactors dp = damping_prefactors(pp, mi * mj / (mi + mj));
          hertz_contact<TM>(pp, spec, delta, ri * rj / rsum, dp, en, vr, wr, dth, pxi + 3 * k, f, tq);
        }
        fxi += f[0]; fyi += f[1]; fzi += f[2];
        fx[j] -= f[0]; fy[j] -= f[1]; fz[j] -= f[2];
        if constexpr (TM == TangentialModel::history) {
          txi -= cri * tq[0]; tyi -= cri * tq[1]; tzi -= cri * tq[2];
          tx[j] -= crj * tq[0]; ty[j] -= crj * tq[1]; tz[j] -= crj * tq[2];
        }
        maxov = std::max(maxov, delta);
        ++ncontacts;
      }
      if (walls_on) {
        // Three walls: bottom plate (normal +z), cylinder (normal inwards), lid (normal -z).
        for (int w = 0; w < kWallCount; ++w) {
          double delta, en[3], vwall_z = 0.0;
          if (w == kWallBottom) {
            delta = ri - (zi_ - zb);
            en[0] = 0; en[1] = 0; en[2] = 1;
            vwall_z = vb;
          } else if (w == kWallCylinder) {
            const double rho2 = xi_ * xi_ + yi_ * yi_;
            if (rho2 < (R - ri) * (R - ri)) {  // far from the wall: no sqrt
              if constexpr (TM == TangentialModel::history) {
                double* h = wxi + (static_cast<std::size_t>(w) * n + i) * 3;
                if (h[0] != 0.0 || h[1] != 0.0 || h[2] != 0.0) h[0] = h[1] = h[2] = 0.0;
              }
              continue;
            }
            const double rho = std::sqrt(rho2);
            delta = ri - (R - rho);
            if (delta > 0.0 && rho > 0.0) {
              en[0] = -xi_ / rho; en[1] = -yi_ / rho; en[2] = 0;
            } else {
              delta = -1.0;
            }
          } else {
            if (!lid_on) break;
            delta = ri - (zl - zi_);
            en[0] = 0; en[1] = 0; en[2] = -1;
            vwall_z = vl;
          }
          double* h = wxi + (static_cast<std::size_t>(w) * n + i) * 3;
          if (delta <= 0.0) {
            if constexpr (TM == TangentialModel::history)
              if (h[0] != 0.0 || h[1] != 0.0 || h[2] != 0.0) h[0] = h[1] = h[2] = 0.0;
            continue;
          }
          const double vr[3] = {vx[i], vy[i], vz[i] - vwall_z};
          const double cri = ri - 0.5 * delta;
          const double wr[3] = {cri * wx[i], cri * wy[i], cri * wz[i]};
          double f[3], tq[3];
          const DampingPrefactors dp = mono ? dp_pw : damping_prefactors(pw, mi);
          hertz_contact<TM>(pw, spec, delta, ri, dp, en, vr, wr, dth, h, f, tq);
          fxi += f[0]; fyi += f[1]; fzi += f[2];
          if constexpr (TM == TangentialModel::history) {
            txi -= cri * tq[0]; tyi -= cri * tq[1]; tzi -= cri * tq[2];
          }
          if (w == kWallLid) lidf -= f[2];
          maxov = std::max(maxov, delta);
        }
      }
      fx[i] += fxi; fy[i] += fyi; fz[i] += fzi;
      tx[i] += txi; ty[i] += tyi; tz[i] += tzi;
    }
    tlid_[t] = lidf;
    tmax_[t] = maxov;
    tcontacts_[t] = ncontacts;
    // Reduction in thread order (deterministic), plus gravity and the settling damping.
    double* Fx = p_.fx.data(); double* Fy = p_.fy.data(); double* Fz = p_.fz.data();
    double* Tx = p_.tx.data(); double* Ty = p_.ty.data(); double* Tz = p_.tz.data();
#pragma omp for schedule(static)
    for (long li = 0; li < static_cast<long>(n); ++li) {
      const std::size_t i = static_cast<std::size_t>(li);
      double s[6] = {0, 0, 0, 0, 0, 0};
      for (int u = 0; u < nt; ++u) {
        const double* b = tbuf_[u].data();
        for (int c = 0; c < 6; ++c) s[c] += b[c * n + i];
      }
      const double m = mass[i];
      Fx[i] = s[0] - visc * m * vx[i];
      Fy[i] = s[1] - visc * m * vy[i];
      Fz[i] = s[2] - visc * m * vz[i] - m * g;
      Tx[i] = s[3]; Ty[i] = s[4]; Tz[i] = s[5];
      if (kick) {
        // Second half of velocity Verlet (integrator.hpp), fused here to save a pass.
        const double a = dtf * inv_mass[i], b = dtf * inv_inertia[i];
        vxm[i] += a * Fx[i]; vym[i] += a * Fy[i]; vzm[i] += a * Fz[i];
        wxm[i] += b * Tx[i]; wym[i] += b * Ty[i]; wzm[i] += b * Tz[i];
      }
    }
  }
  double lf = 0.0;
  stats_.max_overlap = 0.0;
  stats_.contacts = 0;
  for (int u = 0; u < nt; ++u) {
    lf += tlid_[u];
    stats_.max_overlap = std::max(stats_.max_overlap, tmax_[u]);
    stats_.contacts += tcontacts_[u];
  }
  if (lid_on) walls_.lid.f = lf - walls_.lid.mass * g;
}

double DemSystem::translational_kinetic_energy() const {
  double e = 0.0;
  for (std::size_t i = 0; i < p_.size(); ++i)
    e += 0.5 * p_.mass[i] * (p_.vx[i] * p_.vx[i] + p_.vy[i] * p_.vy[i] + p_.vz[i] * p_.vz[i]);
  return e;
}

double DemSystem::kinetic_energy() const {
  double e = translational_kinetic_energy();
  for (std::size_t i = 0; i < p_.size(); ++i)
    e += 0.5 / p_.inv_inertia[i] * (p_.wx[i] * p_.wx[i] + p_.wy[i] * p_.wy[i] + p_.wz[i] * p_.wz[i]);
  return e;
}

}  // namespace gx::sim
