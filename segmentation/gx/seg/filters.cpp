#include "gx/seg/filters.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace gx::seg {

void gaussian_blur(Volume& v, double sigma) {
  if (!(sigma > 0)) return;
  int rad;
  const std::vector<double> w = gaussian_kernel(sigma, rad);
  const int n[3] = {v.nx, v.ny, v.nz};
  const std::size_t stride[3] = {1, std::size_t(v.nx), std::size_t(v.nx) * v.ny};
  for (int ax = 0; ax < 3; ++ax) {
    const int len = n[ax];
    const std::size_t st = stride[ax];
    const std::size_t lines = v.size() / len;
    const int a1 = (ax + 1) % 3, a2 = (ax + 2) % 3;
#pragma omp parallel
    {
      std::vector<float> buf(len);
#pragma omp for schedule(static)
      for (long long l = 0; l < (long long)lines; ++l) {
        const std::size_t u = std::size_t(l) % n[a1], q = std::size_t(l) / n[a1];
        const std::size_t base = u * stride[a1] + q * stride[a2];
        for (int i = 0; i < len; ++i) buf[i] = v.data[base + i * st];
        for (int i = 0; i < len; ++i) {
          double acc = 0;
          for (int t = -rad; t <= rad; ++t) acc += w[t + rad] * buf[std::clamp(i + t, 0, len - 1)];
          v.data[base + i * st] = float(acc);
        }
      }
    }
  }
}

double otsu_threshold(const std::vector<float>& values, const std::vector<uint8_t>& use) {
  std::vector<float> sample;
  const std::size_t step = std::max<std::size_t>(1, values.size() / 2000000);
  for (std::size_t i = 0; i < values.size(); i += step)
    if (use.empty() || use[i]) sample.push_back(values[i]);
  if (sample.size() < 2) return 0;
  std::size_t a = sample.size() / 1000, b = sample.size() - 1 - sample.size() / 1000;
  std::nth_element(sample.begin(), sample.begin() + a, sample.end());
  const double lo = sample[a];
  std::nth_element(sample.begin(), sample.begin() + b, sample.end());
  const double hi = sample[b];
  if (!(hi > lo)) return lo;
  const int nb = 256;
  std::vector<double> h(nb, 0);
  for (float x : sample) h[std::clamp(int((x - lo) / (hi - lo) * nb), 0, nb - 1)] += 1;
  double tot = 0, sum = 0;
  for (int i = 0; i < nb; ++i) { tot += h[i]; sum += i * h[i]; }
  double w0 = 0, s0 = 0, best = -1;
  int bi = 0;
  for (int i = 0; i < nb; ++i) {
    w0 += h[i];
    s0 += i * h[i];
    if (w0 == 0 || w0 == tot) continue;
    double m0 = s0 / w0, m1 = (sum - s0) / (tot - w0);
    double bc = w0 * (tot - w0) * (m0 - m1) * (m0 - m1);
    if (bc > best) { best = bc; bi = i; }
  }
  return lo + (bi + 1.0) * (hi - lo) / nb;
}

std::vector<double> gaussian_kernel(double sigma, int& rad) {
  rad = std::max(1, int(std::ceil(4 * sigma)));
  std::vector<double> w(2 * rad + 1);
  double s = 0;
  for (int i = -rad; i <= rad; ++i) s += (w[i + rad] = std::exp(-0.5 * i * i / (sigma * sigma)));
  for (double& x : w) x /= s;
  return w;
}

namespace {

// x and y passes of the separable blur on one page (nx*ny floats) in place; borders replicated.
// Float accumulation (9 taps for sigma 1: rounding ~1e-6 relative, far below any grey step).
void blur_page_xy(float* page, int nx, int ny, const std::vector<float>& w, int rad, std::vector<float>& buf) {
  buf.resize(std::max(nx, ny));
  for (int j = 0; j < ny; ++j) {
    float* row = page + std::size_t(j) * nx;
    std::copy(row, row + nx, buf.begin());
    for (int i = 0; i < nx; ++i) {
      float acc = 0;
      if (i >= rad && i + rad < nx)
        for (int t = -rad; t <= rad; ++t) acc += w[t + rad] * buf[i + t];
      else
        for (int t = -rad; t <= rad; ++t) acc += w[t + rad] * buf[std::clamp(i + t, 0, nx - 1)];
      row[i] = acc;
    }
  }
  // y pass over whole rows at a time (contiguous, vectorises).
  std::vector<float> col(page, page + std::size_t(nx) * ny);
  std::vector<float> acc(nx);
  for (int j = 0; j < ny; ++j) {
    std::fill(acc.begin(), acc.end(), 0.0f);
    for (int t = -rad; t <= rad; ++t) {
      const float* src = col.data() + std::size_t(std::clamp(j + t, 0, ny - 1)) * nx;
      const float wt = w[t + rad];
      for (int i = 0; i < nx; ++i) acc[i] += wt * src[i];
    }
    std::copy(acc.begin(), acc.end(), page + std::size_t(j) * nx);
  }
}

// Calls emit(k, page) for every page k of the smoothed volume, in order, holding only a chunk of
// xy-blurred pages (plus 2 rad halo pages) at a time.
template <typename Emit>
void smoothed_pages(const Volume& v, double sigma, Emit&& emit) {
  int rad;
  const std::vector<double> wd = gaussian_kernel(sigma, rad);
  const std::vector<float> w(wd.begin(), wd.end());
  const std::size_t plane = std::size_t(v.nx) * v.ny;
  const int chunk = int(std::clamp<std::size_t>((std::size_t(64) << 20) / (plane * sizeof(float)) , 4, 32));
  std::vector<float> out(plane);
  for (int k0 = 0; k0 < v.nz; k0 += chunk) {
    const int k1 = std::min(v.nz, k0 + chunk);
    const int a = std::max(0, k0 - rad), b = std::min(v.nz, k1 + rad);
    std::vector<float> xy(std::size_t(b - a) * plane);
#pragma omp parallel
    {
      std::vector<float> buf;
#pragma omp for schedule(static)
      for (int k = a; k < b; ++k) {
        float* p = xy.data() + std::size_t(k - a) * plane;
        std::copy(v.data.begin() + std::size_t(k) * plane, v.data.begin() + std::size_t(k + 1) * plane, p);
        blur_page_xy(p, v.nx, v.ny, w, rad, buf);
      }
    }
    for (int k = k0; k < k1; ++k) {
#pragma omp parallel for schedule(static)
      for (long long q0 = 0; q0 < (long long)plane; q0 += 4096) {
        const std::size_t q1 = std::min(plane, std::size_t(q0) + 4096);
        std::fill(out.begin() + q0, out.begin() + q1, 0.0f);
        for (int t = -rad; t <= rad; ++t) {
          const float* src = xy.data() + std::size_t(std::clamp(k + t, a, b - 1) - a) * plane;
          const float wt = w[t + rad];
          for (std::size_t q = std::size_t(q0); q < q1; ++q) out[q] += wt * src[q];
        }
      }
      emit(k, out.data());
    }
  }
}

}  // namespace

double smooth_threshold(const Volume& v, double sigma, const std::vector<uint8_t>& inside, double fixed,
                        std::vector<uint8_t>& mask) {
  const std::size_t plane = std::size_t(v.nx) * v.ny, n = v.size();
  const std::size_t step = std::max<std::size_t>(1, n / 4000000);
  if (!(sigma > 0)) {  // --denoise 0: raw values
    double t = fixed;
    if (!std::isfinite(t)) {
      std::vector<float> sample;
      for (std::size_t i = 0; i < n; i += step)
        if (inside[i % plane]) sample.push_back(v.data[i]);
      t = otsu_threshold(sample, {});
    }
    mask.assign(n, 0);
    for (std::size_t i = 0; i < n; ++i) mask[i] = inside[i % plane] && v.data[i] > t;
    return t;
  }
  if (std::isfinite(fixed)) {
    mask.assign(n, 0);
    smoothed_pages(v, sigma, [&](int k, const float* s) {
      uint8_t* m = mask.data() + std::size_t(k) * plane;
      for (std::size_t q = 0; q < plane; ++q) m[q] = inside[q] && s[q] > fixed;
    });
    return fixed;
  }
  // The smoothed values stay within the input range (normalised positive kernel).
  auto [mn_it, mx_it] = std::minmax_element(v.data.begin(), v.data.end());
  const double lo = *mn_it, hi = *mx_it;
  const double scale = hi > lo ? 65535.0 / (hi - lo) : 0.0;
  std::vector<uint16_t> code(n);
  std::vector<float> sample;
  const float flo = float(lo), fscale = float(scale);
  smoothed_pages(v, sigma, [&](int k, const float* s) {
    const std::size_t base = std::size_t(k) * plane;
    uint16_t* c = code.data() + base;
    for (std::size_t q = 0; q < plane; ++q) c[q] = uint16_t(std::clamp((s[q] - flo) * fscale + 0.5f, 0.0f, 65535.0f));
    for (std::size_t i = (base + step - 1) / step * step; i < base + plane; i += step)
      if (inside[i - base]) sample.push_back(s[i - base]);
  });
  const double t = otsu_threshold(sample, {});
  // lo + code / scale > t  <=>  code > (t - lo) scale
  const double ct = (t - lo) * scale;
  const int cmin = ct < 0 ? 0 : (ct >= 65535 ? 65536 : int(std::floor(ct)) + 1);
  mask.assign(n, 0);
  for (int k = 0; k < v.nz; ++k) {
    const std::size_t base = std::size_t(k) * plane;
    for (std::size_t q = 0; q < plane; ++q) mask[base + q] = inside[q] && int(code[base + q]) >= cmin;
  }
  return t;
}

namespace {

// 1D squared distance transform of f (length n) into d (lower envelope of parabolas, F&H 2012),
// saturated at kSat. v, z are work arrays of size n and n + 1.
constexpr double kSat = 65535.0;

void edt_1d(const double* f, double* d, int n, int* vv, double* z) {
  // Saturated entries are ordinary (large, finite) parabolas: the envelope is exact wherever the
  // true value is below kSat and >= kSat elsewhere.
  int k = 0;
  vv[0] = 0;
  z[0] = -std::numeric_limits<double>::infinity();
  z[1] = std::numeric_limits<double>::infinity();
  for (int q = 1; q < n; ++q) {
    const double fq = f[q] + double(q) * q;
    double s = (fq - (f[vv[k]] + double(vv[k]) * vv[k])) / (2.0 * (q - vv[k]));
    while (s <= z[k]) {
      --k;
      s = (fq - (f[vv[k]] + double(vv[k]) * vv[k])) / (2.0 * (q - vv[k]));
    }
    ++k;
    vv[k] = q;
    z[k] = s;
    z[k + 1] = std::numeric_limits<double>::infinity();
  }
  k = 0;
  for (int q = 0; q < n; ++q) {
    while (z[k + 1] < q) ++k;
    const double dq = double(q - vv[k]);
    d[q] = std::min(kSat, dq * dq + f[vv[k]]);
  }
}

}  // namespace

DistanceMap distance_map(const std::vector<uint8_t>& mask, int nx, int ny, int nz) {
  DistanceMap out;
  const std::size_t plane = std::size_t(nx) * ny, n = plane * nz;
  out.d2.assign(n, 0);
  const int L = std::max({nx, ny, nz});
  // Zeros of the transform: background and the contour, i.e. foreground voxels with a background
  // voxel among their 26 neighbours (ITK SignedMaurer's fully connected contour; positions outside
  // the volume do not count). Interior = 3x3x3 box minimum of the mask, separable, computed in
  // place in d2 (0/1) before the x pass overwrites it line by line.
  // All three passes run along contiguous rows (prev / cur row buffers for y and z).
#pragma omp parallel
  {
    std::vector<uint16_t> prev(nx), cur(nx);
#pragma omp for schedule(static)
    for (long long line = 0; line < (long long)ny * nz; ++line) {  // x, straight from the mask
      const uint8_t* m = mask.data() + std::size_t(line) * nx;
      uint16_t* r = out.d2.data() + std::size_t(line) * nx;
      for (int i = 0; i < nx; ++i) r[i] = m[i] && m[std::max(0, i - 1)] && m[std::min(nx - 1, i + 1)];
    }
    // 3-row minimum along y or z: `count` rows of nx voxels from `first`, `stride` apart, in place.
    auto min3_rows = [&](uint16_t* first, std::size_t stride, int count) {
      std::copy(first, first + nx, prev.begin());
      for (int q = 0; q < count; ++q) {
        uint16_t* r = first + std::size_t(q) * stride;
        const uint16_t* next = first + std::size_t(std::min(count - 1, q + 1)) * stride;
        std::copy(r, r + nx, cur.begin());
        for (int i = 0; i < nx; ++i) r[i] = std::min({prev[i], cur[i], next[i]});
        prev.swap(cur);
      }
    };
#pragma omp for schedule(static)
    for (int k = 0; k < nz; ++k) min3_rows(out.d2.data() + std::size_t(k) * plane, nx, ny);  // y
#pragma omp for schedule(static)
    for (int j = 0; j < ny; ++j) min3_rows(out.d2.data() + std::size_t(j) * nx, plane, nz);  // z
  }
  // x pass: exact 1D distances (saturated) to the zeros.
#pragma omp parallel
  {
    std::vector<double> f(L), d(L), z(L + 1);
    std::vector<int> vv(L);
#pragma omp for schedule(static)
    for (long long line = 0; line < (long long)ny * nz; ++line) {
      // The input is binary (0 or saturated): the squared distance to the nearest zero, from a
      // forward and a backward scan (what edt_1d gives on such a line, in linear time).
      uint16_t* r = out.d2.data() + std::size_t(line) * nx;
      int last = -1;  // index of the last zero seen
      for (int i = 0; i < nx; ++i) {
        if (!r[i]) { last = i; continue; }
        vv[i] = last < 0 ? -1 : i - last;  // distance to the zero on the left (-1: none)
      }
      last = -1;
      for (int i = nx - 1; i >= 0; --i) {
        if (!r[i]) { last = i; continue; }
        int dist = vv[i];
        if (last >= 0 && (dist < 0 || last - i < dist)) dist = last - i;
        r[i] = uint16_t(dist < 0 ? kSat : std::min(kSat, double(dist) * dist));
      }
    }
    // y pass, then z pass, on the 16-bit squared distances.
#pragma omp for schedule(static)
    for (long long line = 0; line < (long long)nx * nz; ++line) {
      const int i = int(line % nx), k = int(line / nx);
      const std::size_t base = std::size_t(k) * plane + i;
      bool any = false;
      for (int j = 0; j < ny; ++j) any |= (f[j] = out.d2[base + std::size_t(j) * nx]) != 0;
      if (!any) continue;  // all zero (background): stays zero
      edt_1d(f.data(), d.data(), ny, vv.data(), z.data());
      for (int j = 0; j < ny; ++j) out.d2[base + std::size_t(j) * nx] = uint16_t(d[j]);
    }
#pragma omp for schedule(static)
    for (long long line = 0; line < (long long)plane; ++line) {
      bool any = false;
      for (int k = 0; k < nz; ++k) any |= (f[k] = out.d2[std::size_t(line) + std::size_t(k) * plane]) != 0;
      if (!any) continue;  // all zero: stays zero
      edt_1d(f.data(), d.data(), nz, vv.data(), z.data());
      for (int k = 0; k < nz; ++k) out.d2[std::size_t(line) + std::size_t(k) * plane] = uint16_t(d[k]);
    }
  }
  // Background and contour stay 0; the interior gets the distance to the nearest contour voxel.
  out.lut.resize(65536);
  for (int q = 0; q < 65536; ++q) out.lut[q] = float(std::sqrt(double(q)));
  return out;
}

}  // namespace gx::seg
