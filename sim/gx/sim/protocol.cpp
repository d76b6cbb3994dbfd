#include "gx/sim/protocol.hpp"
#include "gx/text_scan.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ostream>
#include <sstream>
#include <unordered_map>

#include "gx/ana/order_analysis.hpp"
#include "gx/errors.hpp"

namespace gx::sim {

namespace {
double wall_seconds() {
  using namespace std::chrono;
  return duration<double>(steady_clock::now().time_since_epoch()).count();
}
void require(bool ok, const std::string& what) {
  if (!ok) throw UsageError(what);
}
double sphere_volume(double r) { return 4.0 / 3.0 * kPi * r * r * r; }
}  // namespace

RunSettings derive_settings(const Config& c) {
  RunSettings s;
  const double D = c.get_double("container.diameter"), d = c.get_double("particles.diameter");
  s.count = c.get_int("particles.count");
  require(d > 0, "particles.diameter must be > 0");
  require(D > 2 * d, "container.diameter must exceed two particle diameters");
  require(s.count >= 1 && s.count <= 50000000, "particles.count must be in [1, 5e7]");
  s.container_radius = 0.5 * D;
  s.particle_radius = 0.5 * d;
  s.container_height = c.get_double("container.height");
  Material& m = s.system.material;
  m.density = c.get_double("particles.density");
  m.youngs_modulus = c.get_double("material.youngs_modulus") * c.get_double("material.stiffness_scale");
  m.poisson_ratio = c.get_double("material.poisson_ratio");
  m.restitution = c.get_double("material.restitution");
  m.friction = c.get_double("material.friction");
  require(m.density > 0, "particles.density must be > 0");
  require(m.youngs_modulus > 0, "material.youngs_modulus x material.stiffness_scale must be > 0");
  require(m.poisson_ratio >= 0 && m.poisson_ratio < 0.5, "material.poisson_ratio must be in [0, 0.5)");
  require(m.restitution > 0 && m.restitution <= 1, "material.restitution must be in (0, 1]");
  require(m.friction >= 0, "material.friction must be >= 0");
  s.system.model.tangential = m.friction > 0 ? TangentialModel::history : TangentialModel::none;
  s.system.model.tangential_damping = c.get_bool("contact.tangential_damping");
  s.system.model.limit_force = c.get_bool("contact.limit_force");
  s.system.gravity = c.get_double("gravity");
  require(s.system.gravity >= 0, "gravity must be >= 0");
  s.amplitude = c.get_double("vibration.amplitude");
  // Table 1 gives A in units of d (0.1 d, 0.2 d): a study axis over d or a --like run keeps A/d.
  const double amplitude_d = c.get_double("vibration.amplitude_d");
  require(amplitude_d >= 0 && amplitude_d < 10, "vibration.amplitude_d must be in [0, 10)");
  if (amplitude_d > 0) s.amplitude = amplitude_d * d;
  s.frequency = c.get_double("vibration.frequency");
  s.periods = c.get_int("vibration.periods");
  require(s.amplitude >= 0 && s.amplitude < 10 * d, "vibration.amplitude must be in [0, 10 d)");
  require(s.frequency > 0, "vibration.frequency must be > 0");
  require(s.periods >= 0, "vibration.periods must be >= 0");
  s.lid = c.get_bool("lid.enabled");
  s.lid_pressure = c.get_double("lid.pressure");
  require(!s.lid || s.lid_pressure > 0, "lid.pressure must be > 0 with lid.enabled");
  s.lid_mass = s.system.gravity > 0 ? s.lid_pressure * kPi * s.container_radius * s.container_radius / s.system.gravity
                                    : s.lid_pressure;
  s.system.threads = static_cast<int>(c.get_int("threads"));
  require(s.system.threads >= 1 && s.system.threads <= 1024, "threads must be in [1, 1024]");
  s.system.skin = c.get_double("neighbour.skin") * d;
  require(s.system.skin > 0 && s.system.skin <= 2 * d, "neighbour.skin must be in (0, 2] diameters");
  s.insert_fraction = c.get_double("insert.packing_fraction");
  require(s.insert_fraction > 0.01 && s.insert_fraction <= 0.35, "insert.packing_fraction must be in (0.01, 0.35]");
  const double rin = s.container_radius - s.particle_radius;
  s.insert_height = s.count * sphere_volume(s.particle_radius) / (s.insert_fraction * kPi * rin * rin) + d;
  s.terminal_velocity = c.get_double("settle.terminal_velocity");
  require(s.terminal_velocity >= 0, "settle.terminal_velocity must be >= 0");
  s.system.viscous = 0.0;
  s.settle_vrms = c.get_double("settle.rms_velocity");
  s.settle_max_time = c.get_double("settle.max_time");
  s.relax_vrms = c.get_double("relax.rms_velocity");
  s.relax_max_time = c.get_double("relax.max_time");
  require(s.settle_vrms > 0 && s.relax_vrms > 0, "settle/relax.rms_velocity must be > 0");
  require(s.settle_max_time > 0 && s.relax_max_time >= 0, "settle.max_time must be > 0, relax.max_time >= 0");
  s.output_every = c.get_int("output.every_periods");
  s.checkpoint_every = c.get_int("checkpoint.every_periods");
  require(s.output_every >= 1, "output.every_periods must be >= 1");
  require(s.checkpoint_every >= 1, "checkpoint.every_periods must be >= 1");
  s.until_f6 = c.get_double("until_f6");
  require(s.until_f6 <= 1.0, "until_f6 must be <= 1");
  const long long seed = c.get_int("seed");
  require(seed >= 0, "seed must be >= 0");
  s.seed = static_cast<std::uint64_t>(seed);

  s.rayleigh_time = rayleigh_time(s.particle_radius, m);
  double dt = c.get_double("time.dt");
  require(dt >= 0, "time.dt must be >= 0");
  // Velocity Verlet with Hertz contacts is unstable beyond a fraction of the Rayleigh time.
  {
    char msg[160];
    std::snprintf(msg, sizeof msg, "time.dt = %g s exceeds the Rayleigh time %.3g s (unstable; 0 picks "
                  "time.rayleigh_fraction x the Rayleigh time)", dt, s.rayleigh_time);
    require(dt <= s.rayleigh_time, msg);
  }
  if (dt == 0) {
    const double frac = c.get_double("time.rayleigh_fraction");
    require(frac > 0 && frac <= 1, "time.rayleigh_fraction must be in (0, 1]");
    dt = frac * s.rayleigh_time;
  }
  const double period = 1.0 / s.frequency;
  s.steps_per_period = static_cast<long long>(std::ceil(period / dt - 1e-9));
  s.system.dt = period / static_cast<double>(s.steps_per_period);

  // Overlap estimate at the worst impact: sphere on a wall (m* = m, R* = r, the larger overlap).
  const double mass = m.density * sphere_volume(s.particle_radius);
  const double e_eff = effective_youngs_modulus(m, m);
  const double v_vib = 2.0 * s.amplitude * 2.0 * kPi * s.frequency;
  const double v_settle = s.terminal_velocity > 0 ? s.terminal_velocity
                                                  : std::sqrt(2.0 * s.system.gravity * s.insert_height);
  s.impact_velocity = std::max(v_vib, v_settle);
  s.max_overlap_estimate = hertz_max_overlap(mass, s.particle_radius, e_eff, s.impact_velocity);
  s.max_overlap_limit = c.get_double("time.max_overlap_fraction") * d;
  if (s.max_overlap_estimate > s.max_overlap_limit) {
    std::ostringstream os;
    os << "estimated maximum overlap " << s.max_overlap_estimate / d * 100 << " % of d at impact velocity "
       << s.impact_velocity << " m/s exceeds " << s.max_overlap_limit / d * 100
       << " % (raise material.stiffness_scale or lower settle.terminal_velocity / vibration.amplitude)";
    throw UsageError(os.str());
  }
  return s;
}

void print_settings(std::ostream& os, const RunSettings& s) {
  const Material& m = s.system.material;
  const double d = 2 * s.particle_radius;
  char buf[1024];
  std::snprintf(buf, sizeof buf,
                "demsim: N=%lld d=%.4g m D=%.4g m E=%.4g Pa nu=%.3g e=%.3g mu=%.3g A=%.4g m f=%.4g Hz P=%lld\n"
                "demsim: Rayleigh time %.4g s, dt %.4g s (%.3f T_R, %lld steps/period), skin %.3g d, threads %d\n"
                "demsim: max overlap estimate %.3g %% of d at %.3g m/s (limit %.3g %%); lid %s, %.3g kg (%.3g Pa)\n",
                s.count, d, 2 * s.container_radius, m.youngs_modulus, m.poisson_ratio, m.restitution, m.friction,
                s.amplitude, s.frequency, s.periods, s.rayleigh_time, s.system.dt, s.system.dt / s.rayleigh_time,
                s.steps_per_period, s.system.skin / d, s.system.threads, s.max_overlap_estimate / d * 100,
                s.impact_velocity, s.max_overlap_limit / d * 100, s.lid ? "on" : "off", s.lid_mass, s.lid_pressure);
  os << buf;
}

Protocol::Protocol(const Config& config, std::string output_path, std::string checkpoint_path)
    : config_(config),
      settings_(derive_settings(config)),
      output_path_(std::move(output_path)),
      checkpoint_path_(std::move(checkpoint_path)) {
  Walls w;
  w.cylinder.radius = settings_.container_radius;
  w.bottom.amplitude = settings_.amplitude;
  w.bottom.frequency = settings_.frequency;
  w.lid.mass = settings_.lid_mass;
  sys_ = std::make_unique<DemSystem>(settings_.system, w);
  rng_.seed(settings_.seed);
  writer_ = std::make_unique<TrajectoryWriter>(output_path_, run_parameters(config_, settings_));
}

std::map<std::string, std::string> run_parameters(const Config& config, const RunSettings& s) {
  std::map<std::string, std::string> p = config.values();
  auto put = [&](const char* key, double v) { p[std::string("derived.") + key] = text::format_double(v); };
  put("dt", s.system.dt);
  put("rayleigh_time", s.rayleigh_time);
  put("steps_per_period", static_cast<double>(s.steps_per_period));
  put("youngs_modulus", s.system.material.youngs_modulus);
  put("container_radius", s.container_radius);
  put("container_height", s.container_height);
  put("particle_radius", s.particle_radius);
  put("amplitude", s.amplitude);
  put("frequency", s.frequency);
  put("lid_mass", s.lid_mass);
  put("skin", s.system.skin);
  put("gravity", s.system.gravity);
  return p;
}

void Protocol::insert_random() {
  const double r = settings_.particle_radius, d = 2 * r;
  const double rin = settings_.container_radius - r;
  const double h = settings_.insert_height;
  std::uniform_real_distribution<double> u(0.0, 1.0);
  // Hash grid of cell d for the overlap test.
  std::unordered_map<long long, std::vector<int>> grid;
  auto key = [&](int ix, int iy, int iz) { return (static_cast<long long>(iz) * 4096 + (iy + 2048)) * 4096 + (ix + 2048); };
  auto& p = sys_->particles();
  std::vector<double> xs, ys, zs;
  for (long long k = 0; k < settings_.count; ++k) {
    bool placed = false;
    for (int attempt = 0; attempt < 100000 && !placed; ++attempt) {
      const double rho = rin * std::sqrt(u(rng_)), phi = 2 * kPi * u(rng_);
      const double x = rho * std::cos(phi), y = rho * std::sin(phi), z = r + (h - 2 * r) * u(rng_);
      const int ix = static_cast<int>(std::floor(x / d)), iy = static_cast<int>(std::floor(y / d)),
                iz = static_cast<int>(std::floor(z / d));
      bool ok = true;
      for (int a = -1; a <= 1 && ok; ++a)
        for (int b = -1; b <= 1 && ok; ++b)
          for (int c = -1; c <= 1 && ok; ++c) {
            const auto it = grid.find(key(ix + a, iy + b, iz + c));
            if (it == grid.end()) continue;
            for (int j : it->second) {
              const double dx = x - xs[j], dy = y - ys[j], dz = z - zs[j];
              if (dx * dx + dy * dy + dz * dz < d * d) {
                ok = false;
                break;
              }
            }
          }
      if (!ok) continue;
      grid[key(ix, iy, iz)].push_back(static_cast<int>(xs.size()));
      xs.push_back(x);
      ys.push_back(y);
      zs.push_back(z);
      p.add(k, x, y, z, r, settings_.system.material.density);
      placed = true;
    }
    if (!placed) throw Error("random insertion failed: no free place for sphere " + std::to_string(k));
  }
  sys_->set_viscous(settings_.terminal_velocity > 0 ? settings_.system.gravity / settings_.terminal_velocity : 0.0);
  sys_->initialise();
  state_ = ProtocolState{};
  state_.stage = kSettle;
  state_.stage_t0 = sys_->time();
  state_.stage_step0 = sys_->step_count();
}

void Protocol::start_from_packing(const Packing& pack) {
  if (pack.size() == 0) throw InputError(pack.provenance.input_path, "the initial packing has no particles");
  auto& p = sys_->particles();
  const double R = settings_.container_radius;
  for (std::size_t i = 0; i < pack.size(); ++i) {
    const Vec3& x = pack.position[i];
    const double r = pack.radius[i];
    if (!(r > 0) || std::hypot(x.x(), x.y()) > R + 0.5 * r || x.z() < 0.5 * r - 1e-12)
      throw InputError(pack.provenance.input_path, "initial particle " + std::to_string(pack.id[i]) +
                                                       " lies outside the container (D = " + std::to_string(2 * R) + " m)");
    p.add(pack.id[i], x.x(), x.y(), x.z(), r, settings_.system.material.density);
    if (pack.has_velocity()) {
      p.vx.back() = pack.velocity[i].x();
      p.vy.back() = pack.velocity[i].y();
      p.vz.back() = pack.velocity[i].z();
    }
  }
  sys_->initialise();
  // Overlaps beyond the limit release elastic energy that blows the bed apart (e.g. a bed settled in
  // a slightly wider container, or at a softer stiffness): refuse it, as for the settings.
  const double overlap = sys_->force_stats().max_overlap;
  if (overlap > settings_.max_overlap_limit) {
    std::ostringstream os;
    os << "the initial packing overlaps by " << overlap / (2 * settings_.particle_radius) * 100
       << " % of d (limit " << settings_.max_overlap_limit / (2 * settings_.particle_radius) * 100
       << " %, time.max_overlap_fraction) in the configured container (D = " << 2 * R
       << " m) at E = " << settings_.system.material.youngs_modulus
       << " Pa; check container.diameter or relax the packing at a lower stiffness first";
    throw InputError(pack.provenance.input_path, os.str());
  }
  state_ = ProtocolState{};
  state_.stage = kPrepare;
  state_.stage_t0 = sys_->time();
  state_.stage_step0 = sys_->step_count();
}

void Protocol::resume() {
  const CheckpointHeader h = read_checkpoint_header(checkpoint_path_);
  // The particles are created by the checkpoint itself.
  read_checkpoint_state(checkpoint_path_, *sys_);
  state_ = h.state;
  std::istringstream rs(state_.rng_state);
  rs >> rng_;
  writer_->resume_at(static_cast<std::size_t>(state_.frames_written));
  // The progress line shows the packing fraction of the last frame, which the checkpoint does not hold;
  // the current one stands in for it until the next frame (it printed 0 before).
  last_phi_ = global_packing_fraction(*sys_);
}

void Protocol::save_checkpoint() {
  CheckpointHeader h;
  h.config = config_.values();
  h.output_path = output_path_;
  std::ostringstream rs;
  rs << rng_;
  state_.rng_state = rs.str();
  state_.frames_written = writer_->frames_written();
  h.state = state_;
  write_checkpoint(checkpoint_path_, h, *sys_);
}

double Protocol::compute_f6() {
  Packing f = make_frame(*sys_, kFrameVibrating, 0.0, false);
  ana::OrderAnalysis oa;
  oa.compute(f);
  return oa.result().F6;
}

void Protocol::write_frame(int stage) {
  Packing f = make_frame(*sys_, stage, static_cast<double>(state_.periods_done), true);
  f.provenance = provenance_;
  if (f.provenance.tool.empty()) f.provenance.tool = "demsim";
  f.container.cylinder.height = settings_.container_height;
  if (f.observables.count("F6")) state_.last_f6 = f.observables["F6"];
  last_phi_ = f.observables["packing_fraction"];
  writer_->append(f);
  state_.frames_written = writer_->frames_written();
}

void Protocol::progress_line(std::ostream* os, const char* stage, bool force) {
  if (!os) return;
  const double now = wall_seconds();
  if (!force && now - wall_last_ < 2.0) return;
  const double dtw = now - wall_last_;
  const long long ds = sys_->step_count() - steps_last_;
  const double rate = dtw > 0 ? static_cast<double>(ds) * sys_->particles().size() / dtw : 0.0;
  wall_last_ = now;
  steps_last_ = sys_->step_count();
  double eta = -1;
  if (state_.stage == kVibrate && rate > 0) {
    const long long left = settings_.periods * settings_.steps_per_period - (sys_->step_count() - state_.stage_step0);
    eta = static_cast<double>(left) * sys_->particles().size() / rate;
  }
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "demsim: %-7s periods %lld/%lld  t=%.5f s  F6=%.4f  phi=%.4f  KE=%.3g J  %.3g particle-steps/s  "
                "max overlap %.3g %% d  %s%.0f s\n",
                stage, state_.periods_done, settings_.periods, sys_->time(), state_.last_f6, last_phi_,
                sys_->kinetic_energy(), rate, sys_->force_stats().max_overlap / (2 * settings_.particle_radius) * 100,
                eta >= 0 ? "vibration ETA " : "elapsed ", eta >= 0 ? eta : now - wall_start_);
  *os << buf << std::flush;
}

bool Protocol::settle_like(double vrms_limit, double max_time, const std::function<bool()>& interrupted,
                           std::ostream* progress, const char* name) {
  const long long check = std::max<long long>(1, static_cast<long long>(std::llround(1e-3 / sys_->params().dt)));
  const double n = static_cast<double>(sys_->particles().size());
  for (;;) {
    sys_->run(check);
    double m = 0;
    for (double mm : sys_->particles().mass) m += mm;
    const double vrms = std::sqrt(2.0 * sys_->translational_kinetic_energy() / m);
    (void)n;
    if (vrms > vrms_limit) state_.moved = 1;
    last_phi_ = global_packing_fraction(*sys_);
    progress_line(progress, name, false);
    if (state_.moved && vrms < vrms_limit) return true;
    if (sys_->time() - state_.stage_t0 > max_time) {
      if (progress) *progress << "demsim: warning: " << name << " reached its time limit at rms velocity " << vrms << " m/s\n";
      return true;
    }
    if (interrupted()) return false;
  }
}

void Protocol::prepare_vibration() {
  sys_->set_viscous(0.0);
  auto& p = sys_->particles();
  FreeLid& lid = sys_->walls().lid;
  if (settings_.lid) {
    double top = 0;
    for (std::size_t i = 0; i < p.size(); ++i) top = std::max(top, p.z[i] + p.radius[i]);
    lid.present = true;
    lid.z = top;
    lid.v = 0.0;
  }
  sys_->compute_forces(false);
  write_frame(kFrameInitial);
  sys_->walls().bottom.active = settings_.periods > 0 && settings_.amplitude > 0;
  sys_->walls().bottom.t0 = sys_->time();
  state_.stage = kVibrate;
  state_.stage_t0 = sys_->time();
  state_.stage_step0 = sys_->step_count();
  state_.periods_done = 0;
}

bool Protocol::vibrate(const std::function<bool()>& interrupted, std::ostream* progress) {
  const long long spp = settings_.steps_per_period;
  const long long total = settings_.periods * spp;
  const long long chunk = 2000;
  for (;;) {
    const long long k = sys_->step_count() - state_.stage_step0;
    if (k >= total) break;
    const long long to_period_end = spp - (k % spp);
    sys_->run(std::min(chunk, to_period_end));
    const long long k2 = sys_->step_count() - state_.stage_step0;
    if (k2 % spp == 0) {
      state_.periods_done = k2 / spp;
      bool stop = false;
      if (settings_.until_f6 >= 0) {
        state_.last_f6 = compute_f6();
        stop = state_.last_f6 >= settings_.until_f6;
      }
      if (state_.periods_done % settings_.output_every == 0 || state_.periods_done == settings_.periods || stop)
        write_frame(kFrameVibrating);
      if (stop) {
        if (progress) *progress << "demsim: F6 = " << state_.last_f6 << " reached until_f6 after " << state_.periods_done << " periods\n";
        break;
      }
      if (state_.periods_done % settings_.checkpoint_every == 0) save_checkpoint();
      progress_line(progress, "vibrate", false);
    }
    if (interrupted()) return false;
  }
  sys_->walls().bottom.active = false;
  state_.stage = kRelax;
  state_.stage_t0 = sys_->time();
  state_.stage_step0 = sys_->step_count();
  state_.moved = 1;  // relaxing starts from motion
  return true;
}

bool Protocol::run(const std::function<bool()>& interrupted, std::ostream* progress) {
  wall_start_ = wall_last_ = wall_seconds();
  steps_last_ = sys_->step_count();
  auto stop = [&]() {
    save_checkpoint();
    writer_->close();
    return false;
  };
  if (state_.stage == kSettle) {
    if (!settle_like(settings_.settle_vrms, settings_.settle_max_time, interrupted, progress, "settle")) return stop();
    state_.stage = kPrepare;
    progress_line(progress, "settled", true);
  }
  if (state_.stage == kPrepare) {
    prepare_vibration();
    save_checkpoint();
  }
  if (state_.stage == kVibrate) {
    if (!vibrate(interrupted, progress)) return stop();
    save_checkpoint();
  }
  if (state_.stage == kRelax) {
    if (settings_.relax_max_time > 0 &&
        !settle_like(settings_.relax_vrms, settings_.relax_max_time, interrupted, progress, "relax"))
      return stop();
    write_frame(kFrameFinal);
    state_.stage = kDone;
    save_checkpoint();
    progress_line(progress, "done", true);
  }
  writer_->finish();
  return true;
}

}  // namespace gx::sim
