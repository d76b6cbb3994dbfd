// Verlet half list with a skin over a cell grid, and the spatial sort that goes with it.
// Pairs (i, j > i) within r_i + r_j + skin; rebuilt when some particle moved more than skin/2
// since the last build (then no contact can be missed). At each build the particles are first
// sorted by cell (z-major) so that neighbours are close in memory; the caller applies the
// permutation to every per-particle array and remaps the contact history (contact_history.hpp).
// Deterministic: the order depends only on the positions.
#pragma once
#include <cstdint>
#include <vector>

#include "gx/sim/particle_data.hpp"

namespace gx::sim {

class NeighbourList {
 public:
  explicit NeighbourList(double skin = 0.0) : skin_(skin) {}
  double skin() const { return skin_; }
  void set_skin(double s) { skin_ = s; }

  // Counting sort by cell: returns new_to_old (stable, so an unchanged order maps to identity).
  std::vector<uint32_t> spatial_order(const ParticleData& p) const;
  // Builds the list for the current order and stores the reference positions.
  void build(const ParticleData& p);
  // True when some particle moved more than skin/2 since the last build.
  bool needs_rebuild(const ParticleData& p) const;

  const std::vector<uint32_t>& start() const { return start_; }  // N + 1
  const std::vector<uint32_t>& neighbours() const { return nbr_; }
  std::size_t pairs() const { return nbr_.size(); }
  std::size_t builds() const { return builds_; }

  // State for checkpoints.
  std::vector<uint32_t>& start_mut() { return start_; }
  std::vector<uint32_t>& neighbours_mut() { return nbr_; }
  std::vector<double>& reference_mut() { return ref_; }
  std::size_t& builds_mut() { return builds_; }

 private:
  struct Grid {
    double lo[3], inv_cell;
    int n[3];
  };
  Grid make_grid(const ParticleData& p) const;
  double skin_;
  std::vector<uint32_t> start_, nbr_;
  std::vector<double> ref_;  // 3N positions at the last build
  std::size_t builds_ = 0;
};

}  // namespace gx::sim
