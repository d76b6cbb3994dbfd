// LIGGGHTS 3.8 input deck for the same protocol, for large runs on clusters: same material
// (fix property/global), same contact law (pair_style gran model hertz tangential history, and
// the same law on the walls), gravity, random insertion (fix insert/pack), settling with fix
// viscous, a mesh bottom plate moved by fix move/mesh wiggle, the lid as a servo mesh wall, dumps
// at phase 0 every output.every_periods. What differs from demsim is listed in README.demsim:
//  - the lid is a force-controlled servo wall (fix mesh/surface/stress/servo, target force = lid
//    weight), not a free rigid body with inertia; measured: it presses the top layer flat and stalls
//    the F6 rise, so engine comparisons run without the lid (bench/f6_rise_vs_liggghts.sh);
//  - settling runs a fixed time (no kinetic-energy test in a LIGGGHTS input), relax too;
//  - insertion uses LIGGGHTS' own random generator (different initial packing for the same seed).
#pragma once
#include <string>

#include "gx/sim/config.hpp"
#include "gx/sim/protocol.hpp"

namespace gx::sim {

// Writes DIR/in.demsim, DIR/meshes/plate.stl, DIR/meshes/lid.stl, DIR/README.demsim.
void write_liggghts_deck(const std::string& dir, const Config& config, const RunSettings& settings);

}  // namespace gx::sim
