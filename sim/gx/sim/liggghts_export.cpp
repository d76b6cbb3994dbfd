#include "gx/sim/liggghts_export.hpp"

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "gx/atomic_file.hpp"
#include "gx/errors.hpp"

namespace gx::sim {

namespace {
void write_text(const std::string& path, const std::string& text) {
  AtomicOutput out(path);
  {
    std::ofstream s(out.temp_path());
    s << text;
    if (!s) throw Error("cannot write " + out.temp_path());
  }
  out.commit();
}
// Square plate of half-width h at z = 0 (two triangles, normal +z or -z).
std::string plate_stl(const char* name, double h, bool up) {
  std::ostringstream s;
  s.precision(10);
  const double nz = up ? 1 : -1;
  auto tri = [&](double ax, double ay, double bx, double by, double cx, double cy) {
    s << " facet normal 0 0 " << nz << "\n  outer loop\n";
    s << "   vertex " << ax << " " << ay << " 0\n   vertex " << bx << " " << by << " 0\n   vertex " << cx << " " << cy
      << " 0\n";
    s << "  endloop\n endfacet\n";
  };
  s << "solid " << name << "\n";
  if (up) {
    tri(-h, -h, h, -h, h, h);
    tri(-h, -h, h, h, -h, h);
  } else {
    tri(-h, -h, h, h, h, -h);
    tri(-h, -h, -h, h, h, h);
  }
  s << "endsolid " << name << "\n";
  return s.str();
}
}  // namespace

void write_liggghts_deck(const std::string& dir, const Config& config, const RunSettings& s) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(fs::path(dir) / "meshes", ec);
  if (ec) throw Error("cannot create " + dir + "/meshes: " + ec.message());
  const Material& m = s.system.material;
  const double R = s.container_radius, r = s.particle_radius, d = 2 * r;
  const double T = 1.0 / s.frequency;
  const double dt = s.system.dt;
  const double mass = m.density * 4.0 / 3.0 * kPi * r * r * r;
  const double settle_time =
      s.terminal_velocity > 0 ? s.insert_height / s.terminal_velocity + 0.2 : std::sqrt(2 * s.insert_height / s.system.gravity) + 0.3;
  // Dumps fire at multiples of their interval in absolute steps (reset_timestep is refused with
  // time-dependent fixes): settle for a whole number of dump intervals so that the vibration starts
  // on one and every dump falls on phase 0.
  const long long dump_every = std::max<long long>(1, s.output_every * s.steps_per_period);
  const long long settle_steps =
      (static_cast<long long>(std::ceil(settle_time / dt)) + dump_every - 1) / dump_every * dump_every;
  const long long relax_steps = static_cast<long long>(std::ceil(std::min(s.relax_max_time, 0.2) / dt));
  const long long vib_steps = s.periods * s.steps_per_period;
  std::ostringstream o;
  o.precision(12);
  o << "# LIGGGHTS 3.8 deck written by demsim export-liggghts (granxtal). Same protocol as demsim run;\n"
    << "# differences: see README.demsim. Run: liggghts -in in.demsim   (mpirun -np 2 liggghts -in in.demsim)\n";
  o << "# effective configuration:\n";
  for (const auto& [k, v] : config.values()) o << "#   " << k << " = " << v << "\n";
  o << "atom_style granular\natom_modify map array\nboundary f f f\nnewton off\ncommunicate single vel yes\n"
    << "units si\n";
  if (m.youngs_modulus > 1e9) o << "hard_particles yes   # LIGGGHTS refuses E > 1 GPa in SI units without it\n";
  o << "region domain block " << -R - d << " " << R + d << " " << -R - d << " " << R + d << " " << -2 * s.amplitude - d
    << " " << 1.25 * s.insert_height + 2 * d << " units box\n";
  o << "create_box 1 domain\n";
  o << "neighbor " << s.system.skin << " bin\nneigh_modify delay 0\n";
  o << "fix m1 all property/global youngsModulus peratomtype " << m.youngs_modulus << "\n";
  o << "fix m2 all property/global poissonsRatio peratomtype " << m.poisson_ratio << "\n";
  o << "fix m3 all property/global coefficientRestitution peratomtypepair 1 " << m.restitution << "\n";
  o << "fix m4 all property/global coefficientFriction peratomtypepair 1 " << m.friction << "\n";
  o << "pair_style gran model hertz tangential history\npair_coeff * *\n";
  o << "timestep " << dt << "\n";
  o << "fix gravi all gravity " << s.system.gravity << " vector 0.0 0.0 -1.0\n";
  o << "fix cyl all wall/gran model hertz tangential history primitive type 1 zcylinder " << R << " 0.0 0.0\n";
  o << "fix plate all mesh/surface file meshes/plate.stl type 1\n";
  o << "fix walls all wall/gran model hertz tangential history mesh n_meshes 1 meshes plate\n";
  // Insertion: same column as demsim (packing fraction insert.packing_fraction).
  // fix insert/pack does not reach demsim's insertion density: a 25 % taller column.
  const double ins_h = 1.25 * s.insert_height;
  o << "region ins cylinder z 0.0 0.0 " << R - r << " " << r << " " << ins_h - r << " units box\n";
  // LIGGGHTS wants prime seeds: pick them from a fixed list by the run's seed.
  static const long long kPrimes[] = {15485863, 32452843, 49979687, 67867967, 86028121, 104395301, 122949823, 141650939};
  auto prime = [&](int k) { return kPrimes[(s.seed + static_cast<std::uint64_t>(k)) % 8]; };
  o << "fix pts all particletemplate/sphere " << prime(0) << " atom_type 1 density constant " << m.density << " radius constant " << r
    << "\n";
  o << "fix pdd all particledistribution/discrete " << prime(1) << " 1 pts 1.0\n";
  o << "fix ins all insert/pack seed " << prime(2) << " distributiontemplate pdd maxattempt 10000 insert_every once overlapcheck yes all_in yes particles_in_region "
    << s.count << " region ins ntry_mc 100000\n";
  o << "fix integr all nve/sphere\n";
  o << "compute rke all erotate/sphere\nthermo_style custom step atoms ke c_rke\nthermo 10000\nthermo_modify lost ignore norm no\n";
  if (s.terminal_velocity > 0)
    o << "fix settle_damp all viscous " << mass * s.system.gravity / s.terminal_velocity << "   # F = -m g/v_term v\n";
  o << "# settle (fixed time " << settle_time << " s)\nrun " << settle_steps << "\n";
  if (s.terminal_velocity > 0) o << "unfix settle_damp\n";
  o << "dump dinit all custom 1 dump.initial id type x y z vx vy vz radius\nrun 0\nundump dinit\n";
  if (s.lid) {
    o << "compute ztop all reduce max z\nvariable ztop equal c_ztop+" << r << "\nthermo_style custom step atoms ke c_ztop\nrun 0\n";
    o << "# lid: servo wall pushing down with the lid weight (" << s.lid_mass * s.system.gravity << " N = "
      << s.lid_pressure << " Pa). WARNING: it over-compresses the bed and stalls ordering (README.demsim)\n";
    o << "fix lid all mesh/surface/stress/servo file meshes/lid.stl type 1 move 0. 0. ${ztop} com 0. 0. ${ztop} ctrlPV force "
      << "axis 0. 0. 1. target_val " << -s.lid_mass * s.system.gravity << " vel_max " << 4 * s.amplitude * 2 * kPi * s.frequency
      << " kp 5.\n";
    // One wall/gran fix may hold all meshes: replace the plate-only fix (its contact history is lost).
    o << "unfix walls\nfix walls all wall/gran model hertz tangential history mesh n_meshes 2 meshes plate lid\n";
  }
  o << "# vibrate: z_b = A sin(2 pi t / T) from here on\n";
  o << "fix shake all move/mesh mesh plate wiggle amplitude 0. 0. " << s.amplitude << " period " << T << "\n";
  o << "dump dvib all custom " << dump_every << " dump.vib.* id type x y z vx vy vz radius\n";
  o << "run " << vib_steps << "\n";
  o << "undump dvib\nunfix shake\n";
  o << "# relax (fixed time)\nrun " << relax_steps << "\n";
  o << "dump dfinal all custom 1 dump.final id type x y z vx vy vz radius\nrun 0\n";
  write_text((fs::path(dir) / "in.demsim").string(), o.str());
  write_text((fs::path(dir) / "meshes" / "plate.stl").string(), plate_stl("plate", R + d, true));
  write_text((fs::path(dir) / "meshes" / "lid.stl").string(), plate_stl("lid", R + d, false));
  std::ostringstream rd;
  rd << "demsim export-liggghts deck. Differences from `demsim run` with the same configuration:\n"
     << "- lid: LIGGGHTS has no free rigid plate; a servo wall (fix mesh/surface/stress/servo) holds the lid weight\n"
     << "  as target force (" << s.lid_mass * s.system.gravity << " N) with vel_max " << 4 * s.amplitude * 2 * kPi * s.frequency
     << " m/s; it has no inertia.\n"
     << "  Measured (bench/f6_rise_vs_liggghts.sh, D30, 63 MPa, mu 0, 2026-12-14): this servo presses the top layer\n"
     << "  flat and freezes the bed (F6 0.147 -> 0.154 over 50 periods, while demsim's free 3 Pa lid lets it rise to\n"
     << "  0.31 in 60 periods). To compare the two engines, run both without the lid (demsim --set lid.enabled=false,\n"
     << "  and here delete the fix lid / two-mesh walls lines): then F6(t) agrees within the run-to-run spread.\n"
     << "- settling runs a fixed " << settle_time << " s and relaxation " << std::min(s.relax_max_time, 0.2)
     << " s instead of a kinetic-energy test.\n"
     << "- insertion: the column is 25 % taller (fix insert/pack fails at demsim's density); LIGGGHTS' random numbers: statistically, not individually, the same packing.\n"
     << "  To start both engines from the same state use `demsim run --initial dump.initial` after this deck's settling.\n"
     << "- the bottom plate is a mesh (fix move/mesh wiggle: A sin(2 pi t/T)); dumps every " << s.output_every
     << " periods are at phase 0 because the wiggle starts at a period boundary.\n"
     << "Import: gx-convert dump.vib.* -o sim.h5 (LAMMPS dump reader of gx::io).\n";
  write_text((fs::path(dir) / "README.demsim").string(), rd.str());
}

}  // namespace gx::sim
