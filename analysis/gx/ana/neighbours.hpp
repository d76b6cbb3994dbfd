// k nearest neighbours of every particle (the N12 of the seed paper, eqs 3, 6-9, 12).
//
// Definition (docs/metrics.md "Neighbours"): N_k(i) = the k particles j != i with the
// smallest |r_j - r_i|; self excluded by index; ties broken by (squared distance, then index); no
// distance cutoff (a particle at a free surface still gets k neighbours). Periodic axes of a box
// container (Container::Kind::box with box.periodic[a]) use minimum-image bonds on those axes only;
// every other axis (and every cylinder) is open: walls are not particles, no images are made.
// Not symmetric: j in N_k(i) does not imply i in N_k(j).
//
// Algorithm: uniform cell grid over the data (periodic axes: over the box, about 3 particles per
// cell), particles sorted by the Morton (Z-order) key of their cell (spatial locality: cells are
// contiguous, and nearby cells are mostly nearby in memory). Per cell, the particles of its 3x3x3
// block are gathered once into a contiguous buffer; for each particle of the cell all squared
// distances to the buffer are computed in one vectorisable loop, the candidates strictly inside
// a radius known to be complete are kept and the k best selected, exact when the k-th distance is
// strictly below the distance to the unsearched region. Otherwise (free surfaces, sparse regions,
// tiny periodic grids) an expanding search over Chebyshev shells of cells, with the same
// certainty test. Either way the result is identical to the brute-force oracle (same distance
// expression, same (d2, index) order). Memory linear in N. OpenMP over cells.
// Units: those of the positions.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

#include "gx/packing.hpp"

namespace gx::ana {

// Minimum-image convention of a container: periodic axes and their edge lengths.
struct Periodicity {
  std::array<bool, 3> periodic{false, false, false};
  Vec3 lo = Vec3::Zero();
  Vec3 edges = Vec3::Zero();
  static Periodicity of(const Container& c);  // periodic only for Kind::box with periodic axes
  bool any() const { return periodic[0] || periodic[1] || periodic[2]; }
  // Bond r_j - r_i with minimum image on the periodic axes.
  Vec3 bond(const Vec3& ri, const Vec3& rj) const {
    Vec3 d = rj - ri;
    for (int a = 0; a < 3; ++a)
      if (periodic[a]) d[a] -= edges[a] * std::nearbyint(d[a] * (1.0 / edges[a]));  // same rounding as NeighbourList
    return d;
  }
};

class NeighbourList {
 public:
  explicit NeighbourList(int k = 12);
  // Throws gx::InputError if fewer than k+1 particles, a non-finite position, or a periodic axis
  // with a non-positive edge. Coincident particles are allowed here (distance 0): callers that
  // need bond directions check min_distance2().
  void compute(const Vec3List& positions, const Container& container);
  // The same lists, laid out in the search's spatial order instead of the input order: row a is
  // particle order()[a], and neighbour ids are row numbers (order()[id] is the input index).
  // The neighbour sequence of every particle (its tie order by input index included) is the one
  // compute() gives. For passes over all particles: neighbours are close in memory, and no
  // N-sized scatter into input order is paid.
  // with_distances = false: ids only (dist2() empty, distances2() must not be used;
  // first_coincident() and coincident_rows() still work), for callers that need only the ids
  // (saves N x k doubles of memory traffic).
  void compute_spatial(const Vec3List& positions, const Container& container, bool with_distances = true);
  // True after compute_spatial (rows and ids in spatial order), false after compute.
  bool spatial() const { return spatial_; }
  // Spatial order of the last compute / compute_spatial: order()[a] = input index of row a.
  const std::vector<int32_t>& order() const { return order_; }

  int k() const { return k_; }
  std::size_t size() const { return n_; }
  // Neighbour ids of particle i, sorted by (squared distance, index): k entries.
  const int32_t* neighbours(std::size_t i) const { return ids_.data() + i * k_; }
  // Squared distances matching neighbours(i).
  const double* distances2(std::size_t i) const { return dist2_.data() + i * k_; }
  const std::vector<int32_t>& ids() const { return ids_; }      // N x k, row-major
  const std::vector<double>& dist2() const { return dist2_; }   // N x k, row-major
  const Periodicity& periodicity() const { return per_; }
  // First row i (lowest row number; the input index unless spatial()) whose nearest neighbour
  // is at distance 0, or -1.
  int64_t first_coincident() const;
  // All rows (ascending, numbered as the rows of this list) whose nearest neighbour is at
  // distance 0; after compute / compute_spatial only (not for permuted() lists).
  const std::vector<int32_t>& coincident_rows() const;
  // The same list for particles renumbered by order (new index a = old index order[a]): rows
  // reordered and ids renamed, neighbour sequence (and so the tie order) unchanged.
  // with_distances = false: ids only (dist2() empty, distances2() must not be used,
  // first_coincident() throws gx::UsageError), for passes that need only the neighbour ids
  // (saves N x k doubles of memory traffic).
  NeighbourList permuted(const std::vector<int32_t>& order, bool with_distances = true) const;

 private:
  void run(const Vec3List& positions, const Container& container, bool spatial, bool with_distances);
  int k_;
  bool spatial_ = false;
  std::size_t n_ = 0;
  std::vector<int32_t> order_;
  std::vector<int32_t> zero_rows_;
  bool zero_rows_valid_ = false;
  Periodicity per_;
  std::vector<int32_t> ids_;
  std::vector<double> dist2_;
};

// A spatially local order of the particles (Morton / Z-order of cells about one particle
// spacing wide): order[a] = original index. Used to lay per-particle data out so that
// neighbours are close in memory (random input order otherwise makes every neighbour access a
// cache miss). Periodic axes are not special: locality only.
std::vector<int32_t> spatial_order(const Vec3List& positions);

// Brute-force oracle, O(N^2): same definition, used by the tests. Fills ids (N x k) and dist2.
void knn_brute_force(const Vec3List& positions, const Container& container, int k,
                     std::vector<int32_t>& ids, std::vector<double>& dist2);

}  // namespace gx::ana
