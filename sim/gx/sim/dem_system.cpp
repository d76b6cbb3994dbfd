#include "gx/sim/dem_system.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <thread>

#include "gx/errors.hpp"
#include "gx/sim/contact_batch.hpp"

namespace gx::sim {

namespace {
// Per-particle record of the force loop: the state a contact reads, packed so that one pointer
// reaches all of it (the SoA arrays need ~20 live pointers: more than x86-64 has registers, and
// the spills cost more than the contact arithmetic). Field pairs (x y)(z r)(vx vy)(vz wx)(wy wz)
// (m pad) are what the two-lane loads of the force loop transpose. Written by the first half of
// velocity Verlet (so that the force loop needs no packing pass of its own), or packed from the
// arrays when something else changed them.
// Two parts: positions (x y z r, 32 bytes: what the pair test of every list pair reads) and the
// rest (vx vy vz wx wy wz m pad, one 64-byte line: read by contacts only).
constexpr std::size_t kRecP = 4;  // x y z r
constexpr std::size_t kRecV = 8;  // vx vy vz wx wy wz m pad
// Layout of rec_: 64-byte aligned P part of n records, then the V part, also aligned.
inline double* align64(double* p) {
  return reinterpret_cast<double*>((reinterpret_cast<std::uintptr_t>(p) + 63) & ~static_cast<std::uintptr_t>(63));
}
inline std::size_t rec_doubles(std::size_t n) { return (kRecP + kRecV) * n + 16; }
inline double* rec_p(std::vector<double>& rec) { return align64(rec.data()); }
inline double* rec_v(std::vector<double>& rec, std::size_t n) { return align64(rec_p(rec) + kRecP * n); }
constexpr std::size_t kBuf = 6;   // fx fy fz tx ty tz
}  // namespace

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
  part_.clear();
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
  rec_static_ok_ = false;
  rec_fresh_ = false;
  mono_ = true;
  for (std::size_t i = 1; i < p_.size() && mono_; ++i) mono_ = p_.radius[i] == p_.radius[0] && p_.mass[i] == p_.mass[0];
}

// Positions, velocities and angular velocities back from the records into the particle arrays,
// after passes that wrote only the records. Forces and torques are not copied back: only the
// last (not fused) pass of run() leaves them for the next run(), and it writes them itself.
void DemSystem::sync_arrays_from_records() {
  if (!arrays_stale_) return;
  arrays_stale_ = false;
  const std::size_t n = p_.size();
  const double* recp = rec_p(rec_);
  const double* recv = rec_v(rec_, n);
  const bool rot = params_.model.tangential == TangentialModel::history;
  for (std::size_t i = 0; i < n; ++i) {
    const double* q = recp + kRecP * i;
    const double* u = recv + kRecV * i;
    p_.x[i] = q[0]; p_.y[i] = q[1]; p_.z[i] = q[2];
    p_.vx[i] = u[0]; p_.vy[i] = u[1]; p_.vz[i] = u[2];
    if (rot) {
      p_.wx[i] = u[3]; p_.wy[i] = u[4]; p_.wz[i] = u[5];
    }
  }
}

void DemSystem::rebuild() {
  inner_valid_ = false;
  sync_arrays_from_records();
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
    rec_static_ok_ = false;
  }
  rec_fresh_ = false;
  list_.build(p_);
  if (params_.model.tangential == TangentialModel::history) {
    std::vector<uint32_t> perm = order;
    hist_.remap_pairs(old_start, old_nbr, list_.start(), list_.neighbours(), perm);
  } else {
    hist_.pair_xi.clear();
  }
  refresh_list_state();
}

// Rows of the force loop per thread, contiguous in thread order. Contacts can sit mostly in one
// part of the bed (the bottom of a settling or shaken bed), where equal row counts left one of two
// threads idle most of the time: every kRebalanceSteps steps the boundaries move so that each
// thread gets the same estimated cost (list pairs plus a weight per sphere and wall contact) of
// the evaluation just done. The estimate counts only what the state fixes (not what the inner
// list skipped), so runs stay deterministic, run(k) equals k x step(), and the checkpoint keeps the
// partition for resume.
void DemSystem::compute_partition() {
  const std::size_t n = p_.size();
  const std::size_t nt = static_cast<std::size_t>(params_.threads);
  part_.assign(nt + 1, 0);
  const std::size_t chunk = n / nt, extra = n % nt;
  for (std::size_t t = 1; t <= nt; ++t) part_[t] = static_cast<uint32_t>(t * chunk + std::min(t, extra));
  inner_valid_ = false;
}

void DemSystem::rebalance_partition() {
  const std::size_t nt = static_cast<std::size_t>(params_.threads);
  double total = 0.0;
  for (std::size_t t = 0; t < nt; ++t)
    for (double c : tscratch_[t].bcost) total += c;
  if (!(total > 0.0)) return;
  std::vector<uint32_t> next(nt + 1, 0);
  next[nt] = part_[nt];
  double cum = 0.0;
  std::size_t t_next = 1;
  for (std::size_t t = 0; t < nt && t_next < nt; ++t) {
    const ContactScratch& sc = tscratch_[t];
    for (std::size_t b = 0; b < sc.bcost.size() && t_next < nt; ++b) {
      const double c = sc.bcost[b];
      while (t_next < nt && cum + c >= total * static_cast<double>(t_next) / static_cast<double>(nt)) {
        const double f = c > 0 ? (total * static_cast<double>(t_next) / static_cast<double>(nt) - cum) / c : 0.0;
        const uint32_t r0 = sc.brow[b], r1 = sc.brow[b + 1];
        next[t_next] = r0 + static_cast<uint32_t>(f * static_cast<double>(r1 - r0));
        ++t_next;
      }
      cum += c;
    }
  }
  for (; t_next < nt; ++t_next) next[t_next] = next[nt];
  for (std::size_t t = 1; t <= nt; ++t) next[t] = std::max(next[t], next[t - 1]);
  if (next != part_) {
    part_.swap(next);
    inner_valid_ = false;  // its parts belong to the partition
  }
}

void DemSystem::refresh_list_state() {
  inner_valid_ = false;
  ++list_gen_;
  const std::vector<uint32_t>& start = list_.start();
  const std::size_t np = list_.pairs();
  row_.resize(np);
  for (std::size_t i = 0; i + 1 < start.size(); ++i)
    for (uint32_t k = start[i]; k < start[i + 1]; ++k) row_[k] = static_cast<uint32_t>(i);
  // A pair whose history may be non-zero is flagged as touching: a zero history needs no reset.
  touch_.assign(np, 0);
  if (hist_.pair_xi.size() == 3 * np)
    for (std::size_t k = 0; k < np; ++k)
      touch_[k] = hist_.pair_xi[3 * k] != 0.0 || hist_.pair_xi[3 * k + 1] != 0.0 || hist_.pair_xi[3 * k + 2] != 0.0;
  const std::size_t n = p_.size();
  wtouch_.assign(n, 0);
  if (hist_.wall_xi.size() == static_cast<std::size_t>(kWallCount) * 3 * n)
    for (int w = 0; w < kWallCount; ++w)
      for (std::size_t i = 0; i < n; ++i) {
        const double* h = hist_.wall_xi.data() + (static_cast<std::size_t>(w) * n + i) * 3;
        if (h[0] != 0.0 || h[1] != 0.0 || h[2] != 0.0) wtouch_[i] |= static_cast<uint8_t>(1u << w);
      }
}

void DemSystem::update_band() {
  const std::size_t nt = part_.size() - 1;
  band_.assign(nt + 1, 0);
  const std::vector<uint32_t>& start = list_.start();
  const std::vector<uint32_t>& nbr = list_.neighbours();
  // Running maximum of the neighbour rows of all rows below part_[t].
  uint32_t top = 0;
  std::size_t k = 0;
  for (std::size_t t = 0; t <= nt; ++t) {
    const std::size_t k1 = start[part_[t]];
    for (; k < k1; ++k) top = std::max(top, nbr[k] + 1);
    const uint32_t lo = part_[t], hi = t < nt ? part_[t + 1] : part_[t];
    band_[t] = std::min(std::max(top, lo), hi);
  }
  band_part_ = part_;
  band_list_gen_ = list_gen_;
}

void DemSystem::compute_forces(bool advance_history) {
  const double dth = advance_history ? params_.dt : 0.0;
  choose_inner_mode();
  const bool mono = mono_ && !p_.x.empty();
  if (params_.model.tangential == TangentialModel::history) {
    if (mono) compute_forces_impl<TangentialModel::history, true>(dth);
    else compute_forces_impl<TangentialModel::history, false>(dth);
  } else {
    if (mono) compute_forces_impl<TangentialModel::none, true>(dth);
    else compute_forces_impl<TangentialModel::none, false>(dth);
  }
}

void DemSystem::choose_inner_mode() {
  // Only inside run(): there the displacement bounds are accumulated after every position update.
  inner_mode_ = 0;
  const int steps = params_.inner_list_steps;
  if (!final_kick_ || steps <= 0 || p_.x.empty()) {
    inner_valid_ = false;
    return;
  }
  const double margin = 0.98;  // headroom for the rounding of the bounds
  if (inner_valid_ && inner_threads_ == params_.threads && 2.0 * inner_disp_p_ <= margin * inner_s2_ &&
      inner_disp_p_ + inner_disp_w_ <= margin * inner_s2_) {
    inner_mode_ = 2;
    ++inner_uses_;
    return;
  }
  inner_valid_ = false;
  const double vp = std::sqrt(last_vmax2_), vw = wall_speed_bound();
  const double s2 = std::max(static_cast<double>(steps) * params_.dt * std::max(2.0 * vp, vp + vw) / margin,
                             1e-3 * list_.skin());
  if (!(s2 <= 0.5 * list_.skin())) return;  // as fast as the skin allows: the list itself
  inner_mode_ = 1;
  ++inner_builds_;
  inner_s2_ = s2;
  inner_disp_p_ = inner_disp_w_ = 0.0;
  inner_threads_ = params_.threads;
  inner_valid_ = true;  // from the end of this evaluation on
}

// Largest speed of a wall along its normal over the next step: the plate's amplitude bound and
// the lid's current speed (the cylinder is fixed).
double DemSystem::wall_speed_bound() const {
  const VibratingPlate& b = walls_.bottom;
  double v = b.active ? std::fabs(b.amplitude * b.omega()) : 0.0;
  if (walls_.lid.present) v = std::max(v, std::fabs(walls_.lid.v));
  return v;
}

void DemSystem::step() { run(1); }

void DemSystem::run(long long steps) {
  if (steps <= 0) return;
  const double dt = params_.dt, dtf = 0.5 * dt;
  double moved2 = integrate_first_half();
  // The list is rebuilt at the first step whose largest displacement since the build exceeds half
  // the skin. The fused pass need not measure it every step: an upper bound (the last exact value
  // plus dt |v|_max per step) says when it can matter, and only then is it measured (one pass over
  // the positions); close to the limit the fused pass measures it every step again, until the
  // rebuild. The rebuilds happen at the same steps as with a measurement every step, so the bits
  // do not change (the bound only saves the measurements that cannot trigger one).
  const double skin = list_.skin();
  const double check_at = 0.49 * skin;  // below 0.5 skin: room for the rounding of the bound
  double bound = std::sqrt(moved2);
  bool exact = !(bound <= check_at);
  for (long long s = 0; s < steps; ++s) {
    time_ += dt;
    ++step_;
    if (moved2 > 0.25 * skin * skin || list_.reference_mut().size() != 3 * p_.size()) {
      rebuild();
      bound = 0.0;
      exact = false;
    }
    // Forces at t + dt with the second half-kick fused into the reduction pass, and, unless this
    // is the last step, the first half of the next step too (the same operations in the same
    // order as integrate_first_half: run(k) and k x step() give the same bits).
    const bool fuse = s + 1 < steps;
    final_kick_ = true;
    fuse_next_ = fuse;
    track_moved_ = exact;
    compute_forces(true);
    track_moved_ = true;
    final_kick_ = false;
    fuse_next_ = false;
    FreeLid& lid = walls_.lid;
    if (lid.present) lid.v += 0.5 * dt * lid.f / lid.mass;
    if (fuse) {
      if (lid.present) {
        lid.v += dtf * lid.f / lid.mass;
        lid.z += dt * lid.v;
      }
      const double vmax = std::sqrt(last_vmax2_);
      if (exact) {
        moved2 = next_moved2_;
      } else {
        bound += dt * vmax * (1.0 + 1e-9);
        moved2 = 0.0;
        if (!(bound <= check_at)) {
          moved2 = measured_moved2();
          bound = std::sqrt(moved2);
          // Little headroom left: measure in the fused pass until the rebuild.
          exact = !(check_at - bound >= 64.0 * dt * vmax);
        }
      }
      // Bounds of the displacement since the inner build (the plate's over the step, the lid's
      // exactly dt |v|).
      inner_disp_p_ += dt * vmax;
      inner_disp_w_ += dt * wall_speed_bound();
    }
  }
}

// Largest squared displacement since the last list build, from the current positions (the
// records inside run(), where the arrays may be stale), with the fused pass's arithmetic.
double DemSystem::measured_moved2() {
  const std::vector<double>& ref = list_.reference_mut();
  const std::size_t n = p_.size();
  if (ref.size() != 3 * n) return std::numeric_limits<double>::infinity();
  double m = 0.0;
  if (arrays_stale_) {
    const double* q = rec_p(rec_);
    for (std::size_t i = 0; i < n; ++i, q += kRecP) {
      const double dx = q[0] - ref[3 * i], dy = q[1] - ref[3 * i + 1], dz = q[2] - ref[3 * i + 2];
      m = std::max(m, dx * dx + dy * dy + dz * dz);
    }
  } else {
    for (std::size_t i = 0; i < n; ++i) {
      const double dx = p_.x[i] - ref[3 * i], dy = p_.y[i] - ref[3 * i + 1], dz = p_.z[i] - ref[3 * i + 2];
      m = std::max(m, dx * dx + dy * dy + dz * dz);
    }
  }
  return m;
}

// First half of velocity Verlet (dem_system.hpp), also writing the moving part of the force loop's
// records. Returns the largest squared displacement since the last list build.
double DemSystem::integrate_first_half() {
  const double dt = params_.dt, dtf = 0.5 * dt;
  const long n = static_cast<long>(p_.size());
  ParticleData& p = p_;
  double* x = p.x.data(); double* y = p.y.data(); double* z = p.z.data();
  double* vx = p.vx.data(); double* vy = p.vy.data(); double* vz = p.vz.data();
  double* wx = p.wx.data(); double* wy = p.wy.data(); double* wz = p.wz.data();
  const double* fx = p.fx.data(); const double* fy = p.fy.data(); const double* fz = p.fz.data();
  const double* tx = p.tx.data(); const double* ty = p.ty.data(); const double* tz = p.tz.data();
  const double* im = p.inv_mass.data(); const double* ii = p.inv_inertia.data();
  const std::vector<double>& reference = list_.reference_mut();
  const bool check = reference.size() == 3 * static_cast<std::size_t>(n);
  const double* ref = reference.data();
  // Frictionless: the torques are exactly zero (no tangential force), so w += b t changes nothing.
  const bool rot = params_.model.tangential == TangentialModel::history;
  const bool mono = mono_ && n > 0;
  const double im0 = mono ? im[0] : 0.0, ii0 = mono ? ii[0] : 0.0;
  const bool write_rec = rec_static_ok_ && rec_.size() == rec_doubles(static_cast<std::size_t>(n));
  double* recp = rec_p(rec_);
  double* recv = rec_v(rec_, static_cast<std::size_t>(n));
  double moved2 = 0.0, vmax2 = 0.0, vsum = 0.0;  // vsum: NaN-propagating (max drops NaN)
  const int threads = params_.threads;
#pragma omp parallel for schedule(static) num_threads(threads) if (threads > 1) reduction(max : moved2, vmax2) reduction(+ : vsum)
  for (long i = 0; i < n; ++i) {
    // Locals: each value loaded and stored once (the arrays may alias as far as the compiler knows).
    const double a = dtf * (mono ? im0 : im[i]);
    const double vxi = vx[i] + a * fx[i], vyi = vy[i] + a * fy[i], vzi = vz[i] + a * fz[i];
    const double v2 = vxi * vxi + vyi * vyi + vzi * vzi;
    vmax2 = std::max(vmax2, v2);
    vsum += v2;
    const double xi = x[i] + dt * vxi, yi = y[i] + dt * vyi, zi = z[i] + dt * vzi;
    vx[i] = vxi; vy[i] = vyi; vz[i] = vzi;
    x[i] = xi; y[i] = yi; z[i] = zi;
    double wxi = 0, wyi = 0, wzi = 0;
    if (rot) {
      const double b = dtf * (mono ? ii0 : ii[i]);
      wxi = wx[i] + b * tx[i]; wyi = wy[i] + b * ty[i]; wzi = wz[i] + b * tz[i];
      wx[i] = wxi; wy[i] = wyi; wz[i] = wzi;
    }
    if (check) {
      const double dx = xi - ref[3 * i], dy = yi - ref[3 * i + 1], dz = zi - ref[3 * i + 2];
      moved2 = std::max(moved2, dx * dx + dy * dy + dz * dz);
    }
    if (write_rec) {
      double* q = recp + kRecP * static_cast<std::size_t>(i);
      q[0] = xi; q[1] = yi; q[2] = zi;
      double* u = recv + kRecV * static_cast<std::size_t>(i);
      u[0] = vxi; u[1] = vyi; u[2] = vzi;
      if (rot) {
        u[3] = wxi; u[4] = wyi; u[5] = wzi;
      }
    }
  }
  FreeLid& lid = walls_.lid;
  if (lid.present) {
    lid.v += dtf * lid.f / lid.mass;
    lid.z += dt * lid.v;
  }
  rec_fresh_ = write_rec;
  // Positions may have been changed from outside since the last step: a fresh inner list.
  inner_valid_ = false;
  last_vmax2_ = vsum == vsum ? vmax2 : std::numeric_limits<double>::infinity();
  return moved2;
}

namespace {

// Rows per block: the block's candidate contacts (12 bytes each) stay in L1 between the passes.
constexpr std::size_t kBlockRows = 128;

struct KernelArgs {
  const double* rp;  // positions part of the records
  const double* rv;  // velocities part
  const uint32_t* start;
  const uint32_t* nbr;
  const uint32_t* row;
  uint8_t* touch;
  uint8_t* wtouch;
  double* pxi;
  double* wxi;
  std::size_t n;
  PairCoefficients pp, pw;
  batch::BatchCoefficients bpp, bpw;
  DampingPrefactors dp_pp, dp_pw;
  double reff_pp, dth;
  int inner_mode;  // 0: test every list pair; 1: and build the inner list; 2: test the inner list
  double s2;       // inner skin (m), modes 1 and 2
  bool walls_on, lid_on;
  double R, zb, vb, zl, vl;
};

struct KernelAcc {
  double lidf = 0.0, maxov = 0.0;
  std::size_t contacts = 0;
};

// Contact forces of rows [begin, end) of the half list into buf (kBuf per particle), block by
// block in three steps:
//  1. every pair of the block's rows is tested (r^2 < (r_i + r_j)^2) and the touching ones are
//     appended to a candidate list without a branch: about half of the list pairs touch, so the
//     test is unpredictable and a branch on it mispredicted once per two pairs. The history of a
//     pair that stopped touching is zeroed here (LIGGGHTS: history only while in contact); the
//     touch flags make that a rare, well-predicted branch instead of three loads per pair.
//  2. the contacts, two per SSE2 instruction (contact_batch.hpp; the odd one scalar), accumulated
//     into buf in list order: the same sums in the same order for any pairing of the lanes.
//  3. the walls of the block's rows.
template <TangentialModel TM, bool Mono, class OnBlock>
void force_rows(const KernelArgs& a, std::size_t begin, std::size_t end, double* __restrict buf, KernelAcc& acc,
                ContactScratch& scratch, OnBlock&& on_block) {
  using batch::Vec3;
  constexpr bool kHist = TM == TangentialModel::history;
  const double* __restrict rp = a.rp;
  const double* __restrict rv = a.rv;
  const uint32_t* __restrict start = a.start;
  const uint32_t* __restrict nbr = a.nbr;
  const uint32_t* __restrict row = a.row;
  uint8_t* __restrict touch = a.touch;
  uint8_t* __restrict wtouch = a.wtouch;
  double* __restrict pxi = a.pxi;
  double* __restrict wxi = a.wxi;
  const std::size_t n = a.n;
  const PairCoefficients pw = a.pw;
  const batch::BatchCoefficients bc = a.bpp;
  const DampingPrefactors dp_pw = a.dp_pw;
  const double dth = a.dth;
  double lidf = acc.lidf, maxov = acc.maxov;
  std::size_t ncontacts = acc.contacts;

  // Adds one contact's force and torques to i and j (buf layout fx fy fz tx ty tz).
  auto deposit = [&](uint32_t i, uint32_t j, const batch::ContactOut<double>& o) __attribute__((always_inline)) {
    double* bi = buf + kBuf * i;
    double* bj = buf + kBuf * j;
    bi[0] += o.f.x; bi[1] += o.f.y; bi[2] += o.f.z;
    bj[0] -= o.f.x; bj[1] -= o.f.y; bj[2] -= o.f.z;
    if constexpr (kHist) {
      bi[3] -= o.ti.x; bi[4] -= o.ti.y; bi[5] -= o.ti.z;
      bj[3] -= o.tj.x; bj[4] -= o.tj.y; bj[5] -= o.tj.z;
    }
    maxov = std::max(maxov, o.delta);
  };

  const int inner_mode = a.inner_mode;
  if (inner_mode == 1) {
    // Room for every pair and row of this thread's range.
    const std::size_t pairs = begin < end ? start[end] - start[begin] : 0;
    const std::size_t blocks = (end - begin + kBlockRows - 1) / kBlockRows + 1;
    if (scratch.ii.size() < pairs) {
      scratch.ii.resize(pairs);
      scratch.ij.resize(pairs);
      scratch.ik.resize(pairs);
    }
    if (scratch.wrow.size() < end - begin) scratch.wrow.resize(end - begin);
    scratch.iblock.assign(blocks, 0);
    scratch.wblock.assign(blocks, 0);
  }
  uint32_t* __restrict ii = scratch.ii.data();
  uint32_t* __restrict ij = scratch.ij.data();
  uint32_t* __restrict ik = scratch.ik.data();
  uint32_t* __restrict iblock = scratch.iblock.data();
  uint32_t* __restrict wrow = scratch.wrow.data();
  uint32_t* __restrict wblock = scratch.wblock.data();
  std::size_t ni = 0, nwi = 0;  // inner entries so far (mode 1)
  const double s2 = a.s2;
  // Per-block cost estimate for the thread partition (DemSystem::rebalance_partition).
  const double contact_weight = kHist ? 6.0 : 3.0;
  scratch.bcost.clear();
  scratch.brow.clear();

  for (std::size_t b0 = begin, blk = 0; b0 < end; b0 += kBlockRows, ++blk) {
    const std::size_t b1 = std::min(end, b0 + kBlockRows);
    const uint32_t k0 = start[b0], k1 = start[b1];
    std::size_t wall_contacts = 0;
    // Room for the block's pairs (step 1) and its rows (step 3).
    const std::size_t room = std::max<std::size_t>(k1 - k0, b1 - b0);
    if (scratch.ci.size() < room) {
      scratch.ci.resize(room);
      scratch.cj.resize(room);
      scratch.ck.resize(room);
    }
    uint32_t* __restrict ci = scratch.ci.data();
    uint32_t* __restrict cj = scratch.cj.data();
    uint32_t* __restrict ck = scratch.ck.data();
    // 1. Candidates.
    std::size_t nc = 0;
    uint32_t k = k0;
    auto keep = [&](uint32_t kk, uint32_t i, uint32_t j, bool t) __attribute__((always_inline)) {
      ci[nc] = i;
      cj[nc] = j;
      ck[nc] = kk;
      nc += t;
      if constexpr (kHist) {
        const uint8_t was = touch[kk];
        touch[kk] = t;
        if (was > static_cast<uint8_t>(t)) pxi[3 * kk] = pxi[3 * kk + 1] = pxi[3 * kk + 2] = 0.0;
      }
    };
    auto pair_rsq = [&](uint32_t i, uint32_t j, double& rsum) __attribute__((always_inline)) {
      const double* qi = rp + kRecP * i;
      const double* qj = rp + kRecP * j;
      const double dx = qi[0] - qj[0], dy = qi[1] - qj[1], dz = qi[2] - qj[2];
      rsum = qi[3] + qj[3];
      return dx * dx + dy * dy + dz * dz;
    };
    if (inner_mode == 2) {
      for (uint32_t e = iblock[blk], e1 = iblock[blk + 1]; e < e1; ++e) {
        const uint32_t i = ii[e], j = ij[e];
        double rsum;
        const double rsq = pair_rsq(i, j, rsum);
        keep(ik[e], i, j, !(rsq >= rsum * rsum));
      }
    } else if (inner_mode == 1) {
      iblock[blk] = static_cast<uint32_t>(ni);
      for (; k < k1; ++k) {
        const uint32_t i = row[k], j = nbr[k];
        double rsum;
        const double rsq = pair_rsq(i, j, rsum);
        keep(k, i, j, !(rsq >= rsum * rsum));
        const double rs2 = rsum + s2;
        ii[ni] = i;
        ij[ni] = j;
        ik[ni] = k;
        ni += !(rsq >= rs2 * rs2);  // NaN stays in, as it counts as touching
      }
      iblock[blk + 1] = static_cast<uint32_t>(ni);
    } else {
      for (; k < k1; ++k) {
        const uint32_t i = row[k], j = nbr[k];
        double rsum;
        const double rsq = pair_rsq(i, j, rsum);
        keep(k, i, j, !(rsq >= rsum * rsum));
      }
    }
    ncontacts += nc;
    // 2. Contacts.
    std::size_t c = 0;
#if GX_SIM_HAVE_D2
    {
      using batch::D2;
      // Lanes (lo, hi) = contacts (c, c + 1); fields pairs of the record (see kRec).
      struct Rec2 {
        D2 x, y, z, r, vx, vy, vz, wx, wy, wz, m;
      };
      auto load2 = [&](uint32_t ia, uint32_t ib) __attribute__((always_inline)) {
        Rec2 q;
        const double* A = rp + kRecP * ia;
        const double* B = rp + kRecP * ib;
        __m128d a0 = _mm_load_pd(A), b0 = _mm_load_pd(B);
        q.x = _mm_unpacklo_pd(a0, b0); q.y = _mm_unpackhi_pd(a0, b0);
        a0 = _mm_load_pd(A + 2); b0 = _mm_load_pd(B + 2);
        q.z = _mm_unpacklo_pd(a0, b0); q.r = _mm_unpackhi_pd(a0, b0);
        A = rv + kRecV * ia;
        B = rv + kRecV * ib;
        a0 = _mm_load_pd(A); b0 = _mm_load_pd(B);
        q.vx = _mm_unpacklo_pd(a0, b0); q.vy = _mm_unpackhi_pd(a0, b0);
        a0 = _mm_load_pd(A + 2); b0 = _mm_load_pd(B + 2);
        q.vz = _mm_unpacklo_pd(a0, b0);
        if constexpr (kHist) {
          q.wx = _mm_unpackhi_pd(a0, b0);
          a0 = _mm_load_pd(A + 4); b0 = _mm_load_pd(B + 4);
          q.wy = _mm_unpacklo_pd(a0, b0); q.wz = _mm_unpackhi_pd(a0, b0);
        }
        if constexpr (!Mono) q.m = _mm_unpacklo_pd(_mm_load_sd(A + 6), _mm_load_sd(B + 6));
        return q;
      };
      auto load_xi = [&](const double* h0, const double* h1) __attribute__((always_inline)) {
        const __m128d a0 = _mm_loadu_pd(h0), b0 = _mm_loadu_pd(h1);
        return Vec3<D2>{_mm_unpacklo_pd(a0, b0), _mm_unpackhi_pd(a0, b0),
                        _mm_unpacklo_pd(_mm_load_sd(h0 + 2), _mm_load_sd(h1 + 2))};
      };
      auto store_xi = [&](double* h0, double* h1, const Vec3<D2>& xi) __attribute__((always_inline)) {
        _mm_storel_pd(h0, xi.x.v); _mm_storel_pd(h0 + 1, xi.y.v); _mm_storel_pd(h0 + 2, xi.z.v);
        _mm_storeh_pd(h1, xi.x.v); _mm_storeh_pd(h1 + 1, xi.y.v); _mm_storeh_pd(h1 + 2, xi.z.v);
      };
      // Deposits lane 0 (contact i0-j0), then lane 1 (list order). a - b == a + (-b) exactly, so
      // the torque terms of i go in negated.
      auto deposit2 = [&](uint32_t i0, uint32_t j0, uint32_t i1, uint32_t j1, const Vec3<D2>& f, const Vec3<D2>& ti,
                          const Vec3<D2>& tj, D2 delta) __attribute__((always_inline)) {
        double* bi = buf + kBuf * i0;
        double* bj = buf + kBuf * j0;
        const __m128d fxy = _mm_unpacklo_pd(f.x.v, f.y.v);
        _mm_storeu_pd(bi, _mm_add_pd(_mm_loadu_pd(bi), fxy));
        _mm_storeu_pd(bj, _mm_sub_pd(_mm_loadu_pd(bj), fxy));
        if constexpr (kHist) {
          const D2 nti_x = -ti.x, nti_y = -ti.y, nti_z = -ti.z;
          _mm_storeu_pd(bi + 2, _mm_add_pd(_mm_loadu_pd(bi + 2), _mm_unpacklo_pd(f.z.v, nti_x.v)));
          _mm_storeu_pd(bi + 4, _mm_add_pd(_mm_loadu_pd(bi + 4), _mm_unpacklo_pd(nti_y.v, nti_z.v)));
          _mm_storeu_pd(bj + 2, _mm_sub_pd(_mm_loadu_pd(bj + 2), _mm_unpacklo_pd(f.z.v, tj.x.v)));
          _mm_storeu_pd(bj + 4, _mm_sub_pd(_mm_loadu_pd(bj + 4), _mm_unpacklo_pd(tj.y.v, tj.z.v)));
          bi = buf + kBuf * i1;
          bj = buf + kBuf * j1;
          const __m128d gxy = _mm_unpackhi_pd(f.x.v, f.y.v);
          _mm_storeu_pd(bi, _mm_add_pd(_mm_loadu_pd(bi), gxy));
          _mm_storeu_pd(bj, _mm_sub_pd(_mm_loadu_pd(bj), gxy));
          _mm_storeu_pd(bi + 2, _mm_add_pd(_mm_loadu_pd(bi + 2), _mm_unpackhi_pd(f.z.v, nti_x.v)));
          _mm_storeu_pd(bi + 4, _mm_add_pd(_mm_loadu_pd(bi + 4), _mm_unpackhi_pd(nti_y.v, nti_z.v)));
          _mm_storeu_pd(bj + 2, _mm_sub_pd(_mm_loadu_pd(bj + 2), _mm_unpackhi_pd(f.z.v, tj.x.v)));
          _mm_storeu_pd(bj + 4, _mm_sub_pd(_mm_loadu_pd(bj + 4), _mm_unpackhi_pd(tj.y.v, tj.z.v)));
        } else {
          (void)ti;
          (void)tj;
          double fz[2];
          _mm_storeu_pd(fz, f.z.v);
          bi[2] += fz[0];
          bj[2] -= fz[0];
          bi = buf + kBuf * i1;
          bj = buf + kBuf * j1;
          const __m128d gxy = _mm_unpackhi_pd(f.x.v, f.y.v);
          _mm_storeu_pd(bi, _mm_add_pd(_mm_loadu_pd(bi), gxy));
          _mm_storeu_pd(bj, _mm_sub_pd(_mm_loadu_pd(bj), gxy));
          bi[2] += fz[1];
          bj[2] -= fz[1];
        }
        double dl[2];
        _mm_storeu_pd(dl, delta.v);
        maxov = std::max(maxov, dl[0]);
        maxov = std::max(maxov, dl[1]);
      };
      // Geometry and velocities of contacts c, c + 1 as lanes.
      struct Lane2 {
        Vec3<D2> d, vr, wi, wj;
        D2 rsq, ri, rj, mi, mj;
      };
      auto lanes = [&](std::size_t c) __attribute__((always_inline)) {
        const Rec2 qi = load2(ci[c], ci[c + 1]);
        const Rec2 qj = load2(cj[c], cj[c + 1]);
        Lane2 l;
        l.d = {qi.x - qj.x, qi.y - qj.y, qi.z - qj.z};
        l.rsq = l.d.x * l.d.x + l.d.y * l.d.y + l.d.z * l.d.z;
        l.vr = {qi.vx - qj.vx, qi.vy - qj.vy, qi.vz - qj.vz};
        if constexpr (kHist) {
          l.wi = {qi.wx, qi.wy, qi.wz};
          l.wj = {qj.wx, qj.wy, qj.wz};
        }
        l.ri = qi.r;
        l.rj = qj.r;
        if constexpr (!Mono) {
          l.mi = qi.m;
          l.mj = qj.m;
        }
        return l;
      };
      // Four contacts per iteration (two independent SSE2 chains), then two, then one.
      {
        using batch::D4;
        const D4 reff_m = batch::splat<D4>(a.reff_pp), dn_m = batch::splat<D4>(a.dp_pp.dn);
        const D4 dt_m = batch::splat<D4>(a.dp_pp.dt), dth4 = batch::splat<D4>(dth);
        auto join = [](const Vec3<D2>& lo, const Vec3<D2>& hi) {
          return Vec3<D4>{{lo.x, hi.x}, {lo.y, hi.y}, {lo.z, hi.z}};
        };
        auto part = [](const Vec3<D4>& v, bool hi) {
          return hi ? Vec3<D2>{v.x.hi, v.y.hi, v.z.hi} : Vec3<D2>{v.x.lo, v.y.lo, v.z.lo};
        };
        for (; c + 4 <= nc; c += 4) {
          const Lane2 A = lanes(c), B = lanes(c + 2);
          double* h0 = pxi + 3 * static_cast<std::size_t>(ck[c]);
          double* h1 = pxi + 3 * static_cast<std::size_t>(ck[c + 1]);
          double* h2 = pxi + 3 * static_cast<std::size_t>(ck[c + 2]);
          double* h3 = pxi + 3 * static_cast<std::size_t>(ck[c + 3]);
          Vec3<D4> xi{};
          if constexpr (kHist) xi = join(load_xi(h0, h1), load_xi(h2, h3));
          const D4 ri{A.ri, B.ri}, rj{A.rj, B.rj};
          D4 reff = reff_m, dn = dn_m, dtp = dt_m;
          if constexpr (!Mono) batch::pair_reff_damping<D4>(bc, ri, rj, D4{A.mi, B.mi}, D4{A.mj, B.mj}, reff, dn, dtp);
          const batch::ContactOut<D4> o = batch::contact<TM, D4, Mono>(bc, join(A.d, B.d), D4{A.rsq, B.rsq}, ri, rj, join(A.vr, B.vr),
                                                                 join(A.wi, B.wi), join(A.wj, B.wj), reff, dn, dtp, dth4, xi);
          if constexpr (kHist) {
            store_xi(h0, h1, part(xi, false));
            store_xi(h2, h3, part(xi, true));
          }
          deposit2(ci[c], cj[c], ci[c + 1], cj[c + 1], part(o.f, false), part(o.ti, false), part(o.tj, false), o.delta.lo);
          deposit2(ci[c + 2], cj[c + 2], ci[c + 3], cj[c + 3], part(o.f, true), part(o.ti, true), part(o.tj, true), o.delta.hi);
        }
      }
      const D2 reff_m = batch::splat<D2>(a.reff_pp), dn_m = batch::splat<D2>(a.dp_pp.dn);
      const D2 dt_m = batch::splat<D2>(a.dp_pp.dt), dth2 = batch::splat<D2>(dth);
      for (; c + 2 <= nc; c += 2) {
        const Lane2 A = lanes(c);
        double* h0 = pxi + 3 * static_cast<std::size_t>(ck[c]);
        double* h1 = pxi + 3 * static_cast<std::size_t>(ck[c + 1]);
        Vec3<D2> xi{};
        if constexpr (kHist) xi = load_xi(h0, h1);
        D2 reff = reff_m, dn = dn_m, dtp = dt_m;
        if constexpr (!Mono) batch::pair_reff_damping<D2>(bc, A.ri, A.rj, A.mi, A.mj, reff, dn, dtp);
        const batch::ContactOut<D2> o = batch::contact<TM, D2, Mono>(bc, A.d, A.rsq, A.ri, A.rj, A.vr, A.wi, A.wj, reff, dn, dtp, dth2, xi);
        if constexpr (kHist) store_xi(h0, h1, xi);
        deposit2(ci[c], cj[c], ci[c + 1], cj[c + 1], o.f, o.ti, o.tj, o.delta);
      }
    }
#endif
    for (; c < nc; ++c) {
      const uint32_t i = ci[c], j = cj[c];
      const double* qi = rp + kRecP * i;
      const double* qj = rp + kRecP * j;
      const double* ui = rv + kRecV * i;
      const double* uj = rv + kRecV * j;
      const Vec3<double> d{qi[0] - qj[0], qi[1] - qj[1], qi[2] - qj[2]};
      const double rsq = d.x * d.x + d.y * d.y + d.z * d.z;
      const Vec3<double> vr{ui[0] - uj[0], ui[1] - uj[1], ui[2] - uj[2]};
      const Vec3<double> wi{ui[3], ui[4], ui[5]}, wj{uj[3], uj[4], uj[5]};
      double* h = pxi + 3 * static_cast<std::size_t>(ck[c]);
      Vec3<double> xi{0, 0, 0};
      if constexpr (kHist) xi = {h[0], h[1], h[2]};
      double reff = a.reff_pp, dn = a.dp_pp.dn, dtp = a.dp_pp.dt;
      if constexpr (!Mono) batch::pair_reff_damping<double>(bc, qi[3], qj[3], ui[6], uj[6], reff, dn, dtp);
      const batch::ContactOut<double> o = batch::contact<TM, double, Mono>(bc, d, rsq, qi[3], qj[3], vr, wi, wj, reff, dn, dtp, dth, xi);
      if constexpr (kHist) {
        h[0] = xi.x;
        h[1] = xi.y;
        h[2] = xi.z;
      }
      deposit(i, j, o);
    }
    // 3. Walls, in a fixed order (bottom plate, normal +z; cylinder, normal inwards; lid, normal
    // -z). A branch-free pass first keeps the rows near a wall or with a wall history to reset
    // (wtouch bit w: the history of wall w may be non-zero); only those do the wall work.
    if (a.walls_on) {
      std::size_t nw = 0;
      const uint32_t* wlist = ci;
      const double zb = a.zb, zl = a.lid_on ? a.zl : 1e300, R = a.R;
      if (inner_mode == 2) {
        // Rows within s2 of a wall at the inner build: every other row has no wall contact and,
        // after the build's pass, no wall history.
        wlist = wrow + wblock[blk];
        nw = wblock[blk + 1] - wblock[blk];
      } else {
        if (inner_mode == 1) wblock[blk] = static_cast<uint32_t>(nwi);
        for (std::size_t i = b0; i < b1; ++i) {
          const double* q = rp + kRecP * i;
          const double x = q[0], y = q[1], z = q[2], r = q[3];
          const bool near = (r - (z - zb) > 0.0) | !(x * x + y * y < (R - r) * (R - r)) | (r - (zl - z) > 0.0);
          ci[nw] = static_cast<uint32_t>(i);
          nw += near | (kHist && wtouch[i] != 0);
          if (inner_mode == 1) {
            const double rs = r + s2;
            const bool near2 = !(rs - (z - zb) <= 0.0) | !(x * x + y * y < (R - rs) * (R - rs)) |
                               !(rs - (zl - z) <= 0.0) | (kHist && wtouch[i] != 0);
            wrow[nwi] = static_cast<uint32_t>(i);
            nwi += near2;
          }
        }
        if (inner_mode == 1) wblock[blk + 1] = static_cast<uint32_t>(nwi);
      }
      // 3a. The touching walls of those rows as a list (per row: bottom, cylinder, lid, the order
      // of the sums in 3c); the history of a wall no longer touched is reset.
      if (scratch.wc_i.size() < 3 * nw + 2) {
        const std::size_t m = 3 * std::max<std::size_t>(nw, b1 - b0) + 2;
        scratch.wc_i.resize(m);
        scratch.wc_w.resize(m);
        scratch.wc_g.resize(8 * m);
        scratch.wc_out.resize(6 * m);
      }
      uint32_t* __restrict wc_i = scratch.wc_i.data();
      uint8_t* __restrict wc_w = scratch.wc_w.data();
      double* __restrict wc_g = scratch.wc_g.data();  // delta ex ey ez vwall_z dn dt pad
      double* __restrict wc_out = scratch.wc_out.data();  // fx fy fz c_i (e_n x F_t)
      std::size_t nwc = 0;
      for (std::size_t c2 = 0; c2 < nw; ++c2) {
        const std::size_t i = wlist[c2];
        const double* ri_rec = rp + kRecP * i;
        const double xi_ = ri_rec[0], yi_ = ri_rec[1], zi_ = ri_rec[2], ri = ri_rec[3];
        uint8_t flags = 0;
        auto forget = [&](int w) {
          if constexpr (kHist) {
            if (wtouch[i] & (1u << w)) {
              double* h = wxi + (static_cast<std::size_t>(w) * n + i) * 3;
              h[0] = h[1] = h[2] = 0.0;
            }
          }
        };
        auto add = [&](int w, double delta, double ex, double ey, double ez, double vwall_z) __attribute__((always_inline)) {
          wc_i[nwc] = static_cast<uint32_t>(i);
          wc_w[nwc] = static_cast<uint8_t>(w);
          double* gw = wc_g + 8 * nwc;
          gw[0] = delta; gw[1] = ex; gw[2] = ey; gw[3] = ez; gw[4] = vwall_z;
          if constexpr (!Mono) {
            const DampingPrefactors dp = damping_prefactors(pw, rv[kRecV * i + 6]);
            gw[5] = dp.dn;
            gw[6] = dp.dt;
          }
          ++nwc;
          flags |= static_cast<uint8_t>(1u << w);
        };
        {
          const double delta = ri - (zi_ - a.zb);
          if (delta > 0.0) add(kWallBottom, delta, 0, 0, 1, a.vb);
          else forget(kWallBottom);
        }
        {
          const double rho2 = xi_ * xi_ + yi_ * yi_;
          bool hit = false;
          if (!(rho2 < (a.R - ri) * (a.R - ri))) {  // near the wall only: no sqrt otherwise
            const double rho = std::sqrt(rho2);
            const double delta = ri - (a.R - rho);
            if (delta > 0.0 && rho > 0.0) {
              add(kWallCylinder, delta, -xi_ / rho, -yi_ / rho, 0, 0.0);
              hit = true;
            }
          }
          if (!hit) forget(kWallCylinder);
        }
        if (a.lid_on) {
          const double delta = ri - (a.zl - zi_);
          if (delta > 0.0) add(kWallLid, delta, 0, 0, -1, a.vl);
          else forget(kWallLid);
        } else if constexpr (kHist) {
          flags |= wtouch[i] & (1u << kWallLid);  // no lid: its history is left as it is
        }
        if constexpr (kHist) wtouch[i] = flags;
        wall_contacts += flags != 0;
      }
      // 3b. Their forces, two per SSE2 instruction (the odd one scalar): the sphere-sphere law
      // with R* = r_i, m* = m_i and the wall's velocity (contact_batch.hpp: hertz_contact's bits).
      const batch::BatchCoefficients bw = a.bpw;
      std::size_t c = 0;
#if GX_SIM_HAVE_D2
      {
        using batch::D2;
        const D2 half2 = batch::splat<D2>(0.5), dth2 = batch::splat<D2>(dth);
        const D2 dn_m = batch::splat<D2>(dp_pw.dn), dt_m = batch::splat<D2>(dp_pw.dt);
        for (; c + 2 <= nwc; c += 2) {
          const uint32_t i0 = wc_i[c], i1 = wc_i[c + 1];
          const double* g0 = wc_g + 8 * c;
          const double* g1 = g0 + 8;
          auto pick = [&](int f) { return D2(_mm_unpacklo_pd(_mm_load_sd(g0 + f), _mm_load_sd(g1 + f))); };
          batch::ContactGeometry<D2> g;
          g.delta = pick(0);
          g.en = {pick(1), pick(2), pick(3)};
          const D2 ri = _mm_unpacklo_pd(_mm_load_sd(rp + kRecP * i0 + 3), _mm_load_sd(rp + kRecP * i1 + 3));
          g.sqrtval = batch::vsqrt(ri * g.delta);
          g.quarter = batch::vsqrt(g.sqrtval);
          const double* A = rv + kRecV * i0;
          const double* B = rv + kRecV * i1;
          __m128d a0 = _mm_load_pd(A), b0 = _mm_load_pd(B);
          const D2 vx = _mm_unpacklo_pd(a0, b0), vy = _mm_unpackhi_pd(a0, b0);
          a0 = _mm_load_pd(A + 2);
          b0 = _mm_load_pd(B + 2);
          const D2 vz = _mm_unpacklo_pd(a0, b0);
          const batch::Vec3<D2> vr{vx, vy, vz - pick(4)};
          const D2 cri = ri - half2 * g.delta;
          batch::Vec3<D2> wr{};
          double* h0 = wxi + (static_cast<std::size_t>(wc_w[c]) * n + i0) * 3;
          double* h1 = wxi + (static_cast<std::size_t>(wc_w[c + 1]) * n + i1) * 3;
          batch::Vec3<D2> xi{};
          if constexpr (kHist) {
            const D2 wx = _mm_unpackhi_pd(a0, b0);
            a0 = _mm_load_pd(A + 4);
            b0 = _mm_load_pd(B + 4);
            wr = {cri * wx, cri * D2(_mm_unpacklo_pd(a0, b0)), cri * D2(_mm_unpackhi_pd(a0, b0))};
            const __m128d x0 = _mm_loadu_pd(h0), x1 = _mm_loadu_pd(h1);
            xi = {_mm_unpacklo_pd(x0, x1), _mm_unpackhi_pd(x0, x1),
                  _mm_unpacklo_pd(_mm_load_sd(h0 + 2), _mm_load_sd(h1 + 2))};
          }
          D2 dn = dn_m, dtp = dt_m;
          if constexpr (!Mono) {
            dn = pick(5);
            dtp = pick(6);
          }
          const batch::ContactOut<D2> o = batch::contact_force<TM, D2>(bw, g, cri, cri, vr, wr, dn, dtp, dth2, xi);
          if constexpr (kHist) {
            _mm_storel_pd(h0, xi.x.v); _mm_storel_pd(h0 + 1, xi.y.v); _mm_storel_pd(h0 + 2, xi.z.v);
            _mm_storeh_pd(h1, xi.x.v); _mm_storeh_pd(h1 + 1, xi.y.v); _mm_storeh_pd(h1 + 2, xi.z.v);
          }
          double* o0 = wc_out + 6 * c;
          double* o1 = o0 + 6;
          _mm_storeu_pd(o0, _mm_unpacklo_pd(o.f.x.v, o.f.y.v));
          _mm_storeu_pd(o1, _mm_unpackhi_pd(o.f.x.v, o.f.y.v));
          _mm_storeu_pd(o0 + 2, _mm_unpacklo_pd(o.f.z.v, o.ti.x.v));
          _mm_storeu_pd(o1 + 2, _mm_unpackhi_pd(o.f.z.v, o.ti.x.v));
          _mm_storeu_pd(o0 + 4, _mm_unpacklo_pd(o.ti.y.v, o.ti.z.v));
          _mm_storeu_pd(o1 + 4, _mm_unpackhi_pd(o.ti.y.v, o.ti.z.v));
        }
      }
#endif
      for (; c < nwc; ++c) {
        const std::size_t i = wc_i[c];
        const double* gw = wc_g + 8 * c;
        batch::ContactGeometry<double> g;
        g.delta = gw[0];
        g.en = {gw[1], gw[2], gw[3]};
        const double ri = rp[kRecP * i + 3];
        g.sqrtval = std::sqrt(ri * g.delta);
        g.quarter = std::sqrt(g.sqrtval);
        const double* ui = rv + kRecV * i;
        const batch::Vec3<double> vr{ui[0], ui[1], ui[2] - gw[4]};
        const double cri = ri - 0.5 * g.delta;
        const batch::Vec3<double> wr{cri * ui[3], cri * ui[4], cri * ui[5]};
        double* h = wxi + (static_cast<std::size_t>(wc_w[c]) * n + i) * 3;
        batch::Vec3<double> xi{0, 0, 0};
        if constexpr (kHist) xi = {h[0], h[1], h[2]};
        const double dn = Mono ? dp_pw.dn : gw[5], dtp = Mono ? dp_pw.dt : gw[6];
        const batch::ContactOut<double> o = batch::contact_force<TM, double>(bw, g, cri, cri, vr, wr, dn, dtp, dth, xi);
        if constexpr (kHist) {
          h[0] = xi.x;
          h[1] = xi.y;
          h[2] = xi.z;
        }
        double* oc = wc_out + 6 * c;
        oc[0] = o.f.x; oc[1] = o.f.y; oc[2] = o.f.z;
        oc[3] = o.ti.x; oc[4] = o.ti.y; oc[5] = o.ti.z;
      }
      // 3c. Per row, its walls' sum (from 0, in wall order) into the buffer; the lid's reaction.
      for (std::size_t e = 0; e < nwc;) {
        const uint32_t i = wc_i[e];
        double fxi = 0, fyi = 0, fzi = 0, txi = 0, tyi = 0, tzi = 0;
        for (; e < nwc && wc_i[e] == i; ++e) {
          const double* oc = wc_out + 6 * e;
          fxi += oc[0]; fyi += oc[1]; fzi += oc[2];
          if constexpr (kHist) {
            txi -= oc[3]; tyi -= oc[4]; tzi -= oc[5];
          }
          if (wc_w[e] == kWallLid) lidf -= oc[2];
          maxov = std::max(maxov, wc_g[8 * e]);
        }
        double* bi = buf + kBuf * i;
        bi[0] += fxi; bi[1] += fyi; bi[2] += fzi;
        if constexpr (kHist) {
          bi[3] += txi; bi[4] += tyi; bi[5] += tzi;
        }
      }
    }
    // Rows [b0, b1) are complete: their forces come from rows <= theirs only (half list, j > i),
    // and no later block reads them.
    on_block(b0, b1);
    scratch.brow.push_back(static_cast<uint32_t>(b0));
    // Weights relative to a contact: most list pairs are skipped by the inner list, so a pair
    // or row counts little (the count must not depend on the inner list: see rebalance_partition).
    scratch.bcost.push_back(0.3 * static_cast<double>(k1 - k0 + b1 - b0) +
                            contact_weight * static_cast<double>(nc + wall_contacts));
  }
  scratch.brow.push_back(static_cast<uint32_t>(end));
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
  if (tscratch_.size() != static_cast<std::size_t>(nt)) tscratch_.assign(nt, {});
  if (part_.size() != static_cast<std::size_t>(nt) + 1 || part_.back() != n) compute_partition();
  tlid_.assign(nt, 0.0);
  tmax_.assign(nt, 0.0);
  tcontacts_.assign(nt, 0);
  const bool pack = !rec_fresh_ || rec_.size() != rec_doubles(n);
  if (pack && arrays_stale_) throw Error("internal: particle arrays and force-loop records both stale");
  rec_.resize(rec_doubles(n));
  // The per-thread buffers are all zero between evaluations: the reduction clears what it read.
  for (auto& b : tbuf_)
    if (b.size() != kBuf * n) b.assign(kBuf * n, 0.0);
  constexpr bool kRot = TM == TangentialModel::history;
  if (!kRot && pack) {
    // Frictionless: torques stay exactly zero (the loops below neither write nor read them).
    std::fill(p_.tx.begin(), p_.tx.end(), 0.0);
    std::fill(p_.ty.begin(), p_.ty.end(), 0.0);
    std::fill(p_.tz.begin(), p_.tz.end(), 0.0);
  }
  KernelArgs ka;
  ka.rp = rec_p(rec_);
  ka.rv = rec_v(rec_, n);
  ka.start = list_.start().data();
  ka.nbr = list_.neighbours().data();
  if (row_.size() != list_.pairs() || (TM == TangentialModel::history && touch_.size() != list_.pairs()))
    refresh_list_state();
  ka.row = row_.data();
  ka.touch = touch_.data();
  if (TM == TangentialModel::history && wtouch_.size() != n) refresh_list_state();
  ka.wtouch = wtouch_.data();
  ka.pxi = hist_.pair_xi.data();
  ka.wxi = hist_.wall_xi.data();
  ka.n = n;
  ka.pp = pp_;
  ka.pw = pw_;
  ka.bpp = batch::batch_coefficients(pp_, params_.model);
  ka.bpw = batch::batch_coefficients(pw_, params_.model);
  // Monodisperse: R*, m* and the damping prefactors are the same for every pair.
  ka.reff_pp = n ? 0.5 * p_.radius[0] : 0.0;
  ka.dp_pp = damping_prefactors(pp_, n ? 0.5 * p_.mass[0] : 0.0);
  ka.dp_pw = damping_prefactors(pw_, n ? p_.mass[0] : 0.0);
  ka.dth = dth;
  ka.inner_mode = inner_mode_;
  ka.s2 = inner_s2_;
  ka.walls_on = params_.walls_enabled;
  ka.R = walls_.cylinder.radius;
  ka.zb = walls_.bottom.z(time_);
  ka.vb = walls_.bottom.v(time_);
  ka.lid_on = walls_.lid.present;
  ka.zl = walls_.lid.z;
  ka.vl = walls_.lid.v;
  const double g = params_.gravity, visc = params_.viscous;
  const bool damped = visc != 0.0;
  const bool kick = final_kick_;
  const bool fuse = kick && fuse_next_;
  tmoved_.assign(nt, 0.0);
  tvmax2_.assign(nt, 0.0);
  // The fused first half of the next step writes the records' moving part when their radius and
  // mass fields are valid (true after this evaluation's packing pass).
  const bool write_rec = fuse && (pack || rec_static_ok_);
  const std::vector<double>& reference = list_.reference_mut();
  const bool have_ref = reference.size() == 3 * n;
  const bool check = have_ref && track_moved_;  // measure the displacement since the list build
#if GX_SIM_HAVE_D2
  // The usual pass of a run (below): reads and writes the records only.
  const bool sse_fused = Mono && kick && fuse && have_ref && write_rec;
#else
  const bool sse_fused = false;
#endif
  if (!sse_fused) sync_arrays_from_records();
  const double* ref = reference.data();
  const bool rot = kRot;
  const double dt = params_.dt;
  const double dtf = 0.5 * params_.dt;
  double* recp = rec_p(rec_);
  double* recv = rec_v(rec_, n);
  const double m0 = n ? p_.mass[0] : 0.0, im0 = n ? p_.inv_mass[0] : 0.0, ii0 = n ? p_.inv_inertia[0] : 0.0;

  // Block-fused integration (the usual pass of a run): each thread integrates its own force rows,
  // block by block right after their forces, instead of equal rows in one more pass after a
  // barrier (with the contact-balanced force rows, a third of each thread's rows sat on the other
  // core's data, and the upper thread waited at the barrier: 2 threads, 63 GPa, +25 %). Thread t's
  // rows [part_[t], band_[t]) wait until the lower threads have finished their force loops.
  if (sse_fused && (band_part_ != part_ || band_list_gen_ != list_gen_)) update_band();
  if (force_done_n_ < nt) {
    force_done_.reset(new std::atomic<int>[static_cast<std::size_t>(nt)]);
    force_done_n_ = nt;
  }
  for (int u = 0; u < nt; ++u) force_done_[u].store(0, std::memory_order_relaxed);
  std::vector<double*> buf_ptrs(static_cast<std::size_t>(nt));
  for (int u = 0; u < nt; ++u) buf_ptrs[static_cast<std::size_t>(u)] = tbuf_[static_cast<std::size_t>(u)].data();
  int inner_lost = 0;
#pragma omp parallel num_threads(nt) if (nt > 1)
  {
    const int t = omp_get_thread_num();
    const int tn = omp_get_num_threads();
    std::vector<double>& buf = tbuf_[t];
    if (pack) {
      const double* x = p_.x.data(); const double* y = p_.y.data(); const double* z = p_.z.data();
      const double* vx = p_.vx.data(); const double* vy = p_.vy.data(); const double* vz = p_.vz.data();
      const double* wx = p_.wx.data(); const double* wy = p_.wy.data(); const double* wz = p_.wz.data();
      const double* rad = p_.radius.data(); const double* mass = p_.mass.data();
#pragma omp for schedule(static)
      for (long li = 0; li < static_cast<long>(n); ++li) {
        double* q = recp + kRecP * static_cast<std::size_t>(li);
        q[0] = x[li]; q[1] = y[li]; q[2] = z[li]; q[3] = rad[li];
        double* u = recv + kRecV * static_cast<std::size_t>(li);
        u[0] = vx[li]; u[1] = vy[li]; u[2] = vz[li];
        u[3] = wx[li]; u[4] = wy[li]; u[5] = wz[li];
        u[6] = mass[li]; u[7] = 0.0;
      }
    }
    const bool block_fused = sse_fused && tn == nt;
    // The static partition of `omp for schedule(static)`: the rows of the fallback force loop
    // (fewer threads than asked for) and of the integration after the barrier (not block-fused).
    const std::size_t chunk = n / static_cast<std::size_t>(tn), extra = n % static_cast<std::size_t>(tn);
    const std::size_t ut = static_cast<std::size_t>(t);
    const std::size_t begin = ut * chunk + std::min(ut, extra);
    const std::size_t end = begin + chunk + (ut < extra ? 1 : 0);
    // Reduction in thread order (deterministic), plus gravity and the settling damping, and the
    // kicks; each buffer entry is cleared once read. Rows [r0, r1); buffers [u0, u1] (the others
    // are zero for these rows: adding +0 changes no sum, so the bits do not depend on the set).
    double* Fx = p_.fx.data(); double* Fy = p_.fy.data(); double* Fz = p_.fz.data();
    double* Tx = p_.tx.data(); double* Ty = p_.ty.data(); double* Tz = p_.tz.data();
    const double* mass = p_.mass.data();
    const double* inv_mass = p_.inv_mass.data(); const double* inv_inertia = p_.inv_inertia.data();
    double* vxm = p_.vx.data(); double* vym = p_.vy.data(); double* vzm = p_.vz.data();
    double* wxm = p_.wx.data(); double* wym = p_.wy.data(); double* wzm = p_.wz.data();
    constexpr int kComp = kRot ? 6 : 3;
    double* X = p_.x.data(); double* Y = p_.y.data(); double* Z = p_.z.data();
    double moved2 = 0.0, vmax2 = 0.0, vsum = 0.0;
#if GX_SIM_HAVE_D2
    using batch::D2;
    const D2 zero2 = _mm_setzero_pd();
    const D2 vm = batch::splat<D2>(visc * m0), mg = batch::splat<D2>(m0 * g);
    const D2 a2 = batch::splat<D2>(dtf * im0), bb2 = batch::splat<D2>(dtf * ii0), dt2 = batch::splat<D2>(dt);
    __m128d mv = _mm_setzero_pd(), vm2 = _mm_setzero_pd();
    D2 vs2 = zero2;  // NaN-propagating sum of |v|^2 (max drops NaN)
#endif
    double* const* bufs = buf_ptrs.data();
    auto integrate_rows = [&](std::size_t r0, std::size_t r1, int u0, int u1) __attribute__((always_inline)) {
      std::size_t i_from = r0;
#if GX_SIM_HAVE_D2
      // The usual case of a run (kick, fused next half step, list check, records, monodisperse)
      // two particles per instruction: the same operations as the scalar loop below, lane by lane.
      if (sse_fused) {
        // Everything the loop reads as locals: this lambda runs out of line (called from the force
        // loop), where captured values may alias the stores below as far as the compiler knows, and
        // would be reloaded (and the accumulators stored) for every particle.
        __m128d mv_l = mv, vm2_l = vm2;
        D2 vs2_l = vs2;
        const D2 zero_l = zero2, vm_l = vm, mg_l = mg, a2_l = a2, bb2_l = bb2, dt2_l = dt2;
        double* const recp_l = recp;
        double* const recv_l = recv;
        const double* const ref_l = ref;
        // Components of particles i, i + 1 of an AoS buffer with stride 6, transposed from three
        // two-double loads per particle, into s2 (first buffer: the sum starts from its value, not
        // from 0 + value) or added to it; the buffer's entries are cleared.
        auto take_comps = [&](double* b, std::size_t i, D2 s2[6], bool first) __attribute__((always_inline)) {
          double* p0 = b + kBuf * i;
          double* p1 = p0 + kBuf;
          for (int h = 0; h < kComp; h += 2) {
            const __m128d a = _mm_loadu_pd(p0 + h), c = _mm_loadu_pd(p1 + h);
            s2[h] = first ? D2(_mm_unpacklo_pd(a, c)) : s2[h] + D2(_mm_unpacklo_pd(a, c));
            s2[h + 1] = first ? D2(_mm_unpackhi_pd(a, c)) : s2[h + 1] + D2(_mm_unpackhi_pd(a, c));
          }
          for (int c = 0; c < 12; ++c) p0[c] = 0.0;
        };
        auto pair = [&](std::size_t i, const D2 s2[6]) __attribute__((always_inline)) {
          // State from the records (current: rec_fresh_ or packed above), not the arrays: the
          // arrays are written back once per run() (sync_arrays_from_records) — half the traffic.
          double* q0 = recp_l + kRecP * i;
          double* q1 = q0 + kRecP;
          double* u0p = recv_l + kRecV * i;
          double* u1p = u0p + kRecV;
          const __m128d va = _mm_load_pd(u0p), vb = _mm_load_pd(u1p), vc = _mm_load_pd(u0p + 2), vd = _mm_load_pd(u1p + 2);
          D2 vx = _mm_unpacklo_pd(va, vb), vy = _mm_unpackhi_pd(va, vb), vz = _mm_unpacklo_pd(vc, vd);
          // No settling damping (the vibration): F = sum - m g, not sum - 0 v - m g (the same
          // values, up to the sign of a zero; one dependency on v fewer).
          const D2 fx = damped ? s2[0] - vm_l * vx : s2[0], fy = damped ? s2[1] - vm_l * vy : s2[1],
                   fz = (damped ? s2[2] - vm_l * vz : s2[2]) - mg_l;
          vx = vx + a2_l * fx; vy = vy + a2_l * fy; vz = vz + a2_l * fz;
          vx = vx + a2_l * fx; vy = vy + a2_l * fy; vz = vz + a2_l * fz;
          const D2 v2 = vx * vx + vy * vy + vz * vz;
          vm2_l = _mm_max_pd(v2.v, vm2_l);
          vs2_l = vs2_l + v2;
          const __m128d pa = _mm_load_pd(q0), pb = _mm_load_pd(q1);
          const D2 x = D2(_mm_unpacklo_pd(pa, pb)) + dt2_l * vx, y = D2(_mm_unpackhi_pd(pa, pb)) + dt2_l * vy,
                   z = D2(_mm_unpacklo_pd(_mm_load_sd(q0 + 2), _mm_load_sd(q1 + 2))) + dt2_l * vz;
          D2 wx = zero_l, wy = zero_l, wz = zero_l;
          if constexpr (kRot) {
            const D2 tx = s2[3], ty = s2[4], tz = s2[5];
            const __m128d we = _mm_load_pd(u0p + 4), wf = _mm_load_pd(u1p + 4);
            wx = D2(_mm_unpackhi_pd(vc, vd)) + bb2_l * tx;
            wy = D2(_mm_unpacklo_pd(we, wf)) + bb2_l * ty;
            wz = D2(_mm_unpackhi_pd(we, wf)) + bb2_l * tz;
            wx = wx + bb2_l * tx; wy = wy + bb2_l * ty; wz = wz + bb2_l * tz;
          }
          if (check) {
            const double* r = ref_l + 3 * i;  // x0 y0 z0 x1 y1 z1
            const __m128d r01 = _mm_loadu_pd(r), r23 = _mm_loadu_pd(r + 2), r45 = _mm_loadu_pd(r + 4);
            const D2 dx = x - D2(_mm_shuffle_pd(r01, r23, 2)), dy = y - D2(_mm_shuffle_pd(r01, r45, 1)),
                     dz = z - D2(_mm_shuffle_pd(r23, r45, 2));
            const D2 d2 = dx * dx + dy * dy + dz * dz;
            mv_l = _mm_max_pd(d2.v, mv_l);  // NaN-safe as std::max(moved2, d2): keeps moved2
          }
          _mm_store_pd(q0, _mm_unpacklo_pd(x.v, y.v)); _mm_store_pd(q1, _mm_unpackhi_pd(x.v, y.v));
          _mm_storel_pd(q0 + 2, z.v); _mm_storeh_pd(q1 + 2, z.v);
          _mm_store_pd(u0p, _mm_unpacklo_pd(vx.v, vy.v)); _mm_store_pd(u1p, _mm_unpackhi_pd(vx.v, vy.v));
          if constexpr (kRot) {
            _mm_store_pd(u0p + 2, _mm_unpacklo_pd(vz.v, wx.v)); _mm_store_pd(u1p + 2, _mm_unpackhi_pd(vz.v, wx.v));
            _mm_store_pd(u0p + 4, _mm_unpacklo_pd(wy.v, wz.v)); _mm_store_pd(u1p + 4, _mm_unpackhi_pd(wy.v, wz.v));
          } else {
            _mm_storel_pd(u0p + 2, vz.v); _mm_storeh_pd(u1p + 2, vz.v);
          }
        };
        if (u0 == u1) {
          // One buffer holds every force on these rows (the usual case: all but the band rows).
          double* const b = bufs[u0];
          for (; i_from + 2 <= r1; i_from += 2) {
            D2 s2[6];
            take_comps(b, i_from, s2, true);
            pair(i_from, s2);
          }
        } else {
          for (; i_from + 2 <= r1; i_from += 2) {
            D2 s2[6];
            for (int u = u0; u <= u1; ++u) take_comps(bufs[u], i_from, s2, u == u0);
            pair(i_from, s2);
          }
        }
        mv = mv_l;
        vm2 = vm2_l;
        vs2 = vs2_l;
      }
#endif
      for (std::size_t i = i_from; i < r1; ++i) {
        // Each value is loaded and stored once (the arrays may alias as far as the compiler knows).
        double s[6] = {0, 0, 0, 0, 0, 0};
        for (int u = u0; u <= u1; ++u) {
          double* b = bufs[u] + kBuf * i;
          for (int c = 0; c < kComp; ++c) {
            s[c] = u == u0 ? b[c] : s[c] + b[c];
            b[c] = 0.0;
          }
        }
        const double m = Mono ? m0 : mass[i];
        // The state: from the records in the SSE case (the arrays are stale there), else the arrays.
        double vx, vy, vz, wx0 = 0, wy0 = 0, wz0 = 0, x0, y0, z0;
        if (sse_fused) {
          const double* q = recp + kRecP * i;
          const double* u = recv + kRecV * i;
          x0 = q[0]; y0 = q[1]; z0 = q[2];
          vx = u[0]; vy = u[1]; vz = u[2];
          if constexpr (kRot) {
            wx0 = u[3]; wy0 = u[4]; wz0 = u[5];
          }
        } else {
          x0 = X[i]; y0 = Y[i]; z0 = Z[i];
          vx = vxm[i]; vy = vym[i]; vz = vzm[i];
          if constexpr (kRot) {
            wx0 = wxm[i]; wy0 = wym[i]; wz0 = wzm[i];
          }
        }
        const double fx = damped ? s[0] - visc * m * vx : s[0];
        const double fy = damped ? s[1] - visc * m * vy : s[1];
        const double fz = (damped ? s[2] - visc * m * vz : s[2]) - m * g;
        const double tx = s[3], ty = s[4], tz = s[5];
        if (!sse_fused) {
          Fx[i] = fx; Fy[i] = fy; Fz[i] = fz;
          if constexpr (kRot) {
            Tx[i] = tx; Ty[i] = ty; Tz[i] = tz;
          }
        }
        if (kick) {
          // Second half of velocity Verlet (dem_system.hpp), fused here to save a pass.
          const double a = dtf * (Mono ? im0 : inv_mass[i]);
          vx += a * fx; vy += a * fy; vz += a * fz;
          double wx = 0, wy = 0, wz = 0, b = 0;
          if constexpr (kRot) {
            b = dtf * (Mono ? ii0 : inv_inertia[i]);
            wx = wx0 + b * tx; wy = wy0 + b * ty; wz = wz0 + b * tz;
          }
          if (fuse) {
            // First half of the next step (integrate_first_half), with the same a, b, F, T.
            vx += a * fx; vy += a * fy; vz += a * fz;
            const double v2 = vx * vx + vy * vy + vz * vz;
            vmax2 = std::max(vmax2, v2);
            vsum += v2;
            const double x = x0 + dt * vx, y = y0 + dt * vy, z = z0 + dt * vz;
            if (!sse_fused) {
              X[i] = x; Y[i] = y; Z[i] = z;
            }
            if constexpr (kRot) {
              wx += b * tx; wy += b * ty; wz += b * tz;
            }
            if (check) {
              const double dx = x - ref[3 * i], dy = y - ref[3 * i + 1], dz = z - ref[3 * i + 2];
              moved2 = std::max(moved2, dx * dx + dy * dy + dz * dz);
            }
            if (write_rec) {
              double* q = recp + kRecP * i;
              q[0] = x; q[1] = y; q[2] = z;
              double* u = recv + kRecV * i;
              u[0] = vx; u[1] = vy; u[2] = vz;
              if constexpr (kRot) {
                u[3] = wx; u[4] = wy; u[5] = wz;
              }
            }
          }
          if (!sse_fused) {
            vxm[i] = vx; vym[i] = vy; vzm[i] = vz;
            if constexpr (kRot) {
              wxm[i] = wx; wym[i] = wy; wzm[i] = wz;
            }
          }
        }
      }
    };
    KernelAcc acc;
    if (block_fused) {
      const std::size_t lo = part_[t], hi = part_[t + 1], band = band_[t];
      force_rows<TM, Mono>(ka, lo, hi, buf.data(), acc, tscratch_[t], [&](std::size_t b0, std::size_t b1) {
        const std::size_t r0 = std::max(b0, band);
        if (r0 < b1) integrate_rows(r0, b1, t, t);
      });
      force_done_[t].store(1, std::memory_order_release);
      if (band > lo) {
        for (int u = 0; u < t; ++u)
          for (int spins = 0; force_done_[u].load(std::memory_order_acquire) == 0; ++spins) {
            // More threads than free cores: let the awaited thread run.
            if (spins >= 4000) std::this_thread::yield();
            else _mm_pause();
          }
        integrate_rows(lo, band, 0, t);
      }
    } else {
      auto no_block = [](std::size_t, std::size_t) {};
      if (tn == nt) {
        force_rows<TM, Mono>(ka, part_[t], part_[t + 1], buf.data(), acc, tscratch_[t], no_block);
      } else {
        // Fewer threads than asked for (OpenMP may do that): static rows, and no inner list (its
        // per-thread parts belong to the partition).
        KernelArgs kt = ka;
        kt.inner_mode = 0;
        force_rows<TM, Mono>(kt, begin, end, buf.data(), acc, tscratch_[t], no_block);
#pragma omp atomic write
        inner_lost = 1;
      }
    }
    tlid_[t] = acc.lidf;
    tmax_[t] = acc.maxov;
    tcontacts_[t] = acc.contacts;
    if (!block_fused) {
#pragma omp barrier
      integrate_rows(begin, end, 0, nt - 1);  // the static rows, all buffers
    }
#if GX_SIM_HAVE_D2
    if (sse_fused) {
      double mvs[2];
      _mm_storeu_pd(mvs, mv);
      moved2 = std::max(moved2, mvs[0]);
      moved2 = std::max(moved2, mvs[1]);
      _mm_storeu_pd(mvs, vm2);
      vmax2 = std::max(vmax2, std::max(mvs[0], mvs[1]));
      _mm_storeu_pd(mvs, vs2.v);
      vsum += mvs[0] + mvs[1];
    }
#endif
    tmoved_[t] = moved2;
    tvmax2_[t] = vsum == vsum ? vmax2 : std::numeric_limits<double>::infinity();
  }
  if (inner_lost) inner_valid_ = false;
  constexpr long long kRebalanceSteps = 64;
  if (final_kick_ && nt > 1 && step_ % kRebalanceSteps == 0) rebalance_partition();
  if (pack) rec_static_ok_ = true;
  rec_fresh_ = write_rec;
  if (sse_fused) arrays_stale_ = true;
  next_moved2_ = 0.0;
  for (int u = 0; u < nt; ++u) next_moved2_ = std::max(next_moved2_, tmoved_[u]);
  if (fuse) {
    last_vmax2_ = 0.0;
    for (int u = 0; u < nt; ++u) last_vmax2_ = std::max(last_vmax2_, tvmax2_[u]);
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
