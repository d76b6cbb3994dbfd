#include "gx/seg/seg_pipeline.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numeric>
#include <tuple>
#include <unordered_map>

#include "gx/errors.hpp"
#include "gx/seg/filters.hpp"

namespace gx::seg {
namespace {

std::chrono::steady_clock::time_point g_t0 = std::chrono::steady_clock::now();
void progress(bool on, const char* fmt, double a = 0, double b = 0, double c = 0) {
  if (!on) return;
  std::fprintf(stderr, "xct2centroids: [%6.1f s] ", std::chrono::duration<double>(std::chrono::steady_clock::now() - g_t0).count());
  std::fprintf(stderr, fmt, a, b, c);
  std::fprintf(stderr, "\n");
}

double median(std::vector<double> x) {
  if (x.empty()) return 0;
  std::nth_element(x.begin(), x.begin() + x.size() / 2, x.end());
  return x[x.size() / 2];
}

// Algebraic (Kasa) circle fit with two rounds of outlier rejection. Returns false if too few points.
bool fit_circle(std::vector<Eigen::Vector2d> pts, double& cx, double& cy, double& r, double& rms) {
  for (int round = 0; round < 3; ++round) {
    if (pts.size() < 12) return false;
    Eigen::MatrixXd A(pts.size(), 3);
    Eigen::VectorXd b(pts.size());
    for (std::size_t i = 0; i < pts.size(); ++i) {
      A(i, 0) = pts[i].x(); A(i, 1) = pts[i].y(); A(i, 2) = 1;
      b[i] = -(pts[i].squaredNorm());
    }
    Eigen::Vector3d s = A.colPivHouseholderQr().solve(b);
    cx = -s[0] / 2; cy = -s[1] / 2;
    r = std::sqrt(std::max(0.0, cx * cx + cy * cy - s[2]));
    std::vector<double> res;
    for (auto& p : pts) res.push_back(std::abs(std::hypot(p.x() - cx, p.y() - cy) - r));
    double mad = median(res);
    double ss = 0;
    for (double e : res) ss += e * e;
    rms = std::sqrt(ss / res.size());
    std::vector<Eigen::Vector2d> keep;
    for (std::size_t i = 0; i < pts.size(); ++i)
      if (res[i] <= std::max(1.0, 4 * 1.4826 * mad)) keep.push_back(pts[i]);
    if (keep.size() == pts.size()) break;
    pts.swap(keep);
  }
  return true;
}

// Bilinear sample of a 2D image.
double bilinear(const std::vector<float>& img, int nx, int ny, double x, double y) {
  if (x < 0 || y < 0 || x > nx - 1 || y > ny - 1) return 0;
  int i = std::min(int(x), nx - 2), j = std::min(int(y), ny - 2);
  double fx = x - i, fy = y - j;
  auto at = [&](int a, int b) { return double(img[std::size_t(b) * nx + a]); };
  return (1 - fy) * ((1 - fx) * at(i, j) + fx * at(i + 1, j)) + fy * ((1 - fx) * at(i, j + 1) + fx * at(i + 1, j + 1));
}

// Inner wall edge in the z-fraction image F of a chunk: 360 rays from (cx, cy) scanned inwards.
int wall_edges(const std::vector<float>& F, int nx, int ny, double cx, double cy, double rmax,
               std::vector<Eigen::Vector2d>& inner, std::vector<double>& outer_r, std::vector<Eigen::Vector2d>* outer_pts = nullptr) {
  int found = 0;
  for (int a = 0; a < 360; ++a) {
    const double th = a * M_PI / 180.0, ux = std::cos(th), uy = std::sin(th);
    double prev = bilinear(F, nx, ny, cx + rmax * ux, cy + rmax * uy);
    double r_out = -1;
    for (double r = rmax - 0.25; r > 2; r -= 0.25) {
      double f = bilinear(F, nx, ny, cx + r * ux, cy + r * uy);
      if (r_out < 0) {
        if (f >= 0.5 && prev < 0.5) {
          // The wall: stays ~1 for at least a voxel inwards.
          double f1 = bilinear(F, nx, ny, cx + (r - 1) * ux, cy + (r - 1) * uy);
          if (f1 > 0.85) {
            r_out = r + 0.25 * (f - 0.5) / std::max(1e-6, f - prev);
            if (outer_pts) outer_pts->emplace_back(cx + r_out * ux, cy + r_out * uy);
          } else {
            break;  // first structure from outside is not a solid ring: no wall on this ray
          }
        }
      } else if (f < 0.5 && prev >= 0.5) {
        const double ri = r + 0.25 * (0.5 - f) / std::max(1e-6, prev - f);
        if (r_out - ri >= 1.0) {
          inner.emplace_back(cx + ri * ux, cy + ri * uy);
          outer_r.push_back(r_out);
          ++found;
        }
        break;
      }
      prev = f;
    }
  }
  return found;
}

}  // namespace

Vec3 to_container_frame(const ContainerFit& c, const Vec3& p) {
  const Vec3 ez = c.axis_dir.normalized();
  Vec3 ex = Vec3::UnitX() - ez * ez.x();
  ex.normalize();
  const Vec3 ey = ez.cross(ex);
  const Vec3 o = c.axis_point + ez * c.s_plate;
  const Vec3 d = p - o;
  return Vec3(d.dot(ex), d.dot(ey), d.dot(ez));
}

void SegPipeline::compute(const Volume& v) {
  const auto t0 = std::chrono::steady_clock::now();
  g_t0 = t0;
  if (v.nx < 4 || v.ny < 4 || v.nz < 2) throw InputError(v.source, "volume too small (" + std::to_string(v.nx) + "x" + std::to_string(v.ny) + "x" + std::to_string(v.nz) + ")");
  const int nx = v.nx, ny = v.ny, nz = v.nz;
  const std::size_t plane = std::size_t(nx) * ny;
  const bool vb = p_.verbose;
  // Constant volume?
  {
    auto [mn, mx] = std::minmax_element(v.data.begin(), v.data.end());
    if (!(*mx > *mn)) throw InputError(v.source, "constant volume (all voxels " + std::to_string(*mn) + "): no beads");
  }
  ContainerFit cf = have_container_ ? container_ : ContainerFit{};
  // 1. FOV: pixels constant along z.
  std::vector<uint8_t> fov(plane, 1);
  if (!have_container_) {
    std::vector<float> mn(plane, 1e30f), mx(plane, -1e30f);
    for (int k = 0; k < nz; ++k)
      for (std::size_t q = 0; q < plane; ++q) {
        float x = v.data[k * plane + q];
        mn[q] = std::min(mn[q], x);
        mx[q] = std::max(mx[q], x);
      }
    auto cst = [&](int i, int j) { return mn[std::size_t(j) * nx + i] == mx[std::size_t(j) * nx + i]; };
    if (nz >= 3 && cst(0, 0) && cst(nx - 1, 0) && cst(0, ny - 1) && cst(nx - 1, ny - 1)) {
      cf.fov_found = true;
      cf.fov_x = 0.5 * (nx - 1);
      cf.fov_y = 0.5 * (ny - 1);
      double rmin = 1e30;
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i)
          if (cst(i, j)) rmin = std::min(rmin, std::hypot(i - cf.fov_x, j - cf.fov_y));
      cf.fov_r = rmin - 0.5;
    }
  }
  if (cf.fov_found)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        fov[std::size_t(j) * nx + i] = std::hypot(i - cf.fov_x, j - cf.fov_y) < cf.fov_r - 1.0;
  // 2. Denoise and threshold.
  std::vector<uint8_t> mask;
  cf.threshold = smooth_threshold(v, p_.denoise_sigma, fov, have_container_ ? container_.threshold : std::nan(""), mask);
  progress(vb, "threshold %.1f (Otsu on the denoised volume, sigma %.2f)", cf.threshold, p_.denoise_sigma);
  // 3. Container.
  if (!have_container_ && p_.detect_container) {
    const int chunks = std::clamp(nz / 40, 1, 6);
    std::vector<double> zc, cxs, cys, rins, routs;
    std::vector<float> Fall(plane, 0.f);
    std::vector<std::vector<float>> Fch(chunks, std::vector<float>(plane, 0.f));
    for (int k = 0; k < nz; ++k) {
      const int c = std::min(chunks - 1, k * chunks / nz);
      for (std::size_t q = 0; q < plane; ++q) Fch[c][q] += mask[k * plane + q];
    }
    for (int c = 0; c < chunks; ++c) {
      const int ka = c * nz / chunks, kb = (c + 1) * nz / chunks;
      for (std::size_t q = 0; q < plane; ++q) { Fall[q] += Fch[c][q]; Fch[c][q] /= float(kb - ka); }
    }
    for (float& f : Fall) f /= float(nz);
    // Centre estimate: centroid of pixels with some foreground.
    double sx = 0, sy = 0, sw = 0;
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        if (Fall[std::size_t(j) * nx + i] > 0.25) { sx += i; sy += j; sw += 1; }
    if (sw > 0) {
      double cx0 = sx / sw, cy0 = sy / sw;
      const double rmax = std::hypot(std::max(cx0, nx - 1 - cx0), std::max(cy0, ny - 1 - cy0));
      std::vector<Eigen::Vector2d> pts;
      std::vector<double> outer;
      std::vector<Eigen::Vector2d> opts;
      int found = wall_edges(Fall, nx, ny, cx0, cy0, rmax, pts, outer, &opts);
      (void)found;
      double cx, cy, r, rms;
      // The outer edge (air | wall) is clean; the inner one is blurred by the beads touching the
      // wall, so the centre comes from the outer edge and the inner radius from the grey profile.
      if (opts.size() >= 250 && fit_circle(opts, cx, cy, r, rms) && rms < 1.5) {
        cf.wall_found = true;
        cf.wall_rays = int(opts.size());
        cf.wall_rms = rms;
        cf.r_outer = r;
        const double r_in_rays = outer.empty() ? 0.5 * r : r - median([&] {
          std::vector<double> t;
          for (std::size_t q = 0; q < outer.size(); ++q) t.push_back(outer[q] - std::hypot(pts[q].x() - cx, pts[q].y() - cy));
          return t;
        }());
        // Radial grey profile (0.25-voxel bins) over the slices that are not plate.
        const double bin = 0.25;
        const int nb = int((r + 4) / bin) + 1;
        std::vector<double> gs(nb, 0.0), gn(nb, 0.0);
        for (int k = 0; k < nz; ++k) {
          long in = 0, tot = 0;
          for (int j = 0; j < ny; j += 2)
            for (int i = 0; i < nx; i += 2)
              if ((i - cx) * (i - cx) + (j - cy) * (j - cy) < 0.7225 * r_in_rays * r_in_rays) { ++tot; in += mask[k * plane + std::size_t(j) * nx + i]; }
          if (tot && double(in) / tot > 0.85) continue;  // plate slice
          for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
              const double rho = std::sqrt((i - cx) * (i - cx) + (j - cy) * (j - cy));
              const int q = int(rho / bin);
              if (q < nb && fov[std::size_t(j) * nx + i]) { gs[q] += v.data[k * plane + std::size_t(j) * nx + i]; gn[q] += 1; }
            }
        }
        std::vector<double> G(nb, 0.0);
        for (int q = 0; q < nb; ++q) G[q] = gn[q] > 0 ? gs[q] / gn[q] : 0.0;
        const int qa = std::max(0, int((r_in_rays - 2) / bin)), qb = std::min(nb - 1, int(r / bin));
        int qp = qb;
        for (int q = qa; q <= qb; ++q) if (G[q] > G[qp]) qp = q;
        const int qm0 = std::max(0, int(qp - 0.25 * r / bin));
        double gmin = G[qp];
        for (int q = qm0; q < qp; ++q) gmin = std::min(gmin, G[q]);
        const double L = 0.5 * (G[qp] + gmin);
        double r_in = r_in_rays;
        for (int q = qp; q > qm0; --q)
          if (G[q - 1] < L && G[q] >= L) {
            const double f = (L - G[q - 1]) / std::max(1e-9, G[q] - G[q - 1]);
            r_in = (q - 1 + 0.5 + f) * bin;
            break;
          }
        cf.r_inner = r_in;
        // Axis from the chunks.
        for (int c = 0; c < chunks && chunks > 1; ++c) {
          std::vector<Eigen::Vector2d> pc, po;
          std::vector<double> oc;
          wall_edges(Fch[c], nx, ny, cx, cy, rmax, pc, oc, &po);
          double a, b, rr, e;
          if (po.size() >= 250 && fit_circle(po, a, b, rr, e) && e < 1.0 && std::hypot(a - cx, b - cy) < 2.0) {
            zc.push_back(0.5 * (c * nz / chunks + (c + 1) * nz / chunks - 1));
            cxs.push_back(a); cys.push_back(b); rins.push_back(rr);
          }
        }
        if (zc.size() >= 2) {
          // Least-squares line x(z), y(z).
          double mz = std::accumulate(zc.begin(), zc.end(), 0.0) / zc.size();
          double mx_ = std::accumulate(cxs.begin(), cxs.end(), 0.0) / zc.size();
          double my_ = std::accumulate(cys.begin(), cys.end(), 0.0) / zc.size();
          double szz = 0, szx = 0, szy = 0;
          for (std::size_t q = 0; q < zc.size(); ++q) {
            szz += (zc[q] - mz) * (zc[q] - mz);
            szx += (zc[q] - mz) * (cxs[q] - mx_);
            szy += (zc[q] - mz) * (cys[q] - my_);
          }
          const double tx = szx / szz, ty = szy / szz;
          cf.axis_dir = Vec3(tx, ty, 1).normalized();
          cf.axis_point = Vec3(mx_ - tx * (mz + v.z0), my_ - ty * (mz + v.z0), 0);
        } else {
          cf.axis_point = Vec3(cx, cy, 0);
          cf.axis_dir = Vec3(0, 0, 1);
        }
        progress(vb, "container wall: inner radius %.2f voxels, thickness %.2f, centre-line fit rms %.3f",
                 cf.r_inner, cf.r_outer - cf.r_inner, rms);
        // Plate: slices at the bottom whose fraction of foreground inside the wall is ~1.
        std::vector<double> frac(nz, 0.0), gmean(nz, 0.0), gpore(nz, 0.0);
        for (int k = 0; k < nz; ++k) {
          const Vec3 a = cf.axis_point + cf.axis_dir * ((k + v.z0) / cf.axis_dir.z());
          long cnt = 0, tot = 0;
          double gsum = 0, psum = 0;
          long pn = 0;
          const double lim = (cf.r_inner - 2) * (cf.r_inner - 2);
          for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
              const double dx = i - a.x(), dy = j - a.y();
              if (dx * dx + dy * dy < lim && fov[std::size_t(j) * nx + i]) {
                ++tot;
                cnt += mask[k * plane + std::size_t(j) * nx + i];
                gsum += v.data[k * plane + std::size_t(j) * nx + i];
                if (!mask[k * plane + std::size_t(j) * nx + i]) { psum += v.data[k * plane + std::size_t(j) * nx + i]; ++pn; }
              }
            }
          frac[k] = tot ? double(cnt) / tot : 0.0;
          gmean[k] = tot ? gsum / tot : 0.0;
          gpore[k] = pn ? psum / pn : 0.0;
        }
        int k = 0;
        while (k < nz && frac[k] < 0.9 && k < nz / 4) ++k;  // air below the plate
        if (k < nz / 4 && frac[k] >= 0.9) {
          while (k + 1 < nz && frac[k + 1] >= 0.5) ++k;
          if (k + 1 < nz) {
            double zt = k + (frac[k] - 0.5) / std::max(1e-6, frac[k] - frac[k + 1]);
            // Refine on the mean grey value: the beads resting on the plate raise the foreground
            // fraction above it, but touch it only at points, so just above the face the profile
            // is the plate edge blurred into pore: it crosses half-way between the plate level
            // (median over the plate body) and the pore level (pore voxels of the slices above) at
            // the face itself (the blur is symmetric).
            int kb0 = k;
            while (kb0 > 0 && frac[kb0 - 1] >= 0.9) --kb0;
            std::vector<double> body, pore;
            for (int q = kb0 + 1; q < k - 1; ++q) body.push_back(gmean[q]);
            for (int q = k + 3; q < std::min(nz, k + 20); ++q) if (gpore[q] > 0) pore.push_back(gpore[q]);
            if (!body.empty() && !pore.empty()) {
              const double L = 0.5 * (median(body) + median(pore));
              for (int q = std::max(0, k - 3); q + 1 < std::min(nz, k + 4); ++q)
                if (gmean[q] >= L && gmean[q + 1] < L) { zt = q + (gmean[q] - L) / std::max(1e-9, gmean[q] - gmean[q + 1]); break; }
            }
            cf.plate_found = true;
            cf.s_plate = (zt + v.z0) / cf.axis_dir.z();
            progress(vb, "bottom plate: top face at z = %.2f voxels", zt + v.z0);
          }
        }
      }
    }
    if (!cf.wall_found) progress(vb, "no container wall visible: container from the bead positions");
  }
  // Remove wall, plate and outside from the mask.
  if (cf.wall_found || cf.plate_found) {
    for (int k = 0; k < nz; ++k)
      for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
          if (!mask[v.index(i, j, k)]) continue;  // already background
          const Vec3 d = Vec3(i, j, k + v.z0) - cf.axis_point;
          const double s = d.dot(cf.axis_dir);
          const double rho = (d - s * cf.axis_dir).norm();
          if ((cf.wall_found && rho >= cf.r_inner - 0.5) || (cf.plate_found && s <= cf.s_plate + 0.5))
            mask[v.index(i, j, k)] = 0;
        }
  }
  // 4. Seeds from the distance map.
  std::vector<Vec3> seeds;
  std::vector<double> seed_val;
  double R = p_.diameter_vox > 0 ? 0.5 * p_.diameter_vox : 0.0;
  std::size_t n_fg_count = 0;
  for (uint8_t m : mask) n_fg_count += m;  // integer sum: vectorises
  const double n_fg = double(n_fg_count);
  {
    DistanceMap dm = distance_map(mask, nx, ny, nz);
    std::vector<uint8_t>().swap(mask);
    struct Peak { float v; int i, j, k; };
    std::vector<Peak> peaks;
#pragma omp parallel
    {
      std::vector<Peak> local;
#pragma omp for schedule(static)
      for (int k = 0; k < nz; ++k)
        for (int j = 0; j < ny; ++j)
          for (int i = 0; i < nx; ++i) {
            const float c = dm[v.index(i, j, k)];
            if (c < 1.5f) continue;
            bool mx = true;
            for (int dk = -1; dk <= 1 && mx; ++dk)
              for (int dj = -1; dj <= 1 && mx; ++dj)
                for (int di = -1; di <= 1; ++di) {
                  const int a = i + di, b = j + dj, e = k + dk;
                  if (a < 0 || b < 0 || e < 0 || a >= nx || b >= ny || e >= nz) continue;
                  if (dm[v.index(a, b, e)] > c) { mx = false; break; }
                }
            if (mx) local.push_back({c, i, j, k});
          }
#pragma omp critical
      peaks.insert(peaks.end(), local.begin(), local.end());
    }
    if (peaks.empty()) throw InputError(v.source, "no beads found (no foreground blobs after removing the container)");
    std::sort(peaks.begin(), peaks.end(), [](const Peak& a, const Peak& b) {
      if (a.v != b.v) return a.v > b.v;
      return std::tie(a.k, a.j, a.i) < std::tie(b.k, b.j, b.i);
    });
    if (R <= 0) {
      std::vector<double> vals;
      for (auto& p : peaks) vals.push_back(p.v);
      const double p95 = vals[std::min(vals.size() - 1, vals.size() / 20)];
      std::vector<double> top;
      for (double x : vals) if (x > 0.6 * p95) top.push_back(x);
      R = median(top) + 0.5;  // Maurer: distance to the boundary voxels, ~R - 1/2 at a bead centre
      progress(vb, "expected diameter from the distance map: %.2f voxels", 2 * R);
    }
    if (R < 2.0) throw InputError(v.source, "no beads found (largest blobs are under 4 voxels across)");
    // NMS: beads do not overlap, so seeds closer than 0.65 D belong to one bead.
    const double r_edt = R;
    auto nms = [&](double Rn) {
      seeds.clear();
      seed_val.clear();
      const double sup = 1.3 * Rn, sup2 = sup * sup;
      const double cell = sup;
      std::unordered_map<long long, std::vector<int>> grid;
      auto key = [&](int a, int b, int c) { return ((long long)(a + 1000) * 100003 + (b + 1000)) * 100003 + (c + 1000); };
      for (const Peak& p : peaks) {
        if (p.v < 0.5 * r_edt) break;
        const Vec3 x(p.i, p.j, p.k);
        const int a = int(std::floor(p.i / cell)), b = int(std::floor(p.j / cell)), c = int(std::floor(p.k / cell));
        bool clash = false;
        for (int da = -1; da <= 1 && !clash; ++da)
          for (int db = -1; db <= 1 && !clash; ++db)
            for (int dc = -1; dc <= 1 && !clash; ++dc) {
              auto it = grid.find(key(a + da, b + db, c + dc));
              if (it == grid.end()) continue;
              for (int q : it->second)
                if ((seeds[q] - x).squaredNorm() < sup2) { clash = true; break; }
            }
        if (clash) continue;
        grid[key(a, b, c)].push_back(int(seeds.size()));
        seeds.push_back(x);
        seed_val.push_back(p.v);
      }
    };
    nms(R);
    if (p_.diameter_vox <= 0) {
      // The distance map underestimates R (smoothing, threshold); the foreground volume per seed
      // does not (cut beads bias it low a little; the fit loop below corrects the rest). The
      // suppression radius follows it.
      for (int it = 0; it < 3 && !seeds.empty(); ++it) {
        const double r_vol = std::cbrt(3.0 * n_fg / (4.0 * M_PI * seeds.size()));
        const bool same = std::abs(r_vol / R - 1) < 0.01;
        R = r_vol;
        if (same) break;
        nms(R);
      }
      progress(vb, "diameter from the foreground volume per seed: %.2f voxels", 2 * R);
    }
  }
  progress(vb, "%.0f seeds (distance-map maxima, suppression radius %.1f voxels)", double(seeds.size()), 1.3 * R);
  n_seeds_ = int(seeds.size());
  // Grey levels: pore/bead from the raw values around the seeds.
  std::vector<SphereFit> init(seeds.size());
  {
    std::vector<double> fgs;
    for (std::size_t b = 0; b < seeds.size(); ++b) {
      double s = 0;
      int c = 0;
      for (int dk = -1; dk <= 1; ++dk)
        for (int dj = -1; dj <= 1; ++dj)
          for (int di = -1; di <= 1; ++di) {
            int i = int(seeds[b].x()) + di, j = int(seeds[b].y()) + dj, k = int(seeds[b].z()) + dk;
            if (i < 0 || j < 0 || k < 0 || i >= nx || j >= ny || k >= nz) continue;
            s += v.at(i, j, k);
            ++c;
          }
      init[b].fg = s / std::max(1, c);
      fgs.push_back(init[b].fg);
    }
    const double fg_med = median(fgs);
    // Pore level: median of voxels below the threshold inside the FOV (sampled).
    std::vector<double> lows;
    const std::size_t low_step = std::max<std::size_t>(7, v.size() / 4000000);  // bounded sample (big slabs)
    for (std::size_t q = 0; q < v.size(); q += low_step)
      if (fov[q % plane] && v.data[q] < cf.threshold) lows.push_back(v.data[q]);
    const double bg = lows.empty() ? cf.threshold - (fg_med - cf.threshold) : median(lows);
    for (std::size_t b = 0; b < seeds.size(); ++b) {
      init[b].centre = seeds[b];
      init[b].radius = R;
      init[b].sigma = 1.0;
      init[b].bg = bg;
    }
  }
  // 5-6. Fit, filter, refit.
  FitDomain dom;
  // The blurred wall and plate reach ~2.5 sigma into the bed: keep the fits out of that band (the
  // first sweep assumes sigma = 1.5, later sweeps use the median fitted sigma).
  auto set_margin = [&](double sigma) {
    const double m = 1.0 + 2.5 * sigma;
    if (cf.wall_found) { dom.has_cylinder = true; dom.r_limit = cf.r_inner - m; }
    if (cf.plate_found) { dom.has_plate = true; dom.s_min = cf.s_plate + m; }
  };
  set_margin(1.5);
  dom.axis_point = cf.axis_point;
  dom.axis_dir = cf.axis_dir;
  if (cf.fov_found) { dom.has_fov = true; dom.fov_x = cf.fov_x; dom.fov_y = cf.fov_y; dom.fov_r = cf.fov_r - 1.0; }
  SphereFitter first(p_.max_iterations, 1);
  // The first sweep only has to bring the seeds close (the last sweep refines on all voxels): a
  // quarter of the voxels ((i + j + k) % 4 == 0) and a 0.01-voxel tolerance.
  first.set_stride(4);
  first.set_tolerance(0.01);
  // The fit needs a start radius within a few percent (neighbour terms use it). The median fitted
  // radius of a spread-out subset of ~300 seeds (every k-th in distance-map order; the others stay
  // at their starts as neighbours, exactly as in the full first sweep) sets it: the first sweep
  // restarts only on the subset, then runs once over the remaining seeds.
  std::vector<SphereFit> fits;
  {
    const std::size_t ns = init.size(), stride = std::max<std::size_t>(1, ns / 300);
    std::vector<char> subset(ns, 0);
    for (std::size_t b = 0; b < ns; b += stride) subset[b] = 1;
    fits = first.compute(v, dom, init, &subset);
    for (int restart = 0; restart < 3 && p_.diameter_vox <= 0; ++restart) {
      std::vector<double> rs;
      for (std::size_t b = 0; b < ns; ++b) if (subset[b] && fits[b].ok) rs.push_back(fits[b].radius);
      const double rmed = median(rs);
      if (rs.empty() || std::abs(rmed / R - 1) < 0.04) break;
      progress(vb, "restarting the first sweep with diameter %.3f voxels", 2 * rmed);
      R = rmed;
      for (auto& f : init) f.radius = R;
      fits = first.compute(v, dom, init, &subset);
    }
    if (stride > 1) {
      std::vector<char> rest(ns);
      for (std::size_t b = 0; b < ns; ++b) rest[b] = !subset[b];
      std::vector<SphereFit> start = init;
      std::vector<SphereFit> all = first.compute(v, dom, start, &rest);
      for (std::size_t b = 0; b < ns; ++b) if (rest[b]) fits[b] = all[b];
    }
  }
  std::vector<Vec3> removed;  // centres of the fits the last filter dropped (their neighbours must refit)
  auto filter = [&](std::vector<SphereFit>& f) {
    std::vector<double> rs, cs;
    for (auto& x : f) if (x.ok) { rs.push_back(x.radius); cs.push_back(x.fg - x.bg); }
    const double rm = median(rs), cm = median(cs);
    std::vector<SphereFit> keep;
    removed.clear();
    for (auto& x : f)
      if (x.ok && x.radius > 0.6 * rm && x.radius < 1.5 * rm && (x.fg - x.bg) > 0.35 * cm && x.quality >= p_.min_quality) keep.push_back(x);
      else removed.push_back(x.centre);
    // Duplicates: two fits closer than half their radii sum are one bead; keep the better fit.
    // The kept fits go into a grid of cells >= the largest clash distance, so each test visits
    // only the 27 cells around the candidate (same result as testing all kept fits).
    std::sort(keep.begin(), keep.end(), [](const SphereFit& a, const SphereFit& b) { return a.quality > b.quality; });
    std::vector<SphereFit> out;
    double rkeep = 0;
    for (auto& x : keep) rkeep = std::max(rkeep, x.radius);
    const double dcell = std::max(1.0, 1.6 * rkeep);
    std::unordered_map<long long, std::vector<int>> kept;
    auto ckey = [&](int a, int b, int c) { return ((long long)(a + 100000) * 200003 + (b + 100000)) * 200003 + (c + 100000); };
    for (auto& x : keep) {
      const int a = int(std::floor(x.centre.x() / dcell)), b = int(std::floor(x.centre.y() / dcell)), c = int(std::floor(x.centre.z() / dcell));
      bool dup = false;
      for (int da = -1; da <= 1 && !dup; ++da)
        for (int db = -1; db <= 1 && !dup; ++db)
          for (int dc = -1; dc <= 1 && !dup; ++dc) {
            auto it = kept.find(ckey(a + da, b + db, c + dc));
            if (it == kept.end()) continue;
            for (int q : it->second)
              if ((x.centre - out[q].centre).norm() < 0.8 * (x.radius + out[q].radius)) { dup = true; break; }
          }
      if (!dup) {
        kept[ckey(a, b, c)].push_back(int(out.size()));
        out.push_back(x);
      } else {
        removed.push_back(x.centre);
      }
    }
    n_rejected_ += int(f.size() - out.size());
    f.swap(out);
    return rm;
  };
  const std::string hint = p_.diameter_vox > 0 ? " (is --diameter right?)" : "";
  if (fits.empty()) throw InputError(v.source, "no beads found" + hint);
  double rm = filter(fits);
  if (fits.empty()) throw InputError(v.source, "no beads found (no seed fitted a sphere)" + hint);
  if (p_.diameter_vox > 0) {
    const double ratio = 2 * rm / p_.diameter_vox;
    if (ratio < 0.7 || ratio > 1.4)
      throw InputError(v.source, "--diameter " + std::to_string(p_.diameter_vox) + " voxels disagrees with the beads in the volume (median fitted diameter " + std::to_string(2 * rm) + " voxels)");
  }
  progress(vb, "first fit sweep: %.0f beads, median diameter %.3f voxels", double(fits.size()), 2 * rm);
  if (p_.sweeps > 1) {
    std::vector<double> sg;
    for (auto& f : fits) sg.push_back(f.sigma);
    const double sg_med = std::clamp(median(sg), 0.5, 3.0);
    set_margin(sg_med);
    // One sweep at a time, filtering in between, so that rejected seeds stop perturbing neighbours.
    SphereFitter more(std::min(p_.max_iterations, 8), 1);  // refinements start close to the optimum
    more.set_shell(2.5, 1.0);
    more.set_gauss_seidel(true);  // converges in fewer sweeps than Jacobi (clean RMS 0.009 -> 0.008)  // edge shell |d - R| < 2.5 sigma + 1 (the start is within ~0.1 voxel)
    for (int sw = 1; sw < p_.sweeps; ++sw) {
      std::vector<char> active(fits.size(), 1);
      if (sw == 1) {
        // Seeds whose first fit was rejected start again, now among converged neighbours.
        const std::size_t n_before = fits.size();
        for (const SphereFit& s0 : init) {
          bool covered = false;
          for (std::size_t q = 0; q < n_before && !covered; ++q)
            covered = (fits[q].centre - s0.centre).squaredNorm() < rm * rm;
          if (!covered) {
            SphereFit f = s0;
            f.radius = rm;
            fits.push_back(f);
          }
        }
        if (fits.size() > n_before) progress(vb, "retrying %.0f rejected seeds", double(fits.size() - n_before));
        active.assign(fits.size(), 1);
      } else {
        // Later sweeps refit only the beads whose neighbourhood changed in the last one (a fit moved
        // by more than 0.01 voxel, or one was dropped, within the interaction range of two beads):
        // the others would reproduce their last result.
        const double range = 2 * rm + 7 * sg_med + 3.0, cell = range;
        std::unordered_map<long long, std::vector<Vec3>> moved;
        auto key = [&](const Vec3& c, int da, int db, int dc) {
          return ((long long)(int(std::floor(c.x() / cell)) + da + 1000) * 100003 + (int(std::floor(c.y() / cell)) + db + 1000)) * 100003 +
                 (int(std::floor(c.z() / cell)) + dc + 1000);
        };
        const double eps = 0.01;
        for (auto& f : fits) if (f.change > eps) moved[key(f.centre, 0, 0, 0)].push_back(f.centre);
        for (auto& c : removed) moved[key(c, 0, 0, 0)].push_back(c);
        int n_active = 0;
        for (std::size_t b = 0; b < fits.size(); ++b) {
          bool hit = false;
          for (int da = -1; da <= 1 && !hit; ++da)
            for (int db = -1; db <= 1 && !hit; ++db)
              for (int dc = -1; dc <= 1 && !hit; ++dc) {
                auto it = moved.find(key(fits[b].centre, da, db, dc));
                if (it == moved.end()) continue;
                for (const Vec3& c : it->second)
                  if ((c - fits[b].centre).squaredNorm() < range * range) { hit = true; break; }
              }
          active[b] = hit;
          n_active += hit;
        }
        progress(vb, "sweep %.0f: refitting %.0f beads whose neighbourhood changed", double(sw + 1), double(n_active));
        if (n_active == 0) break;
      }
      more.set_tolerance(sw + 1 < p_.sweeps ? 3e-3 : 1e-3);  // the last sweep converges fully
      more.set_stride(sw + 1 < p_.sweeps ? 3 : 1);  // intermediate sweeps on a third of the voxels
      fits = more.compute(v, dom, fits, &active);
      rm = filter(fits);
    }
  }
  diameter_ = 2 * rm;
  progress(vb, "fits done: %.0f beads", double(fits.size()));
  // Full-scan coordinates.
  for (auto& f : fits) f.centre.z() += v.z0;
  // 8. Container from the beads if not visible.
  if (!cf.wall_found) {
    cf.from_beads = true;
    double sx = 0, sy = 0;
    for (auto& f : fits) { sx += f.centre.x(); sy += f.centre.y(); }
    cf.axis_point = Vec3(sx / fits.size(), sy / fits.size(), 0);
    cf.axis_dir = Vec3(0, 0, 1);
    double rmax = 0;
    for (auto& f : fits) rmax = std::max(rmax, std::hypot(f.centre.x() - cf.axis_point.x(), f.centre.y() - cf.axis_point.y()) + f.radius);
    cf.r_inner = rmax;
    cf.r_outer = rmax;
  }
  if (!cf.plate_found) {
    double zmin = 1e30;
    for (auto& f : fits) zmin = std::min(zmin, f.centre.z() - f.radius);
    cf.s_plate = zmin;
  }
  container_ = cf;
  // 7. Flags.
  beads_.clear();
  for (auto& f : fits) {
    Bead b;
    b.fit = f;
    beads_.push_back(b);
  }
  assign_flags(beads_, cf, nx, ny, v.nz_total > 0 ? v.nz_total : v.nz);
  seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void assign_flags(std::vector<Bead>& beads, const ContainerFit& cf, int nx, int ny, int nz_total) {
  const double zmax = nz_total - 0.5;
  for (Bead& b : beads) {
    const Vec3& c = b.fit.centre;
    const double r = b.fit.radius;
    b.flags = 0;
    if (c.x() - r < -0.5 || c.y() - r < -0.5 || c.z() - r < -0.5 || c.x() + r > nx - 0.5 || c.y() + r > ny - 0.5 || c.z() + r > zmax) b.flags |= kFlagCut;
    if (cf.fov_found && std::hypot(c.x() - cf.fov_x, c.y() - cf.fov_y) + r > cf.fov_r) b.flags |= kFlagCut;
    b.container_pos = to_container_frame(cf, c);
    const double tol = std::max(0.5, 0.1 * r);
    if (cf.wall_found && std::hypot(b.container_pos.x(), b.container_pos.y()) + r >= cf.r_inner - tol) b.flags |= kFlagWall;
    if (b.container_pos.z() - r <= tol) b.flags |= kFlagBottom;
  }
  std::sort(beads.begin(), beads.end(), [](const Bead& a, const Bead& b) {
    return std::make_tuple(a.container_pos.z(), a.container_pos.y(), a.container_pos.x()) <
           std::make_tuple(b.container_pos.z(), b.container_pos.y(), b.container_pos.x());
  });
}

Packing beads_to_packing(const std::vector<Bead>& beads, const ContainerFit& container, double diameter_vox,
                         double vs) {
  Packing p;
  for (std::size_t i = 0; i < beads.size(); ++i) {
    const Bead& b = beads[i];
    p.position.push_back(b.container_pos * vs);
    p.radius.push_back(b.fit.radius * vs);
    p.id.push_back(int64_t(i + 1));
    p.flags.push_back(b.flags);
    p.fields["fit_quality"].push_back(b.fit.quality);
    p.fields["fit_rms"].push_back(b.fit.rms);
    p.fields["fit_sigma_vox"].push_back(b.fit.sigma);
    p.fields["x_vox"].push_back(b.fit.centre.x());
    p.fields["y_vox"].push_back(b.fit.centre.y());
    p.fields["z_vox"].push_back(b.fit.centre.z());
  }
  p.container = Container::make_cylinder(container.r_inner * vs);
  p.observables["diameter"] = diameter_vox * vs;
  p.units = {{"diameter", "m"}, {"fit_sigma_vox", "voxel"}, {"x_vox", "voxel"}, {"y_vox", "voxel"}, {"z_vox", "voxel"}};
  return p;
}

}  // namespace gx::seg
