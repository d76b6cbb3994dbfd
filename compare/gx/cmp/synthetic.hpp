// Synthetic trajectories with a known order history, for the known-answer tests and the benchmark
// (no physics): N particles on an FCC lattice (nearest-neighbour distance d) inside a cylinder
// (axis z, bottom plate z = 0), frame k jittered by isotropic Gaussian noise of standard deviation
// sigma_k per Cartesian component, sigma falling linearly from sigma_first to sigma_last, so that
// F6 rises over the frames. Frame k's noise is drawn from std::mt19937_64(seed + k): a frame can
// be regenerated on its own (make_synthetic_frame).
#pragma once
#include <cstdint>

#include "gx/packing.hpp"

namespace gx::cmp {

struct SyntheticOptions {
  std::size_t particles = 2000;
  std::size_t frames = 20;
  double diameter = 1.0;          // d (metres; length_unit "1": dimensionless)
  double sigma_first = 0.12;      // units of d
  double sigma_last = 0.01;
  double dt = 0.1;                // s between frames
  double frequency = 50.0;        // Hz, stored as parameter "vibration.frequency"
  uint64_t seed = 1;
};

double synthetic_sigma(const SyntheticOptions& options, std::size_t frame);
// Frame `frame` jittered with `sigma` (units of d) and the noise seed `seed`.
Packing make_synthetic_frame(const SyntheticOptions& options, std::size_t frame, double sigma, uint64_t seed);
Trajectory make_synthetic_trajectory(const SyntheticOptions& options);

}  // namespace gx::cmp
