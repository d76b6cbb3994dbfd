#include "gx/seg/filters.hpp"

#include <algorithm>
#include <cmath>

namespace gx::seg {

void gaussian_blur(Volume& v, double sigma) {
  if (!(sigma > 0)) return;
  const int rad = std::max(1, int(std::ceil(4 * sigma)));
  std::vector<double> w(2 * rad + 1);
  double s = 0;
  for (int i = -rad; i <= rad; ++i) s += (w[i + rad] = std::exp(-0.5 * i * i / (sigma * sigma)));
  for (double& x : w) x /= s;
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

}  // namespace gx::seg
