// Sub-voxel refinement of bead centres and radii by fitting a blurred-sphere grey-value model.
//
// Model (voxel units): a ball of radius R convolved with an isotropic Gaussian PSF of sd sigma has,
// at distance d from its centre, the exact profile
//   P(d; R, sigma) = 1/2 [erf(a) + erf(b)] - sigma / (sqrt(2 pi) d) [exp(-a^2) - exp(-b^2)],
//   a = (R - d) / (sqrt 2 sigma), b = (R + d) / (sqrt 2 sigma)
// (the voxel's partial-volume box adds about 1/12 voxel^2 to sigma^2, absorbed by the fitted sigma).
// Non-overlapping spheres add linearly before the (linear) blur, so a voxel near bead i is modelled as
//   I(x) = bg + (fg - bg) [P_i(x) + sum_{j != i} P_j(x)],
// the neighbours j held at their current estimates. Per bead, Levenberg-Marquardt fits the centre,
// R, sigma, the local grey levels fg, bg and a linear gradient of the bead level across the bead
// (10 parameters: I = bg + (fg - bg + g.(x - c0)) occ; local levels and the gradient absorb cupping)
// to the raw grey values within R + 3 sigma + 1.5 of the centre, skipping voxels outside the volume
// and those the `FitDomain` excludes (container wall, plate, outside the field of view). Sweeps
// over all beads (Jacobi: neighbours from the previous sweep, or Gauss-Seidel over spatial colour
// classes) are repeated `sweeps` times. The profile comes from tables (blurred_ball_fast, then
// every 1/32 voxel per (R, sigma)); J^T J is accumulated in float (SSE, 16 partial sums per entry)
// and folded into double every 1024 voxels; a step below the tolerance is checked with the cost
// alone. The voxels are gathered row by row (spans of the shell, no per-voxel domain test away
// from the container) and the neighbour sums visit only the rows within each neighbour's reach.
#pragma once
#include <algorithm>
#include <vector>

#include "gx/packing.hpp"
#include "gx/seg/volume.hpp"

namespace gx::seg {

struct SphereFit {
  Vec3 centre = Vec3::Zero();  // voxel index coordinates of the volume (z relative to volume.z0)
  double radius = 0, sigma = 1, fg = 0, bg = 0;
  double rms = 0;            // residual rms (grey)
  double quality = 0;        // |fg - bg| / rms: contrast-to-residual ratio of the fit
  int n_voxels = 0, iterations = 0;
  bool ok = false;           // converged to plausible values
  double change = 0;         // max(|centre shift|, |radius change|, |sigma change| / 4) in the last compute (voxels)
};

// Voxels usable for fitting: inside the FOV circle, inside the container (rho < r_limit), above the
// plate (s > s_min along the axis). Disabled parts have has_* = false.
struct FitDomain {
  bool has_cylinder = false;
  Vec3 axis_point = Vec3::Zero(), axis_dir = Vec3(0, 0, 1);  // voxel coordinates
  double r_limit = 0;       // voxels with distance to the axis >= r_limit are excluded
  bool has_plate = false;
  double s_min = 0;         // voxels with (x - axis_point) . axis_dir <= s_min are excluded
  bool has_fov = false;
  double fov_x = 0, fov_y = 0, fov_r = 0;
  bool usable(double x, double y, double z) const;
  // True if every point within distance r of (x, y, z) is usable (conservative: false near the limits).
  bool ball_usable(double x, double y, double z, double r) const;
};

// The profile P and its derivatives (exposed for the tests).
double blurred_ball(double d, double R, double sigma, double* dd = nullptr, double* dR = nullptr,
                    double* dsigma = nullptr);
// The same with erf and exp(-x^2) from a table (absolute error < 2e-5; exact for d < 1): the fit's profile.
double blurred_ball_fast(double d, double R, double sigma, double* dd = nullptr, double* dR = nullptr,
                         double* dsigma = nullptr);

class SphereFitter {
 public:
  SphereFitter(int max_iterations = 15, int sweeps = 2) : max_iter_(max_iterations), sweeps_(sweeps) {}
  // Fit only the voxels of the shell |d - R| < k sigma + extra around the start sphere (0: the whole
  // ball of radius R + 3 sigma + 1.5). The centre information sits in the blurred edge (Fisher
  // information ~ P'(d)^2, < 2 % of it beyond 2.5 sigma), so from a close start a shell costs little
  // precision and about a third of the voxels.
  void set_shell(double k_sigma, double extra) { shell_k_ = k_sigma; shell_extra_ = extra; }
  // Use only the voxels with (i + j + k) % stride == 0 (1: all): for a coarse first pass whose
  // result later passes refine on all voxels.
  void set_stride(int stride) { stride_ = std::max(1, stride); }
  // Convergence: stop when a step moves centre and radius by less than this (voxels).
  void set_tolerance(double tol) { tol_ = tol; }
  // Neighbours fitted earlier in the same sweep enter with their new values (Gauss-Seidel over 8
  // spatial colour classes; deterministic) instead of last sweep's (Jacobi).
  void set_gauss_seidel(bool on) { gauss_seidel_ = on; }
  // `init`: starting centres/radii/sigma/levels (voxel units). Returns one fit per input, same order.
  // `active` (same size, optional): only beads with a non-zero entry are fitted; the others are
  // returned unchanged (change = 0) and enter the fits of their neighbours as they are.
  std::vector<SphereFit> compute(const Volume& volume, const FitDomain& domain, std::vector<SphereFit> init,
                                 const std::vector<char>* active = nullptr) const;

 private:
  int max_iter_, sweeps_;
  double shell_k_ = 0, shell_extra_ = 0;
  int stride_ = 1;
  double tol_ = 1e-3;
  bool gauss_seidel_ = false;
};

}  // namespace gx::seg
