// Test configurations: perfect and noisy lattices (nearest-neighbour distance 1), the 13-particle
// icosahedron, random rotations. Deterministic (seeded std::mt19937_64).
#pragma once
#include <Eigen/Geometry>

#include <cmath>
#include <random>

#include "gx/packing.hpp"

namespace gx::test {

struct Config {
  Vec3List pos;
  Container box;  // periodic box for the lattices
};

// FCC, n^3 cubic cells of 4 atoms, periodic, a = sqrt(2).
inline Config fcc(int n) {
  Config c;
  const double a = std::sqrt(2.0);
  const double b[4][3] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k)
        for (auto& o : b) c.pos.emplace_back(a * (i + o[0]), a * (j + o[1]), a * (k + o[2]));
  c.box = Container::make_box(Vec3::Zero(), Vec3::Constant(a * n), {true, true, true});
  return c;
}

// Ideal HCP (c/a = sqrt(8/3)), orthorhombic cell of 4 atoms (1 x sqrt3 x c), nx x ny x nz cells.
inline Config hcp(int nx, int ny, int nz) {
  Config c;
  const double s3 = std::sqrt(3.0), cz = std::sqrt(8.0 / 3.0);
  const double b[4][3] = {{0, 0, 0}, {0.5, s3 / 2, 0}, {0.5, s3 / 6, cz / 2}, {0, s3 / 6 + s3 / 2, cz / 2}};
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j)
      for (int k = 0; k < nz; ++k)
        for (auto& o : b) c.pos.emplace_back(i + o[0], j * s3 + o[1], k * cz + o[2]);
  c.box = Container::make_box(Vec3::Zero(), Vec3(nx, ny * s3, nz * cz), {true, true, true});
  return c;
}

// BCC, n^3 cubic cells, periodic, nearest-neighbour distance 1 (a = 2/sqrt3).
inline Config bcc(int n) {
  Config c;
  const double a = 2.0 / std::sqrt(3.0);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        c.pos.emplace_back(a * i, a * j, a * k);
        c.pos.emplace_back(a * (i + 0.5), a * (j + 0.5), a * (k + 0.5));
      }
  c.box = Container::make_box(Vec3::Zero(), Vec3::Constant(a * n), {true, true, true});
  return c;
}

// Centre (index 0) + 12 vertices of a regular icosahedron at distance 1; open.
inline Config icosahedron() {
  Config c;
  c.pos.emplace_back(0, 0, 0);
  const double g = (1 + std::sqrt(5.0)) / 2, s = 1 / std::sqrt(1 + g * g);
  for (int sa : {-1, 1})
    for (int sb : {-1, 1}) {
      c.pos.emplace_back(0, sa * s, sb * g * s);
      c.pos.emplace_back(sa * s, sb * g * s, 0);
      c.pos.emplace_back(sb * g * s, 0, sa * s);
    }
  return c;
}

inline void add_noise(Vec3List& pos, double sigma, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> nd(0.0, sigma);
  for (auto& p : pos) p += Vec3(nd(rng), nd(rng), nd(rng));
}

inline Eigen::Matrix3d random_rotation(uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> nd(0.0, 1.0);
  Eigen::Quaterniond q(nd(rng), nd(rng), nd(rng), nd(rng));
  q.normalize();
  return q.toRotationMatrix();
}

}  // namespace gx::test
