// demsim speed in particle-steps per second on the vibration phase of a D30 bed with the lid
// (the benchmark case). The bed: GX_DEMSIM_BENCH_INITIAL (any packing read_any reads, e.g.
// the initial frame of a settled `demsim run --preset D30 ...`), else a settled bed made here
// would take minutes, so without it the benchmark is skipped.
// Arguments: threads, E (1: 63 GPa, 0: 63 MPa), mu x 10. dt as in the LIGGGHTS reference runs
// (2e-7 s at 63 GPa, 6.25e-6 s at 63 MPa).
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <ctime>
#include <string>

#include "gx/formats.hpp"
#include "gx/sim/dem_system.hpp"

namespace {

void BM_DemsimVibrateD30(benchmark::State& state) {
  const char* path = std::getenv("GX_DEMSIM_BENCH_INITIAL");
  if (!path) {
    state.SkipWithError("set GX_DEMSIM_BENCH_INITIAL to a settled D30 packing");
    return;
  }
  const int threads = static_cast<int>(state.range(0));
  const bool stiff = state.range(1) == 1;
  const double mu = 0.1 * static_cast<double>(state.range(2));
  gx::Trajectory t = gx::read_any(path);
  const gx::Packing& f = t.frames.front();
  gx::sim::SystemParams sp;
  sp.material.youngs_modulus = stiff ? 63e9 : 63e6;
  sp.material.friction = mu;
  sp.model.tangential = mu > 0 ? gx::sim::TangentialModel::history : gx::sim::TangentialModel::none;
  sp.dt = stiff ? 2e-7 : 6.25e-6;
  sp.threads = threads;
  sp.skin = 0.1 * 2.3e-3;
  if (const char* e = std::getenv("GX_DEMSIM_BENCH_SKIN")) sp.skin = std::atof(e) * 2.3e-3;  // diameters
  if (const char* e = std::getenv("GX_DEMSIM_BENCH_INNER")) sp.inner_list_steps = std::atoi(e);
  gx::sim::Walls w;
  w.cylinder.radius = 0.015;
  w.bottom.amplitude = 0.00023;
  w.bottom.frequency = 50;
  w.lid.mass = 3.0 * gx::sim::kPi * 0.015 * 0.015 / 9.8;
  gx::sim::DemSystem sys(sp, w);
  // A bed settled soft overlaps by up to ~0.3 % d: at 63 GPa the radii shrink by that much (same
  // centres) so that it does not explode; bench/liggghts_bench.sh does the same.
  const double shrink = stiff ? 1.0 / 1.004 : 1.0;
  double top = 0;
  for (std::size_t i = 0; i < f.size(); ++i) {
    sys.particles().add(f.id[i], f.position[i].x(), f.position[i].y(), f.position[i].z(), f.radius[i] * shrink, 2230.0);
    top = std::max(top, f.position[i].z() + f.radius[i] * shrink);
  }
  sys.walls().lid.present = true;
  sys.walls().lid.z = top;
  sys.walls().bottom.active = true;
  sys.initialise();
  const long long steps = std::getenv("GX_DEMSIM_BENCH_STEPS") ? std::atoll(std::getenv("GX_DEMSIM_BENCH_STEPS"))
                                                              : (stiff ? 2000 : 500);
  sys.run(stiff ? 10000 : 500);  // warm-up: the vibration starts (stiff: the shrunk bed closes its gaps)
  // Process CPU time as well as wall time: on a loaded machine the wall rate understates the code,
  // and with 2 threads the CPU rate shows what the second core buys (spin-waiting included).
  const auto cpu_now = [] {
    timespec ts{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
  };
  const double cpu0 = cpu_now();
  for (auto _ : state) sys.run(steps);
  const double cpu_s = cpu_now() - cpu0;
  const double psteps = static_cast<double>(steps) * static_cast<double>(f.size()) * state.iterations();
  state.counters["particle_steps_per_s"] = benchmark::Counter(psteps, benchmark::Counter::kIsRate);
  state.counters["particle_steps_per_cpu_s"] = cpu_s > 0 ? psteps / cpu_s : 0.0;
  state.counters["pairs_per_particle"] = static_cast<double>(sys.list().pairs()) / f.size();
  state.counters["steps_per_list_build"] = static_cast<double>(sys.step_count()) / static_cast<double>(std::max<std::size_t>(1, sys.list().builds()));
  state.counters["contacts_per_particle"] = static_cast<double>(sys.force_stats().contacts) / f.size();
}

}  // namespace

BENCHMARK(BM_DemsimVibrateD30)
    ->ArgNames({"threads", "stiff", "mu10"})
    ->ArgsProduct({{1, 2}, {0, 1}, {0, 5}})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0);

BENCHMARK_MAIN();
