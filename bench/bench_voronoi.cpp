// Voronoi cell volumes (gx::ana::VoronoiCells) on random dense packings generated here.
//
// Google Benchmark cases: BM_VoronoiBox/N (non-periodic box), BM_VoronoiPeriodic/N,
// BM_VoronoiCylinder/N (closed cylinder, tangent-polygon wall), N = 1e4 and 1e5; threads = the
// OpenMP default (set OMP_NUM_THREADS).
// Extra modes for bench/voronoi_vs_voropp.sh (checked before Google Benchmark parses argv):
//   bench_voronoi --write-points N SEED FILE
//       writes a random dense packing (d = 1, phi ~ 0.6) as voro++ input lines "id x y z" and
//       prints the box "0 L 0 L 0 L" on stdout
//   bench_voronoi --volumes IN OUT XMIN XMAX YMIN YMAX ZMIN ZMAX
//       reads "id x y z" lines, computes the cells in that non-periodic box, writes "id volume"
//       lines, and prints "compute_s=<seconds> total_s=<seconds> maxrss_kb=<kB> failed=<cells>
//       fallbacks=<cells redone by the face-list clipper>" on stderr
#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <random>
#include <string>
#include <system_error>
#include <vector>

#include "gx/ana/voronoi.hpp"
#include "gx/cli_main.hpp"

namespace {

using gx::Vec3;
using gx::Vec3List;

// Random dense packing of N unit-diameter spheres in a cube at phi ~ 0.6: random centres, then
// 60 sweeps of pairwise overlap removal (a soft-sphere relaxation) on a cell list.
Vec3List dense_packing(std::size_t n, unsigned seed, double& box) {
  const double phi = 0.6;
  box = std::cbrt(n * (3.14159265358979 / 6.0) / phi);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.5, box - 0.5);
  Vec3List p(n);
  for (auto& x : p) x = Vec3(u(rng), u(rng), u(rng));
  const int nc = std::max(1, static_cast<int>(box));
  const double h = box / nc;
  std::vector<int> head, next(n);
  Vec3List disp(n);
  for (int sweep = 0; sweep < 60; ++sweep) {
    head.assign(static_cast<std::size_t>(nc) * nc * nc, -1);
    auto cell = [&](const Vec3& x, int a) { return std::min(nc - 1, std::max(0, static_cast<int>(x[a] / h))); };
    for (std::size_t i = 0; i < n; ++i) {
      const int c = cell(p[i], 0) + nc * (cell(p[i], 1) + nc * cell(p[i], 2));
      next[i] = head[c];
      head[c] = static_cast<int>(i);
    }
    for (auto& d : disp) d.setZero();
    for (std::size_t i = 0; i < n; ++i) {
      const int cx = cell(p[i], 0), cy = cell(p[i], 1), cz = cell(p[i], 2);
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int x = cx + dx, y = cy + dy, z = cz + dz;
            if (x < 0 || y < 0 || z < 0 || x >= nc || y >= nc || z >= nc) continue;
            for (int j = head[x + nc * (y + nc * z)]; j >= 0; j = next[j]) {
              if (j == static_cast<int>(i)) continue;
              const Vec3 r = p[i] - p[j];
              const double dist = r.norm();
              if (dist < 1.0 && dist > 0) disp[i] += 0.5 * (1.0 - dist) * r / dist;
            }
          }
    }
    for (std::size_t i = 0; i < n; ++i)
      for (int a = 0; a < 3; ++a) p[i][a] = std::min(box - 0.5, std::max(0.5, p[i][a] + disp[i][a]));
  }
  return p;
}

void run(benchmark::State& state, int kind) {
  const std::size_t n = static_cast<std::size_t>(state.range(0));
  double box = 0;
  Vec3List p = dense_packing(n, 42, box);
  std::vector<double> r(n, 0.5);
  gx::Container c;
  if (kind == 0) c = gx::Container::make_box(Vec3::Zero(), Vec3::Constant(box), {false, false, false});
  if (kind == 1) c = gx::Container::make_box(Vec3::Zero(), Vec3::Constant(box), {true, true, true});
  if (kind == 2) {
    // The cylinder inscribed in the cube, closed by a lid: keep the centres inside it.
    const double R = 0.5 * box;
    Vec3List q;
    for (auto x : p) {
      x.x() -= R;
      x.y() -= R;
      if (std::hypot(x.x(), x.y()) < R - 0.5) q.push_back(x);
    }
    p.swap(q);
    r.assign(p.size(), 0.5);
    c = gx::Container::make_cylinder(R);
    c.cylinder.lid_z = box;
  }
  gx::ana::VoronoiCells v;
  for (auto _ : state) {
    v.compute(p, r, c);
    benchmark::DoNotOptimize(v.volume().data());
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * static_cast<int64_t>(p.size()));
  state.counters["failed"] = static_cast<double>(v.count(gx::ana::CellStatus::failed));
}

void BM_VoronoiBox(benchmark::State& s) { run(s, 0); }
void BM_VoronoiPeriodic(benchmark::State& s) { run(s, 1); }
void BM_VoronoiCylinder(benchmark::State& s) { run(s, 2); }
BENCHMARK(BM_VoronoiBox)->Arg(10000)->Arg(100000)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_VoronoiPeriodic)->Arg(10000)->Arg(100000)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_VoronoiCylinder)->Arg(10000)->Arg(100000)->Unit(benchmark::kMillisecond)->UseRealTime();

int write_points(int argc, char** argv) {
  if (argc < 5) {
    std::cerr << "usage: bench_voronoi --write-points N SEED FILE\n";
    return 2;
  }
  double box = 0;
  const Vec3List p = dense_packing(std::strtoul(argv[2], nullptr, 10), std::strtoul(argv[3], nullptr, 10), box);
  FILE* f = std::fopen(argv[4], "w");
  if (!f) return 1;
  for (std::size_t i = 0; i < p.size(); ++i) std::fprintf(f, "%zu %.17g %.17g %.17g\n", i, p[i].x(), p[i].y(), p[i].z());
  std::fclose(f);
  std::printf("0 %.17g 0 %.17g 0 %.17g\n", box, box, box);
  return 0;
}

int volumes(int argc, char** argv) {
  if (argc < 10) {
    std::cerr << "usage: bench_voronoi --volumes IN OUT XMIN XMAX YMIN YMAX ZMIN ZMAX\n";
    return 2;
  }
  // As the tools do: freed arrays stay on the heap, so the computation reuses the pages of the
  // input text instead of faulting in fresh ones.
  gx::reuse_freed_memory();
  const auto t0 = std::chrono::steady_clock::now();
  // Whole file at once, std::from_chars: text parsing must not dominate the comparison.
  FILE* f = std::fopen(argv[2], "rb");
  if (!f) {
    std::cerr << argv[2] << ": cannot open\n";
    return 3;
  }
  Vec3List p;
  std::vector<long> ids;
  {
    std::string text;  // freed before the computation (peak memory is reported)
    char buf[1 << 16];
    std::size_t got;
    while ((got = std::fread(buf, 1, sizeof buf, f)) > 0) text.append(buf, got);
    std::fclose(f);
    const char* c = text.data();
    const char* end = c + text.size();
    auto skip = [&] {
      while (c < end && (*c == ' ' || *c == '\t' || *c == '\n' || *c == '\r')) ++c;
    };
    while (true) {
      long id = 0;
      double x[3];
      skip();
      if (c >= end) break;
      auto r = std::from_chars(c, end, id);
      if (r.ec != std::errc()) break;
      c = r.ptr;
      bool ok = true;
      for (double& xv : x) {
        skip();
        auto rd = std::from_chars(c, end, xv);
        if (rd.ec != std::errc()) {
          ok = false;
          break;
        }
        c = rd.ptr;
      }
      if (!ok) break;
      ids.push_back(id);
      p.emplace_back(x[0], x[1], x[2]);
    }
  }
  Vec3 lo, hi;
  for (int a = 0; a < 3; ++a) {
    lo[a] = std::atof(argv[4 + 2 * a]);
    hi[a] = std::atof(argv[5 + 2 * a]);
  }
  // voro++ computes point cells; the radius only enters phi, not the volume.
  std::vector<double> r(p.size(), 0.5);
  const auto t1 = std::chrono::steady_clock::now();
  gx::ana::VoronoiCells v;
  v.compute(p, r, gx::Container::make_box(lo, hi, {false, false, false}));
  const auto t2 = std::chrono::steady_clock::now();
  FILE* o = std::fopen(argv[3], "wb");
  if (!o) return 1;
  {
    std::string out;
    out.reserve(p.size() * 32);
    char buf[64];
    for (std::size_t i = 0; i < p.size(); ++i) {
      auto r = std::to_chars(buf, buf + sizeof buf, ids[i]);
      *r.ptr++ = ' ';
      r = std::to_chars(r.ptr, buf + sizeof buf, v.volume()[i]);  // shortest round-trip form
      *r.ptr++ = '\n';
      out.append(buf, r.ptr);
    }
    std::fwrite(out.data(), 1, out.size(), o);
  }
  std::fclose(o);
  const auto t3 = std::chrono::steady_clock::now();
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  std::fprintf(stderr, "compute_s=%.6f total_s=%.6f maxrss_kb=%ld failed=%zu fallbacks=%zu\n",
               std::chrono::duration<double>(t2 - t1).count(), std::chrono::duration<double>(t3 - t0).count(),
               ru.ru_maxrss, v.count(gx::ana::CellStatus::failed), v.robust_fallbacks());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 2 && std::strcmp(argv[1], "--write-points") == 0) return write_points(argc, argv);
  if (argc >= 2 && std::strcmp(argv[1], "--volumes") == 0) return volumes(argc, argv);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
