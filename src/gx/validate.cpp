// Invariant checks of packings and trajectories (formats.hpp: validate_packing, validate_trajectory).
// Every reader calls them, so that no analysis ever sees NaN positions, non-positive radii,
// duplicate ids or duplicated particles.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "gx/errors.hpp"
#include "gx/formats.hpp"
#include "gx/text_scan.hpp"

namespace gx {
namespace {

std::string id_of(const Packing& p, std::size_t i) {
  if (p.id.size() == p.size()) return "id " + std::to_string(p.id[i]);
  return "row " + std::to_string(i);
}

std::string vec_text(const Vec3& v) {
  return "(" + text::format_double(v.x()) + " " + text::format_double(v.y()) + " " +
         text::format_double(v.z()) + ")";
}

[[noreturn]] void fail(const std::string& source, const std::string& where, const std::string& problem) {
  throw InputError(source, where + problem);
}

// Centres closer than this fraction of the smallest radius are the same particle listed twice
// (a physical overlap is never that deep); the brief asks for distance 0, this also catches
// duplicates printed with different precision.
constexpr double kCoincidentFraction = 1e-9;

// Hash-grid (sorted cell keys) search for coincident centres: O(N log N). Cells are wider than
// eps, so a partner within eps lies in the same cell or, when the particle is within eps of a
// cell face, in the neighbouring cell across that face. Periodic axes wrap.
void check_coincident(const Packing& p, const std::string& source, const std::string& where) {
  const std::size_t n = p.size();
  if (n < 2) return;
  double rmin = *std::min_element(p.radius.begin(), p.radius.end());
  const double eps = kCoincidentFraction * rmin;
  // Cells of a quarter radius: a few centres at most share one even in overlapping input, and a
  // centre is almost never within eps of a face, so the neighbour-cell look-ups are rare.
  const double cell_target = 0.25 * rmin;
  const bool is_box = p.container.kind == Container::Kind::box;

  struct Axis {
    double origin = 0, cell = 1, length = 0;
    int64_t ncell = 1;
    bool periodic = false;
  };
  std::array<Axis, 3> ax;
  Vec3List q(p.position);  // wrapped positions
  for (int a = 0; a < 3; ++a) {
    Axis& A = ax[a];
    A.periodic = is_box && p.container.box.periodic[a];
    if (A.periodic) {
      A.origin = p.container.box.lo[a];
      A.length = p.container.box.hi[a] - p.container.box.lo[a];
      for (auto& v : q) v[a] -= A.length * std::floor((v[a] - A.origin) / A.length);
      double nc = std::floor(A.length / cell_target);
      A.ncell = static_cast<int64_t>(std::clamp(nc, 1.0, 1099511627776.0));  // <= 2^40 cells
      A.cell = A.length / static_cast<double>(A.ncell);
    } else {
      double lo = q[0][a], hi = q[0][a];
      for (const auto& v : q) {
        lo = std::min(lo, v[a]);
        hi = std::max(hi, v[a]);
      }
      A.origin = lo;
      A.cell = std::max(cell_target, (hi - lo) / 1099511627776.0);
      A.ncell = static_cast<int64_t>(std::floor((hi - lo) / A.cell)) + 1;
    }
  }
  using Key = std::array<int64_t, 3>;
  std::vector<Key> key(n);
  for (std::size_t i = 0; i < n; ++i)
    for (int a = 0; a < 3; ++a) {
      int64_t c = static_cast<int64_t>(std::floor((q[i][a] - ax[a].origin) / ax[a].cell));
      key[i][a] = std::clamp<int64_t>(c, 0, ax[a].ncell - 1);
    }
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t i, std::size_t j) { return key[i] < key[j]; });
  std::vector<Key> sorted_keys(n);
  for (std::size_t k = 0; k < n; ++k) sorted_keys[k] = key[order[k]];

  auto distance = [&](std::size_t i, std::size_t j) {
    Vec3 d = q[i] - q[j];
    for (int a = 0; a < 3; ++a)
      if (ax[a].periodic) d[a] -= ax[a].length * std::round(d[a] / ax[a].length);
    return d.norm();
  };
  auto report = [&](std::size_t i, std::size_t j) {
    if (p.id.size() == n && p.id[j] < p.id[i]) std::swap(i, j);
    std::ostringstream os;
    os << "coincident particles " << id_of(p, i) << " and " << id_of(p, j) << " at "
       << vec_text(p.position[i]) << " (centre distance " << distance(i, j) << ")";
    fail(source, where, os.str());
  };

  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t i = order[k];
    // Same cell: the equal keys follow in sorted order.
    for (std::size_t m = k + 1; m < n && sorted_keys[m] == sorted_keys[k]; ++m)
      if (distance(i, order[m]) <= eps) report(i, order[m]);
    // Neighbour cells across faces the particle is within eps of.
    std::array<std::array<int, 3>, 3> offs;
    std::array<int, 3> noff{};
    for (int a = 0; a < 3; ++a) {
      offs[a][noff[a]++] = 0;
      double local = q[i][a] - ax[a].origin - static_cast<double>(key[i][a]) * ax[a].cell;
      if (local < eps) offs[a][noff[a]++] = -1;
      if (ax[a].cell - local < eps) offs[a][noff[a]++] = +1;
    }
    for (int ia = 0; ia < noff[0]; ++ia)
      for (int ib = 0; ib < noff[1]; ++ib)
        for (int ic = 0; ic < noff[2]; ++ic) {
          std::array<int, 3> o{offs[0][ia], offs[1][ib], offs[2][ic]};
          if (o[0] == 0 && o[1] == 0 && o[2] == 0) continue;
          Key nk = key[i];
          bool valid = true;
          for (int a = 0; a < 3; ++a) {
            nk[a] += o[a];
            if (ax[a].periodic) {
              nk[a] = (nk[a] % ax[a].ncell + ax[a].ncell) % ax[a].ncell;
            } else if (nk[a] < 0 || nk[a] >= ax[a].ncell) {
              valid = false;
            }
          }
          if (!valid) continue;
          auto range = std::equal_range(sorted_keys.begin(), sorted_keys.end(), nk);
          for (auto it = range.first; it != range.second; ++it) {
            std::size_t j = order[static_cast<std::size_t>(it - sorted_keys.begin())];
            if (j != i && distance(i, j) <= eps) report(i, j);
          }
        }
  }
}

void check_packing(const Packing& p, const std::string& source, const std::string& where) {
  const std::size_t n = p.size();
  auto size_problem = [&](const std::string& what, std::size_t got) {
    fail(source, where, what + " has " + std::to_string(got) + " values for " + std::to_string(n) + " particles");
  };
  if (p.radius.size() != n) size_problem("radius", p.radius.size());
  if (p.id.size() != n) size_problem("id", p.id.size());
  if (!p.velocity.empty() && p.velocity.size() != n) size_problem("velocity", p.velocity.size());
  if (!p.flags.empty() && p.flags.size() != n) size_problem("flags", p.flags.size());
  for (const auto& [name, values] : p.fields)
    if (values.size() != n) size_problem("field '" + name + "'", values.size());
  for (const auto& [name, values] : p.int_fields)
    if (values.size() != n) size_problem("field '" + name + "'", values.size());

  for (std::size_t i = 0; i < n; ++i)
    if (!p.position[i].allFinite())
      fail(source, where, "position of particle " + id_of(p, i) + " is not finite " + vec_text(p.position[i]));
  for (std::size_t i = 0; i < p.velocity.size(); ++i)
    if (!p.velocity[i].allFinite())
      fail(source, where, "velocity of particle " + id_of(p, i) + " is not finite " + vec_text(p.velocity[i]));
  for (std::size_t i = 0; i < n; ++i)
    if (!(std::isfinite(p.radius[i]) && p.radius[i] > 0))
      fail(source, where,
           "radius of particle " + id_of(p, i) + " is " + text::format_double(p.radius[i]) + " (must be > 0)");
  if (!std::isfinite(p.time)) fail(source, where, "time is not finite");

  {
    std::vector<std::size_t> order(n);
    std::iota(order.begin(), order.end(), std::size_t{0});
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return p.id[a] < p.id[b]; });
    for (std::size_t k = 1; k < n; ++k)
      if (p.id[order[k]] == p.id[order[k - 1]])
        fail(source, where,
             "duplicate id " + std::to_string(p.id[order[k]]) + " (rows " +
                 std::to_string(std::min(order[k], order[k - 1])) + " and " +
                 std::to_string(std::max(order[k], order[k - 1])) + ")");
  }

  const Container& c = p.container;
  if (c.kind == Container::Kind::box) {
    for (int a = 0; a < 3; ++a)
      if (!(std::isfinite(c.box.lo[a]) && std::isfinite(c.box.hi[a]) && c.box.hi[a] > c.box.lo[a]))
        fail(source, where,
             std::string("box bounds on axis ") + "xyz"[a] + " are not an interval with hi > lo: " +
                 text::format_double(c.box.lo[a]) + " " + text::format_double(c.box.hi[a]));
  } else if (c.kind == Container::Kind::cylinder) {
    if (!(std::isfinite(c.cylinder.radius) && c.cylinder.radius > 0))
      fail(source, where, "cylinder radius " + text::format_double(c.cylinder.radius) + " is not > 0");
  }
  check_coincident(p, source, where);
}

}  // namespace

void validate_packing(const Packing& packing, const std::string& source) {
  check_packing(packing, source, "");
}

void validate_trajectory(const Trajectory& trajectory, const std::string& source) {
  if (trajectory.frames.empty()) throw InputError(source, "no frames");
  const Packing& first = trajectory.frames.front();
  const bool many = trajectory.frames.size() > 1;
  for (std::size_t f = 0; f < trajectory.frames.size(); ++f) {
    const Packing& p = trajectory.frames[f];
    const std::string where =
        many ? "frame " + std::to_string(f) + " (step " + std::to_string(p.step) + "): " : std::string();
    check_packing(p, source, where);
    if (f == 0) continue;
    if (p.size() != first.size())
      fail(source, where,
           std::to_string(p.size()) + " particles, frame 0 has " + std::to_string(first.size()) +
               " (N must not change between frames)");
    for (std::size_t i = 0; i < p.size(); ++i)
      if (p.id[i] != first.id[i])
        fail(source, where,
             "ids differ from frame 0 (row " + std::to_string(i) + ": id " + std::to_string(p.id[i]) +
                 ", frame 0 has id " + std::to_string(first.id[i]) + ")");
    // A packing's radii are those of its particles, the same in every frame (the .h5 stores them
    // once): a file whose radii change is bad input here, not a failure of the writer later.
    for (std::size_t i = 0; i < p.size(); ++i)
      if (p.radius[i] != first.radius[i])
        fail(source, where,
             "the radius of id " + std::to_string(p.id[i]) + " differs from frame 0 (radii must not change between frames)");
  }
}

}  // namespace gx
