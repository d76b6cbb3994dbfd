// The paper's simulation protocol ("Simulation setup"): insert N spheres randomly without overlap
// into the cylinder, settle under gravity until at rest (the initial state), put the free lid on
// the top layer, vibrate the bottom plate as z_b = A sin(2 pi f t) for P periods, relax until at
// rest. Frames at phase 0 every `output.every_periods`; checkpoints every
// `checkpoint.every_periods` and on interruption.
//
// Time step: dt = time.rayleigh_fraction (default 0.2) x T_R, T_R = pi r sqrt(rho/G)/(0.1631 nu +
// 0.8766), rounded down so that a period is a whole number of steps (frames at exactly phase 0).
// Stiffness scaling: material.stiffness_scale s multiplies E; T_R and dt scale as s^(-1/2), the
// maximum overlap as s^(-2/5). The maximum overlap is estimated for a sphere hitting a wall at
// v = max(2 A 2 pi f, v_settle) (plate moving up at A w meets a sphere falling at A w; v_settle =
// the settling terminal velocity, or the free-fall speed from the insertion height without
// settling damping): delta_max = (15 m v^2 / (16 E* sqrt(r)))^(2/5). Runs whose estimate exceeds
// time.max_overlap_fraction (1 %) of d are rejected.
// Settling uses a global viscous damping F = -m (g / v_term) v (LIGGGHTS fix viscous) so that
// spheres reach the bed at most at v_term: preparation only, off once settled.
#pragma once
#include <cstdint>
#include <functional>
#include <iosfwd>
#include <memory>
#include <random>
#include <string>

#include "gx/packing.hpp"
#include "gx/sim/checkpoint.hpp"
#include "gx/sim/config.hpp"
#include "gx/sim/dem_system.hpp"
#include "gx/sim/trajectory_writer.hpp"

namespace gx::sim {

struct RunSettings {
  SystemParams system;
  double container_radius = 0, particle_radius = 0, container_height = 0;
  long long count = 0;
  double amplitude = 0, frequency = 0;
  long long periods = 0, steps_per_period = 0;
  bool lid = true;
  double lid_pressure = 0, lid_mass = 0;
  double insert_fraction = 0.3, insert_height = 0;
  double terminal_velocity = 0, settle_vrms = 0, settle_max_time = 0, relax_vrms = 0, relax_max_time = 0;
  long long output_every = 1, checkpoint_every = 1;
  double until_f6 = -1;
  std::uint64_t seed = 1;
  // Diagnostics.
  double rayleigh_time = 0, impact_velocity = 0, max_overlap_estimate = 0, max_overlap_limit = 0;
};

// Validates the configuration and derives dt, lid mass, overlap estimate. UsageError (exit 2)
// for impossible values and for an overlap estimate above the limit.
RunSettings derive_settings(const Config& config);
void print_settings(std::ostream& os, const RunSettings& s);
// What sim.h5 records under /parameters/run: every configuration key with its effective value, plus
// "derived.*" (dt, Rayleigh time, steps per period, effective E, container, lid mass ...; SI units).
std::map<std::string, std::string> run_parameters(const Config& config, const RunSettings& s);

class Protocol {
 public:
  enum Stage : int { kSettle = 0, kPrepare = 1, kVibrate = 2, kRelax = 3, kDone = 4 };

  Protocol(const Config& config, std::string output_path, std::string checkpoint_path);
  DemSystem& system() { return *sys_; }
  const RunSettings& settings() const { return settings_; }
  const ProtocolState& state() const { return state_; }

  void insert_random();                          // random insertion; next: settle
  void start_from_packing(const Packing& pack);  // given packing (container frame); next: lid + vibrate
  void resume();                                 // state from the checkpoint file
  // Runs to the end or until interrupted() returns true (then writes a checkpoint and returns false).
  bool run(const std::function<bool()>& interrupted, std::ostream* progress);
  void save_checkpoint();
  // Where the frames are being written (the output, or OUTPUT.part while an older output exists).
  const std::string& output_in_progress() { return writer_->working_path(); }
  // Tool, version, command line and input of this run: stored in sim.h5 (/parameters/provenance).
  void set_provenance(Provenance provenance) { provenance_ = std::move(provenance); }

 private:
  bool settle_like(double vrms_limit, double max_time, const std::function<bool()>& interrupted, std::ostream* progress,
                   const char* name);
  void prepare_vibration();
  bool vibrate(const std::function<bool()>& interrupted, std::ostream* progress);
  void write_frame(int stage);
  double compute_f6();
  void progress_line(std::ostream* os, const char* stage, bool force);

  Config config_;
  Provenance provenance_;
  RunSettings settings_;
  std::string output_path_, checkpoint_path_;
  std::unique_ptr<DemSystem> sys_;
  std::unique_ptr<TrajectoryWriter> writer_;
  ProtocolState state_;
  std::mt19937_64 rng_;
  double wall_last_ = 0, wall_start_ = 0;
  long long steps_last_ = 0;
  double last_phi_ = 0;
};

}  // namespace gx::sim
