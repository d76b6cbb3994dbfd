// gx::io text formats: validation (coincidence search), extended XYZ / LAMMPS dump / CSV reading
// and writing, SHA-256 throughput. N particles on a jittered simple-cubic lattice (d = 1).
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <string>

#include "gx/formats.hpp"
#include "gx/sha256.hpp"

namespace {

gx::Packing jittered(std::size_t n) {
  const int side = static_cast<int>(std::ceil(std::cbrt(static_cast<double>(n))));
  std::mt19937_64 rng(7);
  std::normal_distribution<double> g(0.0, 0.01);
  gx::Packing p;
  for (int i = 0; i < side && p.size() < n; ++i)
    for (int j = 0; j < side && p.size() < n; ++j)
      for (int k = 0; k < side && p.size() < n; ++k) {
        p.position.push_back(gx::Vec3(i + g(rng), j + g(rng), k + g(rng)));
        p.velocity.push_back(gx::Vec3(g(rng), g(rng), g(rng)));
        p.radius.push_back(0.5);
        p.id.push_back(static_cast<int64_t>(p.size()));
      }
  p.container = gx::Container::make_box(gx::Vec3::Constant(-0.5), gx::Vec3::Constant(side - 0.5), {true, true, true});
  return p;
}

std::string scratch(const std::string& name) {
  auto dir = std::filesystem::temp_directory_path() / ("gx_bench_io_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

void BM_ValidatePacking(benchmark::State& state) {
  gx::Packing p = jittered(static_cast<std::size_t>(state.range(0)));
  for (auto _ : state) gx::validate_packing(p, "bench");
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_ValidatePacking)->Arg(10000)->Arg(100000)->Arg(1000000)->Unit(benchmark::kMillisecond);

void BM_DumpWriteRead(benchmark::State& state) {
  gx::Trajectory t;
  t.frames.push_back(jittered(static_cast<std::size_t>(state.range(0))));
  const std::string path = scratch("bench.dump");
  for (auto _ : state) {
    gx::write_lammps_dump(path, t);
    benchmark::DoNotOptimize(gx::read_lammps_dump(path));
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
  std::filesystem::remove(path);
}
BENCHMARK(BM_DumpWriteRead)->Arg(100000)->Unit(benchmark::kMillisecond);

void BM_CsvWriteRead(benchmark::State& state) {
  gx::Packing p = jittered(static_cast<std::size_t>(state.range(0)));
  const std::string path = scratch("bench.csv");
  for (auto _ : state) {
    gx::write_centres_csv(path, p);
    benchmark::DoNotOptimize(gx::read_centres_csv(path));
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
  std::filesystem::remove(path);
}
BENCHMARK(BM_CsvWriteRead)->Arg(100000)->Unit(benchmark::kMillisecond);

void BM_Sha256(benchmark::State& state) {
  std::string data(static_cast<std::size_t>(state.range(0)), 'x');
  for (auto _ : state) benchmark::DoNotOptimize(gx::sha256_hex(data));
  state.SetBytesProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_Sha256)->Arg(1 << 24);

}  // namespace

BENCHMARK_MAIN();
