#include "gx/seg/slabs.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "gx/errors.hpp"

namespace gx::seg {

SlabRange slab_range(int nz, int k, int n, int overlap) {
  SlabRange r;
  r.core_begin = int((long long)k * nz / n);
  r.core_end = int((long long)(k + 1) * nz / n);
  r.read_begin = std::max(0, r.core_begin - overlap);
  r.read_end = std::min(nz, r.core_end + overlap);
  return r;
}

ContainerFit merge_containers(const std::vector<ContainerFit>& fits, const std::vector<SlabRange>& ranges) {
  ContainerFit out;
  if (fits.empty()) return out;
  out = fits.front();
  // Wall: line through (z_mid, centre at z_mid) of the slabs that saw it.
  std::vector<double> z, x, y, w, r, ro;
  for (std::size_t i = 0; i < fits.size(); ++i) {
    const ContainerFit& f = fits[i];
    if (!f.wall_found) continue;
    const double zm = 0.5 * (ranges[i].core_begin + ranges[i].core_end);
    const Vec3 a = f.axis_point + f.axis_dir * (zm / f.axis_dir.z());
    z.push_back(zm); x.push_back(a.x()); y.push_back(a.y()); w.push_back(std::max(1, f.wall_rays));
    r.push_back(f.r_inner); ro.push_back(f.r_outer);
  }
  if (!z.empty()) {
    out.wall_found = true;
    out.from_beads = false;
    double sw = 0, mz = 0, mx = 0, my = 0;
    for (std::size_t i = 0; i < z.size(); ++i) { sw += w[i]; mz += w[i] * z[i]; mx += w[i] * x[i]; my += w[i] * y[i]; }
    mz /= sw; mx /= sw; my /= sw;
    double szz = 0, szx = 0, szy = 0;
    for (std::size_t i = 0; i < z.size(); ++i) {
      szz += w[i] * (z[i] - mz) * (z[i] - mz);
      szx += w[i] * (z[i] - mz) * (x[i] - mx);
      szy += w[i] * (z[i] - mz) * (y[i] - my);
    }
    const double tx = szz > 0 ? szx / szz : 0, ty = szz > 0 ? szy / szz : 0;
    out.axis_dir = Vec3(tx, ty, 1).normalized();
    out.axis_point = Vec3(mx - tx * mz, my - ty * mz, 0);
    std::sort(r.begin(), r.end());
    std::sort(ro.begin(), ro.end());
    out.r_inner = r[r.size() / 2];
    out.r_outer = ro[ro.size() / 2];
  }
  out.plate_found = false;
  for (const ContainerFit& f : fits)
    if (f.plate_found) {
      // Plate top along the merged axis: same z crossing.
      const double zt = f.s_plate * f.axis_dir.z();
      out.plate_found = true;
      out.s_plate = zt / out.axis_dir.z();
      break;
    }
  if (!out.plate_found) {
    double s = 1e300;
    for (const ContainerFit& f : fits) s = std::min(s, f.s_plate);
    out.s_plate = s;
  }
  return out;
}

std::vector<Bead> merge_beads(const std::vector<std::vector<Bead>>& slabs) {
  std::vector<Bead> all;
  for (auto& s : slabs) all.insert(all.end(), s.begin(), s.end());
  std::sort(all.begin(), all.end(), [](const Bead& a, const Bead& b) { return a.fit.centre.z() < b.fit.centre.z(); });
  std::vector<Bead> out;
  std::vector<char> drop(all.size(), 0);
  for (std::size_t i = 0; i < all.size(); ++i) {
    if (drop[i]) continue;
    for (std::size_t j = i + 1; j < all.size(); ++j) {
      if (all[j].fit.centre.z() - all[i].fit.centre.z() > all[i].fit.radius + all[j].fit.radius) break;
      if ((all[j].fit.centre - all[i].fit.centre).norm() < 0.5 * (all[i].fit.radius + all[j].fit.radius)) {
        if (all[j].fit.quality > all[i].fit.quality) std::swap(all[i], all[j]);
        drop[j] = 1;
      }
    }
    out.push_back(all[i]);
  }
  return out;
}

void container_to_params(const ContainerFit& c, std::map<std::string, std::string>& p) {
  auto num = [](double x) { std::ostringstream s; s.precision(17); s << x; return s.str(); };
  p["seg.container.wall_found"] = c.wall_found ? "1" : "0";
  p["seg.container.plate_found"] = c.plate_found ? "1" : "0";
  p["seg.container.from_beads"] = c.from_beads ? "1" : "0";
  p["seg.container.axis_point_vox"] = num(c.axis_point.x()) + " " + num(c.axis_point.y()) + " " + num(c.axis_point.z());
  p["seg.container.axis_dir_vox"] = num(c.axis_dir.x()) + " " + num(c.axis_dir.y()) + " " + num(c.axis_dir.z());
  p["seg.container.r_inner_vox"] = num(c.r_inner);
  p["seg.container.r_outer_vox"] = num(c.r_outer);
  p["seg.container.s_plate_vox"] = num(c.s_plate);
  p["seg.container.fov_found"] = c.fov_found ? "1" : "0";
  p["seg.container.fov_vox"] = num(c.fov_x) + " " + num(c.fov_y) + " " + num(c.fov_r);
  p["seg.container.wall_rays"] = std::to_string(c.wall_rays);
  p["seg.container.wall_rms_vox"] = num(c.wall_rms);
  p["seg.threshold"] = num(c.threshold);
}

ContainerFit container_from_params(const std::map<std::string, std::string>& p, const std::string& file) {
  auto get = [&](const std::string& k) {
    auto it = p.find(k);
    if (it == p.end()) throw InputError(file, "missing parameter " + k + " (not written by xct2centroids --slab?)");
    return it->second;
  };
  // Each number checked: a damaged part is bad input naming the key, never std::stod's message.
  auto numbers = [&](const std::string& k, int count) {
    const std::string text = get(k);
    std::istringstream in(text);
    std::vector<double> v(count);
    for (double& x : v)
      if (!(in >> x) || !std::isfinite(x)) throw InputError(file, "parameter " + k + " = '" + text + "' is not " +
                                                                     std::to_string(count) + " finite number(s)");
    std::string rest;
    if (in >> rest) throw InputError(file, "parameter " + k + " = '" + text + "' has extra text");
    return v;
  };
  ContainerFit c;
  c.wall_found = get("seg.container.wall_found") == "1";
  c.plate_found = get("seg.container.plate_found") == "1";
  c.from_beads = get("seg.container.from_beads") == "1";
  const auto a = numbers("seg.container.axis_point_vox", 3), d = numbers("seg.container.axis_dir_vox", 3),
             f = numbers("seg.container.fov_vox", 3);
  c.axis_point = Vec3(a[0], a[1], a[2]);
  c.axis_dir = Vec3(d[0], d[1], d[2]);
  c.fov_x = f[0], c.fov_y = f[1], c.fov_r = f[2];
  c.r_inner = numbers("seg.container.r_inner_vox", 1)[0];
  c.r_outer = numbers("seg.container.r_outer_vox", 1)[0];
  c.s_plate = numbers("seg.container.s_plate_vox", 1)[0];
  c.fov_found = get("seg.container.fov_found") == "1";
  c.wall_rays = static_cast<int>(numbers("seg.container.wall_rays", 1)[0]);
  c.wall_rms = numbers("seg.container.wall_rms_vox", 1)[0];
  c.threshold = numbers("seg.threshold", 1)[0];
  if (!(c.axis_dir.norm() > 0)) throw InputError(file, "bad container axis");
  return c;
}

}  // namespace gx::seg
