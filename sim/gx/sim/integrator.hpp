// Velocity Verlet for translation and rotation of the spheres and for the lid (as LIGGGHTS
// fix nve/sphere): v += dt/2 F/m, x += dt v, w += dt/2 T/I | new forces | v += dt/2 F/m, w += dt/2 T/I.
// Exact for constant forces (free fall), second order and time-reversible otherwise.
#pragma once
#include <vector>

#include "gx/sim/particle_data.hpp"
#include "gx/sim/walls.hpp"

namespace gx::sim {

// Returns the largest squared displacement from `reference` (3N positions of the last list build;
// empty: 0), fused here so that the Verlet-list check costs no extra pass.
double initial_integrate(ParticleData& p, FreeLid& lid, double dt, int threads, const std::vector<double>& reference);
void final_integrate(ParticleData& p, FreeLid& lid, double dt, int threads);

}  // namespace gx::sim
