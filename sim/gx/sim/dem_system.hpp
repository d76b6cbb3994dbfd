// The DEM engine: spheres in the container (walls.hpp) with the LIGGGHTS Hertz-Mindlin contact law
// (contact_model.hpp), a Verlet list (neighbour_list.hpp) and velocity Verlet for translation and
// rotation of the spheres and for the lid (as LIGGGHTS fix nve/sphere: v += dt/2 F/m, x += dt v,
// w += dt/2 T/I | new forces | v += dt/2 F/m, w += dt/2 T/I; exact for constant forces, second order
// and time-reversible otherwise), fused with the force loop's per-particle passes.
// Force loop: OpenMP over rows of the half list, each thread accumulating into its own force
// buffer, buffers summed in thread order: no atomics, and for a fixed thread count the result is
// deterministic (bit-identical between runs and across checkpoint/resume). The rows per thread
// follow the contacts (rebalanced every 64 steps from the counts of the last evaluation).
// Inner list (inside run()): the Verlet skin must cover the fastest particle over tens of steps of
// the softest setting, so most list pairs are not in contact (at 63 GPa ~4 pairs, <1 contact per
// particle). Every ~inner_list_steps steps one pass over the list keeps the pairs within
// r_i + r_j + s2 and the rows within s2 of a wall, with s2 sized from the current speeds; the
// steps in between test only those, until the accumulated displacement bound sum(dt |v|_max)
// (twice for a pair; particle plus wall speed for a wall) reaches s2. A pair left out cannot
// touch in that time, so the contacts, their order and the results are the same bits as without
// the inner list (tested).
// Units SI; lab frame (z up, origin at the bottom plate's rest position on the axis).
#pragma once
#include <vector>
#include <atomic>
#include <memory>

#include "gx/sim/contact_history.hpp"
#include "gx/sim/contact_model.hpp"
#include "gx/sim/material.hpp"
#include "gx/sim/neighbour_list.hpp"
#include "gx/sim/particle_data.hpp"
#include "gx/sim/walls.hpp"

namespace gx::sim {

struct SystemParams {
  Material material;
  ContactModelSpec model;
  double gravity = 9.8;     // m/s^2, along -z
  double dt = 1e-7;         // s
  double skin = 0.0;        // m; <= 0: 0.1 x the largest diameter
  int threads = 1;
  double viscous = 0.0;     // global viscous damping F = -viscous m v (1/s); settling only
  bool walls_enabled = true;
  // Inner list (dem_system.cpp): steps it should last at the current speeds; 0 disables it.
  int inner_list_steps = 20;
};

// Per-thread candidate contacts of one block of rows, and the thread's inner list (dem_system.cpp).
struct ContactScratch {
  std::vector<uint32_t> ci, cj, ck;
  // Inner list: the list pairs (i, j, k) within r_i + r_j + s2 at its build and the rows within
  // s2 of a wall, with per-block offsets (blocks of the thread's rows, dem_system.cpp).
  std::vector<uint32_t> ii, ij, ik, iblock, wrow, wblock;
  // Rows where the thread's blocks start (+ its end) and their estimated cost (last evaluation).
  std::vector<uint32_t> brow;
  std::vector<double> bcost;
  // Wall contacts of a block (force_rows step 3): row, wall, geometry, force and torque.
  std::vector<uint32_t> wc_i;
  std::vector<uint8_t> wc_w;
  std::vector<double> wc_g, wc_out;
};

struct ForceStats {
  double max_overlap = 0.0;  // largest overlap of the last force evaluation (m)
  std::size_t contacts = 0;  // sphere-sphere contacts of the last force evaluation
};

class DemSystem {
 public:
  DemSystem(SystemParams params, Walls walls);

  ParticleData& particles() { return p_; }
  const ParticleData& particles() const { return p_; }
  Walls& walls() { return walls_; }
  const Walls& walls() const { return walls_; }
  ContactHistory& history() { return hist_; }
  // Force-loop rows per thread (threads + 1 boundaries; dem_system.cpp compute_partition), kept in
  // checkpoints so that a resumed run uses the same one.
  std::vector<uint32_t>& partition_mut() { return part_; }
  NeighbourList& list() { return list_; }
  const SystemParams& params() const { return params_; }
  void set_viscous(double v) { params_.viscous = v; }
  void restore_skin(double s) {
    params_.skin = s;
    list_.set_skin(s);
  }
  void set_threads(int t);
  // Recomputes what the force loop derives from the list and the pair history (the row of each
  // pair, the touch flags); after the list or the history was replaced from outside (checkpoint).
  void refresh_list_state();

  double time() const { return time_; }
  long long step_count() const { return step_; }
  void set_clock(double t, long long step) { time_ = t; step_ = step; }

  // After adding or replacing particles: rebuilds the list, sizes the history and computes the
  // forces without advancing the history (like LAMMPS setup).
  void initialise();
  // Recomputes what is derived from the particle set (uniform radius/mass fast path); after a restore.
  void update_uniformity();
  // Advances by one time step.
  void step();
  // Advances by `steps` time steps (same bits as calling step() that often).
  void run(long long steps);
  // Forces for the current state; advance_history = false leaves the tangential history unchanged.
  void compute_forces(bool advance_history);

  double kinetic_energy() const;              // translational + rotational (J), spheres only
  double translational_kinetic_energy() const;
  const ForceStats& force_stats() const { return stats_; }
  const PairCoefficients& pair_coefficients() const { return pp_; }
  const PairCoefficients& wall_coefficients() const { return pw_; }
  // Force evaluations that built / used the inner list (dem_system.cpp) since construction.
  long long inner_builds() const { return inner_builds_; }
  long long inner_uses() const { return inner_uses_; }

 private:
  // Kernel instantiated per tangential model and for the monodisperse fast path, so that neither
  // branch is taken inside the contact loop.
  template <TangentialModel TM, bool Mono>
  void compute_forces_impl(double dt_history);
  void rebuild();
  double integrate_first_half();
  void choose_inner_mode();
  void sync_arrays_from_records();
  void compute_partition();
  void rebalance_partition();
  double wall_speed_bound() const;

  SystemParams params_;
  Walls walls_;
  ParticleData p_;
  NeighbourList list_;
  ContactHistory hist_;
  PairCoefficients pp_, pw_;
  double time_ = 0.0;
  long long step_ = 0;
  std::vector<std::vector<double>> tbuf_;
  std::vector<double> tlid_, tmax_;
  std::vector<double> rec_;  // packed per-particle state of the force loop (dem_system.cpp)
  std::vector<std::size_t> tcontacts_;
  std::vector<uint32_t> row_;    // row (i) of each half-list pair
  std::vector<uint8_t> touch_;   // pair in contact at the last force evaluation (history may be != 0)
  std::vector<uint8_t> wtouch_;  // per particle, bit w: wall w's history may be != 0
  std::vector<ContactScratch> tscratch_;
  std::vector<uint32_t> part_;
  ForceStats stats_;
  bool final_kick_ = false;
  bool fuse_next_ = false;      // compute_forces also does the first half of the next step
  double next_moved2_ = 0.0;    // its largest squared displacement since the last build
  std::vector<double> tmoved_;
  bool rec_static_ok_ = false;  // rec_'s radius and mass fields match the particles
  bool rec_fresh_ = false;      // rec_ matches the particles entirely (set by integrate_first_half)
  bool mono_ = false;  // all radii and masses equal (set by initialise)
  bool arrays_stale_ = false;  // inside run(): positions and velocities live in rec_ only
  // Inner list state: valid for the positions since its build while the particles moved at most
  // inner_disp_p_ and the walls at most inner_disp_w_ (bounds accumulated from the speeds).
  bool inner_valid_ = false;
  int inner_threads_ = 0;
  double inner_s2_ = 0.0, inner_disp_p_ = 0.0, inner_disp_w_ = 0.0;
  double last_vmax2_ = 0.0;         // largest |v|^2 of the last position update
  std::vector<double> tvmax2_;
  int inner_mode_ = 0;              // of the current evaluation: 0 off, 1 build, 2 use
  long long inner_builds_ = 0, inner_uses_ = 0;
  // Block-fused integration (compute_forces_impl): rows [part_[t], band_[t]) of thread t are the
  // neighbours of lower threads' rows (they get forces from those threads, who also read their
  // positions); the thread integrates them last, once every lower thread has finished its force
  // loop. band_ belongs to part_ and the list (list_gen_).
  void update_band();
  double measured_moved2();
  bool track_moved_ = true;  // the fused pass measures the displacement since the list build
  std::vector<uint32_t> band_, band_part_;
  unsigned long long list_gen_ = 0, band_list_gen_ = ~0ULL;
  std::unique_ptr<std::atomic<int>[]> force_done_;
  int force_done_n_ = 0;
};

}  // namespace gx::sim
