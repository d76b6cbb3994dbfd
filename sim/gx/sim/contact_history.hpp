// Tangential contact history xi (m, 3 per pair), stored parallel to the half neighbour list (entry
// k of row i is the pair (i, j > i), xi relative to i: xi_ji = -xi_ij), plus 3 per particle and
// wall. Carried across list rebuilds and spatial sorts; only pairs in contact (xi != 0) survive,
// exactly as LIGGGHTS keeps history only while the contact exists.
#pragma once
#include <cstdint>
#include <vector>

#include "gx/sim/walls.hpp"

namespace gx::sim {

struct ContactHistory {
  std::vector<double> pair_xi;  // 3 x pairs
  std::vector<double> wall_xi;  // kWallCount x 3 x N, [w][i][c] = wall_xi[(w * N + i) * 3 + c]

  void resize_particles(std::size_t n) { wall_xi.assign(static_cast<std::size_t>(kWallCount) * 3 * n, 0.0); }

  // Permutes the wall history with the particles (new index k <- old index new_to_old[k]).
  void permute_walls(const std::vector<uint32_t>& new_to_old) {
    const std::size_t n = new_to_old.size();
    std::vector<double> out(wall_xi.size());
    for (int w = 0; w < kWallCount; ++w)
      for (std::size_t k = 0; k < n; ++k)
        for (int c = 0; c < 3; ++c) out[(w * n + k) * 3 + c] = wall_xi[(w * n + new_to_old[k]) * 3 + c];
    wall_xi.swap(out);
  }

  // Pair history of the old list (rows in old indices) onto the new list (new indices).
  void remap_pairs(const std::vector<uint32_t>& old_start, const std::vector<uint32_t>& old_nbr,
                   const std::vector<uint32_t>& new_start, const std::vector<uint32_t>& new_nbr,
                   const std::vector<uint32_t>& new_to_old) {
    std::vector<double> out(3 * new_nbr.size(), 0.0);
    if (!pair_xi.empty() && old_start.size() == new_start.size()) {
      const std::size_t n = new_start.size() - 1;
      for (std::size_t i = 0; i < n; ++i) {
        const uint32_t oi = new_to_old[i];
        for (uint32_t k = new_start[i]; k < new_start[i + 1]; ++k) {
          const uint32_t oj = new_to_old[new_nbr[k]];
          const uint32_t row = oi < oj ? oi : oj, col = oi < oj ? oj : oi;
          const double sign = oi < oj ? 1.0 : -1.0;
          for (uint32_t m = old_start[row]; m < old_start[row + 1]; ++m) {
            if (old_nbr[m] != col) continue;
            for (int c = 0; c < 3; ++c) out[3 * k + c] = sign * pair_xi[3 * m + c];
            break;
          }
        }
      }
    }
    pair_xi.swap(out);
  }
};

}  // namespace gx::sim
