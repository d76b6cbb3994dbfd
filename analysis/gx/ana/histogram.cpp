#include "gx/ana/histogram.hpp"

#include <algorithm>
#include <cmath>

#include "gx/errors.hpp"

namespace gx::ana {

Histogram1D::Histogram1D(double lo, double hi, int nbins) : lo_(lo), hi_(hi) {
  if (!(hi > lo) || !std::isfinite(hi - lo) || nbins < 1) throw UsageError("histogram: need lo < hi and bins >= 1");
  width_ = (hi - lo) / nbins;
  counts_.assign(nbins, 0.0);
}

void Histogram1D::add(double v, double weight) {
  if (std::isnan(v)) {
    nan_ += weight;
    return;
  }
  if (v < lo_) {
    under_ += weight;
    return;
  }
  if (v > hi_) {
    over_ += weight;
    return;
  }
  int k = static_cast<int>((v - lo_) / width_);
  k = std::clamp(k, 0, bins() - 1);
  counts_[k] += weight;
  total_ += weight;
}

void Histogram1D::add(const std::vector<double>& values) {
  for (double v : values) add(v);
}

void Histogram1D::add(const std::vector<double>& values, const std::vector<uint8_t>& mask) {
  if (mask.size() != values.size()) throw UsageError("histogram: mask and values differ in length");
  for (std::size_t i = 0; i < values.size(); ++i)
    if (mask[i]) add(values[i]);
}

void Histogram1D::clear() {
  std::fill(counts_.begin(), counts_.end(), 0.0);
  total_ = under_ = over_ = nan_ = 0;
}

std::vector<double> Histogram1D::density() const {
  std::vector<double> d(counts_.size(), 0.0);
  if (total_ > 0)
    for (std::size_t k = 0; k < d.size(); ++k) d[k] = counts_[k] / (total_ * width_);
  return d;
}

std::vector<double> Histogram1D::probability() const {
  std::vector<double> d(counts_.size(), 0.0);
  if (total_ > 0)
    for (std::size_t k = 0; k < d.size(); ++k) d[k] = counts_[k] / total_;
  return d;
}

Density2D::Density2D(double x_lo, double x_hi, int nx, double y_lo, double y_hi, int ny, double hx, double hy)
    : x_lo_(x_lo), x_hi_(x_hi), y_lo_(y_lo), y_hi_(y_hi), hx_(hx), hy_(hy), nx_(nx), ny_(ny) {
  if (!(x_hi > x_lo) || !(y_hi > y_lo) || nx < 1 || ny < 1 || !(hx > 0) || !(hy > 0))
    throw UsageError("density2d: need lo < hi, cells >= 1 and positive bandwidths");
  dx_ = (x_hi - x_lo) / nx;
  dy_ = (y_hi - y_lo) / ny;
  mass_.assign(static_cast<std::size_t>(nx) * ny, 0.0);
}

namespace {
// Exact kernel mass per cell along one axis, cells [lo + k d, lo + (k+1) d), truncated at 5 h.
void axis_weights(double mu, double h, double lo, double d, int n, int& k0, std::vector<double>& w) {
  const double reach = 5.0 * h;
  k0 = std::max(0, static_cast<int>(std::floor((mu - reach - lo) / d)));
  const int k1 = std::min(n - 1, static_cast<int>(std::floor((mu + reach - lo) / d)));
  w.clear();
  if (k1 < k0) return;
  const double s = 1.0 / (h * std::sqrt(2.0));
  double prev = std::erf((lo + k0 * d - mu) * s);
  for (int k = k0; k <= k1; ++k) {
    const double next = std::erf((lo + (k + 1) * d - mu) * s);
    w.push_back(0.5 * (next - prev));
    prev = next;
  }
}
}  // namespace

void Density2D::add(double x, double y, double weight) {
  if (!std::isfinite(x) || !std::isfinite(y)) return;
  samples_ += weight;
  int i0, j0;
  axis_weights(x, hx_, x_lo_, dx_, nx_, i0, wx_);
  axis_weights(y, hy_, y_lo_, dy_, ny_, j0, wy_);
  for (std::size_t a = 0; a < wx_.size(); ++a)
    for (std::size_t b = 0; b < wy_.size(); ++b)
      mass_[static_cast<std::size_t>(i0 + a) * ny_ + (j0 + b)] += weight * wx_[a] * wy_[b];
}

Density2D::Kernel Density2D::kernel(double x, double y) const {
  Kernel k;
  if (!std::isfinite(x) || !std::isfinite(y)) return k;
  k.finite = true;
  axis_weights(x, hx_, x_lo_, dx_, nx_, k.i0, k.wx);
  axis_weights(y, hy_, y_lo_, dy_, ny_, k.j0, k.wy);
  return k;
}

void Density2D::add(const Kernel& k, double weight) {
  if (!k.finite) return;
  samples_ += weight;
  for (std::size_t a = 0; a < k.wx.size(); ++a)
    for (std::size_t b = 0; b < k.wy.size(); ++b)
      mass_[static_cast<std::size_t>(k.i0 + a) * ny_ + (k.j0 + b)] += weight * k.wx[a] * k.wy[b];
}

void Density2D::add(const std::vector<double>& x, const std::vector<double>& y) {
  if (x.size() != y.size()) throw UsageError("density2d: x and y differ in length");
  for (std::size_t i = 0; i < x.size(); ++i) add(x[i], y[i]);
}

void Density2D::add(const std::vector<double>& x, const std::vector<double>& y, const std::vector<uint8_t>& mask) {
  if (x.size() != y.size() || mask.size() != x.size()) throw UsageError("density2d: x, y and mask differ in length");
  for (std::size_t i = 0; i < x.size(); ++i)
    if (mask[i]) add(x[i], y[i]);
}

double Density2D::mass_in_window() const {
  double s = 0;
  for (double m : mass_) s += m;
  return s;
}

std::vector<double> Density2D::probability() const {
  const double s = mass_in_window();
  std::vector<double> p(mass_.size(), 0.0);
  if (s > 0)
    for (std::size_t k = 0; k < p.size(); ++k) p[k] = mass_[k] / s;
  return p;
}

std::vector<double> Density2D::density() const {
  std::vector<double> p = probability();
  for (double& v : p) v /= cell_area();
  return p;
}

}  // namespace gx::ana
