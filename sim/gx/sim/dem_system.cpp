#include "gx/sim/dem_system.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstring>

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
  const bool mono = mono_ && !p_.x.empty();
  if (params_.model.tangential == TangentialModel::history) {
    if (mono) compute_forces_impl<TangentialModel::history, true>(dth);
    else compute_forces_impl<TangentialModel::history, false>(dth);
  } else {
    if (mono) compute_forces_impl<TangentialModel::none, true>(dth);
    else compute_forces_impl<TangentialModel::none, false>(dth);
  }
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

namespace {

// Per-particle record of the force loop: the state a contact reads, packed so that one pointer
// reaches all of it (the SoA arrays need ~20 live pointers: more than x86-64 has registers, and
// the spills cost more than the contact arithmetic).
constexpr std::size_t kRec = 12;  // x y z r vx vy vz wx wy wz m pad
constexpr std::size_t kBuf = 6;   // fx fy fz tx ty tz

struct KernelArgs {
  const double* rec;
  const uint32_t* start;
  const uint32_t* nbr;
  double* pxi;
  double* wxi;
  std::size_t n;
  ContactModelSpec spec;
  PairCoefficients pp, pw;
  DampingPrefactors dp_pp, dp_pw;
  double reff_pp, dth;
  bool walls_on, lid_on;
  double R, zb, vb, zl, vl;
};

struct KernelAcc {
  double lidf = 0.0, maxov = 0.0;
  std::size_t contacts = 0;
};

// Contact forces of rows [begin, end) of the half list into buf (kBuf per particle). The
// arithmetic and its order are those of the per-contact law (contact_model.hpp).
template <TangentialModel TM, bool Mono>
void force_rows(const KernelArgs& a, std::size_t begin, std::size_t end, double* __restrict buf, KernelAcc& acc) {
  const double* __restrict rec = a.rec;
  const uint32_t* __restrict start = a.start;
  const uint32_t* __restrict nbr = a.nbr;
  double* __restrict pxi = a.pxi;
  double* __restrict wxi = a.wxi;
  const std::size_t n = a.n;
  const ContactModelSpec spec = a.spec;
  const PairCoefficients pp = a.pp, pw = a.pw;
  const DampingPrefactors dp_pp = a.dp_pp, dp_pw = a.dp_pw;
  const double reff_pp = a.reff_pp, dth = a.dth;
  double lidf = acc.lidf, maxov = acc.maxov;
  std::size_t ncontacts = acc.contacts;
  for (std::size_t i = begin; i < end; ++i) {
    const double* ri_rec = rec + kRec * i;
    const double xi_ = ri_rec[0], yi_ = ri_rec[1], zi_ = ri_rec[2], ri = ri_rec[3];
    const double vxi = ri_rec[4], vyi = ri_rec[5], vzi = ri_rec[6];
    const double wxi_ = ri_rec[7], wyi = ri_rec[8], wzi = ri_rec[9], mi = ri_rec[10];
    double fxi = 0, fyi = 0, fzi = 0, txi = 0, tyi = 0, tzi = 0;
    const uint32_t kend = start[i + 1];
    for (uint32_t k = start[i]; k < kend; ++k) {
      const uint32_t j = nbr[k];
      const double* rj_rec = rec + kRec * j;
      const double dx = xi_ - rj_rec[0], dy = yi_ - rj_rec[1], dz = zi_ - rj_rec[2];
      const double rj = rj_rec[3];
      const double rsum = ri + rj;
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
      const double vr[3] = {vxi - rj_rec[4], vyi - rj_rec[5], vzi - rj_rec[6]};
      const double cri = ri - 0.5 * delta, crj = rj - 0.5 * delta;
      double wr[3] = {0, 0, 0};
      if constexpr (TM == TangentialModel::history) {
        wr[0] = cri * wxi_ + crj * rj_rec[7];
        wr[1] = cri * wyi + crj * rj_rec[8];
        wr[2] = cri * wzi + crj * rj_rec[9];
      }
      double f[3], tq[3];
      if constexpr (Mono) {
        hertz_contact<TM>(pp, spec, delta, reff_pp, dp_pp, en, vr, wr, dth, pxi + 3 * k, f, tq);
      } else {
        const double mj = rj_rec[10];
        const DampingPrefactors dp = damping_prefactors(pp, mi * mj / (mi + mj));
        hertz_contact<TM>(pp, spec, delta, ri * rj / rsum, dp, en, vr, wr, dth, pxi + 3 * k, f, tq);
      }
      double* bj = buf + kBuf * j;
      fxi += f[0]; fyi += f[1]; fzi += f[2];
      bj[0] -= f[0]; bj[1] -= f[1]; bj[2] -= f[2];
      if constexpr (TM == TangentialModel::history) {
        txi -= cri * tq[0]; tyi -= cri * tq[1]; tzi -= cri * tq[2];
        bj[3] -= crj * tq[0]; bj[4] -= crj * tq[1]; bj[5] -= crj * tq[2];
      }
      maxov = std::max(maxov, delta);
      ++ncontacts;
    }
    if (a.walls_on) {
      // Three walls in a fixed order (bottom plate, normal +z; cylinder, normal inwards; lid,
      // normal -z), each tested with one compare before any contact work.
      auto forget = [&](int w) {
        if constexpr (TM == TangentialModel::history) {
          double* h = wxi + (static_cast<std::size_t>(w) * n + i) * 3;
          if (h[0] != 0.0 || h[1] != 0.0 || h[2] != 0.0) h[0] = h[1] = h[2] = 0.0;
        }
      };
      auto touch = [&](int w, double delta, const double en[3], double vwall_z) __attribute__((always_inline)) {
        double* h = wxi + (static_cast<std::size_t>(w) * n + i) * 3;
        const double vr[3] = {vxi, vyi, vzi - vwall_z};
        const double cri = ri - 0.5 * delta;
        const double wr[3] = {cri * wxi_, cri * wyi, cri * wzi};
        double f[3], tq[3];
        DampingPrefactors dp = dp_pw;
        if constexpr (!Mono) dp = damping_prefactors(pw, mi);
        hertz_contact<TM>(pw, spec, delta, ri, dp, en, vr, wr, dth, h, f, tq);
        fxi += f[0]; fyi += f[1]; fzi += f[2];
        if constexpr (TM == TangentialModel::history) {
          txi -= cri * tq[0]; tyi -= cri * tq[1]; tzi -= cri * tq[2];
        }
        if (w == kWallLid) lidf -= f[2];
        maxov = std::max(maxov, delta);
      };
      {
        const double delta = ri - (zi_ - a.zb);
        if (delta > 0.0) {
          const double en[3] = {0, 0, 1};
          touch(kWallBottom, delta, en, a.vb);
        } else {
          forget(kWallBottom);
        }
      }
      {
        const double rho2 = xi_ * xi_ + yi_ * yi_;
        bool hit = false;
        if (!(rho2 < (a.R - ri) * (a.R - ri))) {  // near the wall only: no sqrt otherwise
          const double rho = std::sqrt(rho2);
          const double delta = ri - (a.R - rho);
          if (delta > 0.0 && rho > 0.0) {
            const double en[3] = {-xi_ / rho, -yi_ / rho, 0};
            touch(kWallCylinder, delta, en, 0.0);
            hit = true;
          }
        }
        if (!hit) forget(kWallCylinder);
      }
      if (a.lid_on) {
        const double delta = ri - (a.zl - zi_);
        if (delta > 0.0) {
          const double en[3] = {0, 0, -1};
          touch(kWallLid, delta, en, a.vl);
        } else {
          forget(kWallLid);
        }
      }
    }
    double* bi = buf + kBuf * i;
    bi[0] += fxi; bi[1] += fyi; bi[2] += fzi;
    bi[3] += txi; bi[4] += tyi; bi[5] += tzi;
  }
  acc.lidf = lidf;
  acc.maxov = maxov;
  acc.contacts = ncontacts;
}

}  // namespace

template <TangentialModel TM, bool Mono>
void DemSystem::compute_forces_impl(double dth) {
  const std::size_t n = p_.size();
  const int nt = params_.threads;
  if (tbuf_.size() != static_cast<std::size_t>(nt)) tbuf_.assign(nt, {});
  tlid_.assign(nt, 0.0);
  tmax_.assign(nt, 0.0);
  tcontacts_.assign(nt, 0);
  rec_.resize(kRec * n);
  KernelArgs ka;
  ka.rec = rec_.data();
  ka.start = list_.start().data();
  ka.nbr = list_.neighbours().data();
  ka.pxi = hist_.pair_xi.data();
  ka.wxi = hist_.wall_xi.data();
  ka.n = n;
  ka.spec = params_.model;
  ka.pp = pp_;
  ka.pw = pw_;
  // Monodisperse: R*, m* and the damping prefactors are the same for every pair.
  ka.reff_pp = n ? 0.5 * p_.radius[0] : 0.0;
  ka.dp_pp = damping_prefactors(pp_, n ? 0.5 * p_.mass[0] : 0.0);
  ka.dp_pw = damping_prefactors(pw_, n ? p_.mass[0] : 0.0);
  ka.dth = dth;
  ka.walls_on = params_.walls_enabled;
  ka.R = walls_.cylinder.radius;
  ka.zb = walls_.bottom.z(time_);
  ka.vb = walls_.bottom.v(time_);
  ka.lid_on = walls_.lid.present;
  ka.zl = walls_.lid.z;
  ka.vl = walls_.lid.v;
  const double g = params_.gravity, visc = params_.viscous;
  const bool kick = final_kick_;
  const double dtf = 0.5 * params_.dt;
  double* rec = rec_.data();

#pragma omp parallel num_threads(nt) if (nt > 1)
  {
    const int t = omp_get_thread_num();
    const int tn = omp_get_num_threads();
    std::vector<double>& buf = tbuf_[t];
    buf.resize(kBuf * n);
    if (n) std::memset(buf.data(), 0, kBuf * n * sizeof(double));  // all-zero bits == 0.0
    {
      const double* x = p_.x.data(); const double* y = p_.y.data(); const double* z = p_.z.data();
      const double* vx = p_.vx.data(); const double* vy = p_.vy.data(); const double* vz = p_.vz.data();
      const double* wx = p_.wx.data(); const double* wy = p_.wy.data(); const double* wz = p_.wz.data();
      const double* rad = p_.radius.data(); const double* mass = p_.mass.data();
#pragma omp for schedule(static)
      for (long li = 0; li < static_cast<long>(n); ++li) {
        double* q = rec + kRec * static_cast<std::size_t>(li);
        q[0] = x[li]; q[1] = y[li]; q[2] = z[li]; q[3] = rad[li];
        q[4] = vx[li]; q[5] = vy[li]; q[6] = vz[li];
        q[7] = wx[li]; q[8] = wy[li]; q[9] = wz[li];
        q[10] = mass[li]; q[11] = 0.0;
      }
    }
    // Same static row partition as `omp for schedule(static)` (contiguous blocks in thread order).
    const std::size_t chunk = n / static_cast<std::size_t>(tn), extra = n % static_cast<std::size_t>(tn);
    const std::size_t ut = static_cast<std::size_t>(t);
    const std::size_t begin = ut * chunk + std::min(ut, extra);
    const std::size_t end = begin + chunk + (ut < extra ? 1 : 0);
    KernelAcc acc;
    force_rows<TM, Mono>(ka, begin, end, buf.data(), acc);
    tlid_[t] = acc.lidf;
    tmax_[t] = acc.maxov;
    tcontacts_[t] = acc.contacts;
#pragma omp barrier
    // Reduction in thread order (deterministic), plus gravity and the settling damping.
    double* Fx = p_.fx.data(); double* Fy = p_.fy.data(); double* Fz = p_.fz.data();
    double* Tx = p_.tx.data(); double* Ty = p_.ty.data(); double* Tz = p_.tz.data();
    const double* mass = p_.mass.data();
    const double* inv_mass = p_.inv_mass.data(); const double* inv_inertia = p_.inv_inertia.data();
    double* vxm = p_.vx.data(); double* vym = p_.vy.data(); double* vzm = p_.vz.data();
    double* wxm = p_.wx.data(); double* wym = p_.wy.data(); double* wzm = p_.wz.data();
#pragma omp for schedule(static)
    for (long li = 0; li < static_cast<long>(n); ++li) {
      const std::size_t i = static_cast<std::size_t>(li);
      double s[6] = {0, 0, 0, 0, 0, 0};
      for (int u = 0; u < nt; ++u) {
        const double* b = tbuf_[u].data() + kBuf * i;
        for (int c = 0; c < 6; ++c) s[c] += b[c];
      }
      const double m = mass[i];
      Fx[i] = s[0] - visc * m * vxm[i];
      Fy[i] = s[1] - visc * m * vym[i];
      Fz[i] = s[2] - visc * m * vzm[i] - m * g;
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
  if (walls_.lid.present) walls_.lid.f = lf - walls_.lid.mass * g;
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
