// Order-metric back-end throughput: k nearest neighbours (input and spatial layout) and the full OrderAnalysis (neighbours,
// Steinhardt l = 4, 6, S6/f6, regions, classes, GT) on jittered FCC packings (sigma 0.05 d,
// d = 1, particle order shuffled so that memory order carries no spatial locality, as in real
// input), 1e4 / 1e5 / 1e6 particles in a cylinder-free open box. Reports particles/s.
// Threads: OMP_NUM_THREADS (e.g. OMP_NUM_THREADS=2 ./bench_order_metrics).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>

#include "gx/ana/neighbours.hpp"
#include "gx/ana/order_analysis.hpp"
#include "gx/ana/order_index.hpp"
#include "gx/ana/steinhardt.hpp"

namespace {

gx::Packing jittered_fcc(std::size_t target) {
  const int n = std::max(2, static_cast<int>(std::lround(std::cbrt(target / 4.0))));
  const double a = std::sqrt(2.0);
  const double b[4][3] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
  std::mt19937_64 rng(12345);
  std::normal_distribution<double> nd(0.0, 0.05);
  gx::Packing p;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k)
        for (auto& o : b)
          p.position.emplace_back(a * (i + o[0]) + nd(rng), a * (j + o[1]) + nd(rng), a * (k + o[2]) + 0.5 + nd(rng));
  std::shuffle(p.position.begin(), p.position.end(), rng);
  const std::size_t N = p.position.size();
  p.radius.assign(N, 0.5);
  p.id.resize(N);
  for (std::size_t i = 0; i < N; ++i) p.id[i] = static_cast<int64_t>(i);
  p.velocity.resize(N);
  for (auto& v : p.velocity) v = gx::Vec3(nd(rng), nd(rng), nd(rng));
  const double L = a * n;
  p.container = gx::Container::make_box(gx::Vec3(-1, -1, -1), gx::Vec3(L + 1, L + 1, L + 2), {false, false, false});
  return p;
}

const gx::Packing& cached(std::size_t n) {
  static std::map<std::size_t, gx::Packing> cache;
  auto it = cache.find(n);
  if (it == cache.end()) it = cache.emplace(n, jittered_fcc(n)).first;
  return it->second;
}

void BM_Neighbours12(benchmark::State& state) {
  const auto& p = cached(static_cast<std::size_t>(state.range(0)));
  gx::ana::NeighbourList nl(12);
  for (auto _ : state) {
    nl.compute(p.position, p.container);
    benchmark::DoNotOptimize(nl.ids().data());
  }
  state.counters["particles/s"] = benchmark::Counter(static_cast<double>(p.size()), benchmark::Counter::kIsIterationInvariantRate);
}

void BM_Neighbours12Spatial(benchmark::State& state) {
  // The layout OrderAnalysis uses: rows in the search's spatial order, ids only.
  const auto& p = cached(static_cast<std::size_t>(state.range(0)));
  gx::ana::NeighbourList nl(12);
  for (auto _ : state) {
    nl.compute_spatial(p.position, p.container, false);
    benchmark::DoNotOptimize(nl.ids().data());
  }
  state.counters["particles/s"] = benchmark::Counter(static_cast<double>(p.size()), benchmark::Counter::kIsIterationInvariantRate);
}

void BM_SteinhardtOrderIndex(benchmark::State& state) {
  // Neighbours + Steinhardt(4, 6) + S6/f6: the set LAMMPS `compute orientorder/atom` plus a
  // CosSimi pass would give.
  const auto& p = cached(static_cast<std::size_t>(state.range(0)));
  for (auto _ : state) {
    gx::ana::NeighbourList nl(12);
    nl.compute(p.position, p.container);
    gx::ana::Steinhardt st({4, 6}, {6});
    st.compute(nl, p.position, p.container);
    gx::ana::OrderIndex oi;
    oi.compute(nl, st);
    benchmark::DoNotOptimize(oi.s6().data());
  }
  state.counters["particles/s"] = benchmark::Counter(static_cast<double>(p.size()), benchmark::Counter::kIsIterationInvariantRate);
}

void BM_OrderAnalysisFull(benchmark::State& state) {
  const auto& p = cached(static_cast<std::size_t>(state.range(0)));
  gx::ana::OrderAnalysis oa;
  for (auto _ : state) {
    oa.compute(p);
    benchmark::DoNotOptimize(oa.result().F6);
  }
  state.counters["particles/s"] = benchmark::Counter(static_cast<double>(p.size()), benchmark::Counter::kIsIterationInvariantRate);
}

BENCHMARK(BM_Neighbours12)->Arg(10000)->Arg(100000)->Arg(1000000)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Neighbours12Spatial)->Arg(10000)->Arg(100000)->Arg(1000000)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_SteinhardtOrderIndex)->Arg(10000)->Arg(100000)->Arg(1000000)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_OrderAnalysisFull)->Arg(10000)->Arg(100000)->Arg(1000000)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
