#include "gx/seg/synth_render.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>

#include "gx/atomic_file.hpp"
#include "gx/errors.hpp"
#include "gx/seg/filters.hpp"

namespace gx::seg {
namespace {

// Length of [a, b] intersected with [lo, hi].
inline double overlap1(double a, double b, double lo, double hi) {
  return std::max(0.0, std::min(b, hi) - std::max(a, lo));
}

}  // namespace

Volume render_synthetic(const Packing& pk, const SynthParams& P, SynthTruth* truth) {
  if (pk.size() == 0) throw InputError(pk.provenance.input_path, "packing has no particles");
  if (!(P.voxels_per_diameter >= 3 && P.voxels_per_diameter <= 200)) throw UsageError("--voxels-per-diameter must be in [3, 200]");
  if (P.blur < 0 || P.noise < 0 || P.rings < 0 || P.cupping < 0 || P.cupping >= 1) throw UsageError("blur/noise/rings must be >= 0, cupping in [0, 1)");
  double rmean = 0;
  for (double r : pk.radius) rmean += r;
  rmean /= double(pk.size());
  double unit_mm = 1e3;  // packing units (m) -> mm
  if (P.physical_diameter_mm > 0) unit_mm = P.physical_diameter_mm / (2 * rmean);
  const double vox = 2 * rmean / P.voxels_per_diameter;  // voxel size in packing units
  const double dvox = P.voxels_per_diameter;
  const bool cyl = P.container && pk.container.kind == Container::Kind::cylinder;
  // Extent of the scene in container-frame voxel units.
  Vec3 lo(1e300, 1e300, 1e300), hi(-1e300, -1e300, -1e300);
  for (std::size_t i = 0; i < pk.size(); ++i) {
    Vec3 c = pk.position[i] / vox;
    double r = pk.radius[i] / vox;
    lo = lo.cwiseMin(c - Vec3::Constant(r));
    hi = hi.cwiseMax(c + Vec3::Constant(r));
  }
  const double rc = cyl ? pk.container.cylinder.radius / vox : 0.0;
  const double wall = P.wall_thickness * dvox, plate = P.plate_thickness * dvox;
  double half_xy, zlo, zhi;
  if (cyl) {
    half_xy = rc + wall + P.margin_xy;
    zlo = -plate - P.margin_z;
    zhi = hi.z() + P.headroom * dvox;
  } else {
    half_xy = std::max({-lo.x(), hi.x(), -lo.y(), hi.y()}) + P.margin_xy;
    zlo = lo.z() - P.margin_z;
    zhi = hi.z() + P.margin_z;
  }
  const int n_xy = int(std::ceil(2 * half_xy));
  const int nz_full = int(std::ceil(zhi - zlo));
  if (double(n_xy) * n_xy * nz_full > 4e9) throw UsageError("synthetic volume too large (> 4 Gvoxel)");
  // Voxel (i,j,k) centre <-> container frame: x = i - ax, z = k + zlo.
  const double ax = 0.5 * (n_xy - 1), ay = 0.5 * (n_xy - 1);
  Volume v;
  v.nx = v.ny = n_xy;
  v.nz = nz_full;
  v.data.assign(v.size(), 0.0f);
  // Bead occupancy (added), exact along z per sub-column.
  const int ss = std::max(1, P.supersampling);
  for (std::size_t b = 0; b < pk.size(); ++b) {
    const double cx = pk.position[b].x() / vox + ax, cy = pk.position[b].y() / vox + ay;
    const double cz = pk.position[b].z() / vox - zlo;
    const double r = pk.radius[b] / vox, r2 = r * r;
    const int i0 = std::max(0, int(std::floor(cx - r - 0.5))), i1 = std::min(v.nx - 1, int(std::ceil(cx + r + 0.5)));
    const int j0 = std::max(0, int(std::floor(cy - r - 0.5))), j1 = std::min(v.ny - 1, int(std::ceil(cy + r + 0.5)));
    const int k0 = std::max(0, int(std::floor(cz - r - 0.5))), k1 = std::min(v.nz - 1, int(std::ceil(cz + r + 0.5)));
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) {
        for (int sj = 0; sj < ss; ++sj)
          for (int si = 0; si < ss; ++si) {
            const double x = i - 0.5 + (si + 0.5) / ss - cx, y = j - 0.5 + (sj + 0.5) / ss - cy;
            const double q = r2 - x * x - y * y;
            if (q <= 0) continue;
            const double h = std::sqrt(q);
            const double za = cz - h, zb = cz + h;
            const int ka = std::max(k0, int(std::floor(za + 0.5))), kb = std::min(k1, int(std::floor(zb + 0.5)));
            for (int k = ka; k <= kb; ++k)
              v.at(i, j, k) += float(overlap1(za, zb, k - 0.5, k + 0.5) / (ss * ss));
          }
      }
  }
  // Grey values: beads, wall, plate, cupping.
  std::vector<float> wall_cov(std::size_t(n_xy) * n_xy, 0.f), disc_cov(wall_cov.size(), 0.f);
  if (cyl) {
    const int s2 = 8;
    for (int j = 0; j < n_xy; ++j)
      for (int i = 0; i < n_xy; ++i) {
        int in_wall = 0, in_disc = 0;
        for (int sj = 0; sj < s2; ++sj)
          for (int si = 0; si < s2; ++si) {
            double x = i - 0.5 + (si + 0.5) / s2 - ax, y = j - 0.5 + (sj + 0.5) / s2 - ay;
            double rho = std::hypot(x, y);
            if (rho >= rc && rho < rc + wall) ++in_wall;
            if (rho < rc + wall) ++in_disc;
          }
        wall_cov[std::size_t(j) * n_xy + i] = float(in_wall) / (s2 * s2);
        disc_cov[std::size_t(j) * n_xy + i] = float(in_disc) / (s2 * s2);
      }
  }
  const double rot_x = ax + P.rotation_offset / std::sqrt(2.0), rot_y = ay + P.rotation_offset / std::sqrt(2.0);
  const double r_fov = 0.5 * n_xy;
  const double z_wall_top = zhi - zlo;  // wall up to the top of the volume
  for (int k = 0; k < v.nz; ++k) {
    const double zc = k + zlo;  // container-frame z of the voxel centre
    const double plate_frac = cyl ? overlap1(-plate, 0.0, zc - 0.5, zc + 0.5) : 0.0;
    const double wall_frac_z = cyl ? overlap1(-plate, z_wall_top, zc - 0.5, zc + 0.5) : 0.0;
    for (int j = 0; j < v.ny; ++j)
      for (int i = 0; i < v.nx; ++i) {
        const std::size_t p2 = std::size_t(j) * n_xy + i;
        double ob = std::min(1.0, double(v.at(i, j, k)));
        double ow = cyl ? wall_cov[p2] * wall_frac_z + (disc_cov[p2] - wall_cov[p2]) * plate_frac : 0.0;
        ow = std::min(ow, 1.0 - ob);
        double inside = cyl ? disc_cov[p2] : 1.0;
        double g = P.mu_pore * inside + P.mu_air * (1 - inside) + (P.mu_bead - P.mu_pore) * ob + (P.mu_wall - P.mu_pore) * ow;
        if (P.cupping > 0) {
          double rr = std::hypot(i - rot_x, j - rot_y) / r_fov;
          g *= 1.0 - P.cupping * std::max(0.0, 1.0 - rr * rr);
        }
        v.at(i, j, k) = float(g);
      }
  }
  if (P.blur > 0) gaussian_blur(v, P.blur);
  std::mt19937_64 rng(P.seed);
  if (P.rings > 0) {
    // Rings: thin circles (width ~0.7 voxel) at random radii, one every ~3 voxels on average.
    std::normal_distribution<double> amp(0.0, P.rings);
    std::uniform_real_distribution<double> uni(0.0, 1.0);
    std::vector<double> prof(int(r_fov * 1.5) + 4, 0.0);
    for (std::size_t m = 0; m < prof.size() / 3; ++m) {
      double rr = uni(rng) * (prof.size() - 2), a = amp(rng);
      for (std::size_t q = 0; q < prof.size(); ++q) prof[q] += a * std::exp(-0.5 * std::pow((q - rr) / 0.7, 2));
    }
    for (int j = 0; j < v.ny; ++j)
      for (int i = 0; i < v.nx; ++i) {
        double rr = std::hypot(i - rot_x, j - rot_y);
        int q = int(rr);
        double f = rr - q;
        double add = q + 1 < int(prof.size()) ? prof[q] * (1 - f) + prof[q + 1] * f : 0.0;
        for (int k = 0; k < v.nz; ++k) v.at(i, j, k) += float(add);
      }
  }
  if (P.poisson_scale > 0 || P.noise > 0) {
    std::normal_distribution<double> gn(0.0, 1.0);
    for (float& x : v.data) {
      double g = x;
      if (P.poisson_scale > 0) {
        double lam = std::max(0.0, g) * P.poisson_scale;
        // Normal approximation of Poisson (lam is large for realistic counts).
        g = (lam + std::sqrt(lam) * gn(rng)) / P.poisson_scale;
      }
      if (P.noise > 0) g += P.noise * gn(rng);
      x = float(g);
    }
  }
  if (P.fov_mask) {
    for (int j = 0; j < v.ny; ++j)
      for (int i = 0; i < v.nx; ++i)
        if (std::hypot(i - ax, j - ay) > r_fov - 0.5)
          for (int k = 0; k < v.nz; ++k) v.at(i, j, k) = 0.f;
  }
  // Crop.
  const int z0 = std::clamp(P.crop_z0, 0, v.nz - 1);
  const int z1 = P.crop_z1 < 0 ? v.nz : std::clamp(P.crop_z1, z0 + 1, v.nz);
  const int c = std::clamp(P.crop_xy, 0, n_xy / 2 - 2);
  Volume out;
  out.nx = out.ny = n_xy - 2 * c;
  out.nz = z1 - z0;
  out.nz_total = out.nz;
  out.data.resize(out.size());
  for (int k = 0; k < out.nz; ++k)
    for (int j = 0; j < out.ny; ++j)
      for (int i = 0; i < out.nx; ++i) out.at(i, j, k) = v.at(i + c, j + c, k + z0);
  out.spacing = {vox * unit_mm, vox * unit_mm, vox * unit_mm};
  out.unit = "mm";
  out.spacing_known = true;
  out.bits = P.bits;
  if (truth) {
    *truth = SynthTruth{};
    truth->voxel_size_mm = vox * unit_mm;
    truth->axis_x = ax - c;
    truth->axis_y = ay - c;
    truth->z_plate = -zlo - z0;
    truth->container_radius_vox = rc;
    for (std::size_t b = 0; b < pk.size(); ++b) {
      truth->id.push_back(pk.id.empty() ? int64_t(b + 1) : pk.id[b]);
      Vec3 cv(pk.position[b].x() / vox + ax - c, pk.position[b].y() / vox + ay - c, pk.position[b].z() / vox - zlo - z0);
      truth->centre_vox.push_back(cv);
      truth->radius_vox.push_back(pk.radius[b] / vox);
      truth->centre_mm.push_back(pk.position[b] * unit_mm);
      truth->radius_mm.push_back(pk.radius[b] * unit_mm);
    }
  }
  return out;
}

void write_truth_csv(const std::string& path, const SynthTruth& t, const Volume& v) {
  AtomicOutput out(path);
  {
    std::FILE* f = std::fopen(out.temp_path().c_str(), "w");
    if (!f) throw Error(path + ": cannot create file");
    std::fprintf(f, "id,x,y,z,r,x_vox,y_vox,z_vox,r_vox,inside\n");
    for (std::size_t i = 0; i < t.id.size(); ++i) {
      const Vec3& c = t.centre_vox[i];
      const bool inside = c.x() >= -0.5 && c.x() <= v.nx - 0.5 && c.y() >= -0.5 && c.y() <= v.ny - 0.5 &&
                          c.z() >= -0.5 && c.z() <= v.nz - 0.5;
      std::fprintf(f, "%lld,%.6f,%.6f,%.6f,%.6f,%.4f,%.4f,%.4f,%.4f,%d\n", (long long)t.id[i], t.centre_mm[i].x(),
                   t.centre_mm[i].y(), t.centre_mm[i].z(), t.radius_mm[i], c.x(), c.y(), c.z(), t.radius_vox[i],
                   inside ? 1 : 0);
    }
    if (std::fclose(f) != 0) throw Error(path + ": write failed");
  }
  out.commit();
}

}  // namespace gx::seg
