#include "gx/seg/synth_render.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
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

// The x and y passes of gaussian_blur on one page (n x n), in place, borders replicated.
void blur_page_xy(float* page, int n, const std::vector<double>& w, int rad) {
  for (int pass = 0; pass < 2; ++pass) {
    const std::size_t st = pass == 0 ? 1 : std::size_t(n), lst = pass == 0 ? std::size_t(n) : 1;
#pragma omp parallel
    {
      std::vector<float> buf(n);
#pragma omp for schedule(static)
      for (int l = 0; l < n; ++l) {
        float* base = page + l * lst;
        for (int i = 0; i < n; ++i) buf[i] = base[i * st];
        for (int i = 0; i < n; ++i) {
          double acc = 0;
          for (int t = -rad; t <= rad; ++t) acc += w[t + rad] * buf[std::clamp(i + t, 0, n - 1)];
          base[i * st] = float(acc);
        }
      }
    }
  }
}

}  // namespace

void render_synthetic_pages(const Packing& pk, const SynthParams& P, SynthTruth* truth, const SynthHeaderFn& begin,
                            const SynthPageFn& page_out) {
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
  const int nz = int(std::ceil(zhi - zlo));  // pages of the uncropped volume
  if (double(n_xy) * n_xy * nz > 2e11) throw UsageError("synthetic volume too large (> 200 Gvoxel)");
  // Voxel (i,j,k) centre <-> container frame: x = i - ax, z = k + zlo.
  const double ax = 0.5 * (n_xy - 1), ay = 0.5 * (n_xy - 1);
  const std::size_t plane = std::size_t(n_xy) * n_xy;
  // Output: crop in z and xy.
  const int z0 = std::clamp(P.crop_z0, 0, nz - 1);
  const int z1 = P.crop_z1 < 0 ? nz : std::clamp(P.crop_z1, z0 + 1, nz);
  const int c = std::clamp(P.crop_xy, 0, n_xy / 2 - 2);
  Volume header;
  header.nx = header.ny = n_xy - 2 * c;
  header.nz = z1 - z0;
  header.nz_total = header.nz;
  header.spacing = {vox * unit_mm, vox * unit_mm, vox * unit_mm};
  header.unit = "mm";
  header.spacing_known = true;
  header.bits = P.bits;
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
  begin(header);

  // Per-pixel maps: wall and disc coverage, ring offsets, field-of-view mask.
  std::vector<float> wall_cov(plane, 0.f), disc_cov(plane, 0.f);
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
  // The generator is consumed in the order of the whole-volume rendering: rings, then the noise of
  // every voxel of the uncropped volume in memory order (page by page here).
  std::mt19937_64 rng(P.seed);
  std::vector<float> ring_add;
  if (P.rings > 0) {
    // Rings: thin circles (width ~0.7 voxel) at random radii, one every ~3 voxels on average.
    std::normal_distribution<double> amp(0.0, P.rings);
    std::uniform_real_distribution<double> uni(0.0, 1.0);
    std::vector<double> prof(int(r_fov * 1.5) + 4, 0.0);
    for (std::size_t m = 0; m < prof.size() / 3; ++m) {
      double rr = uni(rng) * (prof.size() - 2), a = amp(rng);
      for (std::size_t q = 0; q < prof.size(); ++q) prof[q] += a * std::exp(-0.5 * std::pow((q - rr) / 0.7, 2));
    }
    ring_add.assign(plane, 0.f);
    for (int j = 0; j < n_xy; ++j)
      for (int i = 0; i < n_xy; ++i) {
        double rr = std::hypot(i - rot_x, j - rot_y);
        int q = int(rr);
        double f = rr - q;
        double add = q + 1 < int(prof.size()) ? prof[q] * (1 - f) + prof[q + 1] * f : 0.0;
        ring_add[std::size_t(j) * n_xy + i] = float(add);
      }
  }
  std::normal_distribution<double> gn(0.0, 1.0);
  std::vector<uint8_t> outside_fov;
  if (P.fov_mask) {
    outside_fov.assign(plane, 0);
    for (int j = 0; j < n_xy; ++j)
      for (int i = 0; i < n_xy; ++i) outside_fov[std::size_t(j) * n_xy + i] = std::hypot(i - ax, j - ay) > r_fov - 0.5;
  }
  int rad = 0;
  std::vector<double> w;
  // The kernel of gaussian_blur (filters.cpp), so that the streamed blur reproduces it bit for bit.
  if (P.blur > 0) w = gaussian_kernel(P.blur, rad);
  // Bead geometry (voxel units of the uncropped volume) and page range.
  const std::size_t nb = pk.size();
  std::vector<double> bcx(nb), bcy(nb), bcz(nb), br(nb);
  std::vector<int> bk0(nb), bk1(nb);
  for (std::size_t b = 0; b < nb; ++b) {
    bcx[b] = pk.position[b].x() / vox + ax;
    bcy[b] = pk.position[b].y() / vox + ay;
    bcz[b] = pk.position[b].z() / vox - zlo;
    br[b] = pk.radius[b] / vox;
    bk0[b] = std::max(0, int(std::floor(bcz[b] - br[b] - 0.5)));
    bk1[b] = std::min(nz - 1, int(std::ceil(bcz[b] + br[b] + 0.5)));
  }
  int chunk = P.chunk_pages;
  if (chunk <= 0) chunk = std::max(int(std::ceil(dvox)) + 2, int((1u << 30) / (4.0 * double(plane))));
  chunk = std::clamp(chunk, 1, nz);
  const int ss = std::max(1, P.supersampling);
  // Window of pages blurred in x and y (pages win_first .. win_first + size - 1).
  std::deque<std::vector<float>> win;
  int win_first = 0;
  std::vector<std::vector<float>> spare;  // recycled page buffers
  std::vector<float> zpage(plane), cpage(c > 0 ? std::size_t(header.nx) * header.ny : 0);
  int next_out = 0;  // next page of the uncropped volume to finish
  for (int c0 = 0; c0 < nz && next_out < z1; c0 += chunk) {
    const int c1 = std::min(nz, c0 + chunk);
    std::vector<float*> pg(c1 - c0);
    for (int k = c0; k < c1; ++k) {
      std::vector<float> buf;
      if (!spare.empty()) {
        buf = std::move(spare.back());
        spare.pop_back();
        std::fill(buf.begin(), buf.end(), 0.f);
      } else {
        buf.assign(plane, 0.f);
      }
      win.push_back(std::move(buf));
    }
    for (int k = c0; k < c1; ++k) pg[k - c0] = win[k - win_first].data();
    // Bead occupancy (added), exact along z per sub-column; beads in input order.
    for (std::size_t b = 0; b < nb; ++b) {
      if (bk1[b] < c0 || bk0[b] >= c1) continue;
      const double cx = bcx[b], cy = bcy[b], cz = bcz[b];
      const double r = br[b], r2 = r * r;
      const int i0 = std::max(0, int(std::floor(cx - r - 0.5))), i1 = std::min(n_xy - 1, int(std::ceil(cx + r + 0.5)));
      const int j0 = std::max(0, int(std::floor(cy - r - 0.5))), j1 = std::min(n_xy - 1, int(std::ceil(cy + r + 0.5)));
      const int k0 = std::max(bk0[b], c0), k1 = std::min(bk1[b], c1 - 1);
      for (int j = j0; j <= j1; ++j)
        for (int i = i0; i <= i1; ++i) {
          const std::size_t p2 = std::size_t(j) * n_xy + i;
          for (int sj = 0; sj < ss; ++sj)
            for (int si = 0; si < ss; ++si) {
              const double x = i - 0.5 + (si + 0.5) / ss - cx, y = j - 0.5 + (sj + 0.5) / ss - cy;
              const double q = r2 - x * x - y * y;
              if (q <= 0) continue;
              const double h = std::sqrt(q);
              const double za = cz - h, zb = cz + h;
              const int ka = std::max(k0, int(std::floor(za + 0.5))), kb = std::min(k1, int(std::floor(zb + 0.5)));
              for (int k = ka; k <= kb; ++k) pg[k - c0][p2] += float(overlap1(za, zb, k - 0.5, k + 0.5) / (ss * ss));
            }
        }
    }
    // Grey values: beads, wall, plate, cupping; then the x and y passes of the PSF.
    for (int k = c0; k < c1; ++k) {
      float* vk = pg[k - c0];
      const double zc = k + zlo;  // container-frame z of the voxel centre
      const double plate_frac = cyl ? overlap1(-plate, 0.0, zc - 0.5, zc + 0.5) : 0.0;
      const double wall_frac_z = cyl ? overlap1(-plate, z_wall_top, zc - 0.5, zc + 0.5) : 0.0;
#pragma omp parallel for schedule(static)
      for (int j = 0; j < n_xy; ++j)
        for (int i = 0; i < n_xy; ++i) {
          const std::size_t p2 = std::size_t(j) * n_xy + i;
          double ob = std::min(1.0, double(vk[p2]));
          double ow = cyl ? wall_cov[p2] * wall_frac_z + (disc_cov[p2] - wall_cov[p2]) * plate_frac : 0.0;
          ow = std::min(ow, 1.0 - ob);
          double inside = cyl ? disc_cov[p2] : 1.0;
          double g = P.mu_pore * inside + P.mu_air * (1 - inside) + (P.mu_bead - P.mu_pore) * ob + (P.mu_wall - P.mu_pore) * ow;
          if (P.cupping > 0) {
            double rr = std::hypot(i - rot_x, j - rot_y) / r_fov;
            g *= 1.0 - P.cupping * std::max(0.0, 1.0 - rr * rr);
          }
          vk[p2] = float(g);
        }
      if (rad > 0) blur_page_xy(vk, n_xy, w, rad);
    }
    // Finish the pages whose z-kernel lies in the window: blur in z, rings, noise, FOV, crop.
    const int last = c1 == nz ? nz : c1 - rad;  // pages < last can be finished
    for (; next_out < last && next_out < z1; ++next_out) {
      const int k = next_out;
      if (rad > 0) {
        std::vector<const float*> src(2 * rad + 1);
        for (int t = -rad; t <= rad; ++t) src[t + rad] = win[std::clamp(k + t, 0, nz - 1) - win_first].data();
#pragma omp parallel for schedule(static)
        for (long long p = 0; p < (long long)plane; ++p) {
          double acc = 0;
          for (int t = -rad; t <= rad; ++t) acc += w[t + rad] * src[t + rad][p];
          zpage[p] = float(acc);
        }
      } else {
        std::copy(win[k - win_first].begin(), win[k - win_first].end(), zpage.begin());
      }
      if (P.rings > 0)
        for (std::size_t p = 0; p < plane; ++p) zpage[p] += ring_add[p];
      if (P.poisson_scale > 0 || P.noise > 0) {
        for (std::size_t p = 0; p < plane; ++p) {
          double g = zpage[p];
          if (P.poisson_scale > 0) {
            double lam = std::max(0.0, g) * P.poisson_scale;
            // Normal approximation of Poisson (lam is large for realistic counts).
            g = (lam + std::sqrt(lam) * gn(rng)) / P.poisson_scale;
          }
          if (P.noise > 0) g += P.noise * gn(rng);
          zpage[p] = float(g);
        }
      }
      if (P.fov_mask)
        for (std::size_t p = 0; p < plane; ++p)
          if (outside_fov[p]) zpage[p] = 0.f;
      if (k >= z0) {
        if (c > 0) {
          for (int j = 0; j < header.ny; ++j)
            std::copy_n(zpage.data() + std::size_t(j + c) * n_xy + c, header.nx, cpage.data() + std::size_t(j) * header.nx);
          page_out(k - z0, cpage.data());
        } else {
          page_out(k - z0, zpage.data());
        }
      }
      // Pages below k + 1 - rad are no longer needed.
      while (win_first < next_out + 1 - rad && !win.empty()) {
        spare.push_back(std::move(win.front()));
        win.pop_front();
        ++win_first;
      }
    }
    if (spare.size() > 2) spare.resize(2);  // keep a few buffers for the next chunk, free the rest
  }
}

Volume render_synthetic(const Packing& pk, const SynthParams& P, SynthTruth* truth) {
  Volume out;
  render_synthetic_pages(
      pk, P, truth,
      [&](const Volume& h) {
        if (double(h.size()) > 4e9) throw UsageError("synthetic volume too large to hold in memory (> 4 Gvoxel)");
        out = h;
        out.data.resize(out.size());
      },
      [&](int k, const float* p) { std::copy_n(p, std::size_t(out.nx) * out.ny, out.data.data() + out.index(0, 0, k)); });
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
