// Slab decomposition along z for volumes larger than memory, and merging of per-slab results.
//
// Slab k of n owns the core pages [k nz / n, (k+1) nz / n) and is read with `overlap` extra pages on
// each side (overlap >= one bead diameter, so that every bead whose centre lies in the core is
// wholly inside the slab that owns it). A bead is kept by the slab whose core holds its centre
// (z), so the merge has no duplicates by construction; a distance check (< half the radii sum)
// removes any pair that still coincides. The container is refitted from the slabs: the wall axis is
// the least-squares line through the slabs' axis points (weighted by their rays), its radius the
// median; the plate comes from the slab that saw it.
#pragma once
#include <map>
#include <string>
#include <vector>

#include "gx/seg/seg_pipeline.hpp"

namespace gx::seg {

struct SlabRange {
  int core_begin = 0, core_end = 0, read_begin = 0, read_end = 0;
};
SlabRange slab_range(int nz, int k, int n, int overlap);

ContainerFit merge_containers(const std::vector<ContainerFit>& fits, const std::vector<SlabRange>& ranges);
// Concatenates, drops duplicates.
std::vector<Bead> merge_beads(const std::vector<std::vector<Bead>>& slabs);

// Container fit <-> "seg.container.*" parameters (stored in exp.h5 /parameters).
void container_to_params(const ContainerFit& c, std::map<std::string, std::string>& params);
ContainerFit container_from_params(const std::map<std::string, std::string>& params, const std::string& file);

}  // namespace gx::seg
