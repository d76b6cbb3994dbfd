// attach: one run's sim.h5 from its demsim trajectory and the per-frame analyze outputs
// (workflow/Snakefile, rule attach). Frame k of sim.h5 is frame k of frames[k] (analyze --frame k
// of the same demsim.h5): positions, velocities and demsim's observables (periods, stage, gamma =
// packing_fraction, kinetic energy) with every metric analyze attaches (q_l, W-hat_l, S6, f6,
// classes, regions, F6 per region, GT per particle and per group, Voronoi phi per particle).
// The run's parameters (its protocol) are demsim.h5's.
#pragma once
#include <string>
#include <vector>

namespace gx::study {

// Throws InputError naming the file when a frame file does not match demsim.h5 (frame count,
// particle count, ids, step), gx::Error when the output cannot be written (temp file + rename).
void attach_frames(const std::string& demsim_h5, const std::vector<std::string>& frame_files, const std::string& out);

}  // namespace gx::study
