#include "gx/seg/qa_images.hpp"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "gx/atomic_file.hpp"
#include "gx/errors.hpp"

namespace gx::seg {
namespace {

// Okabe & Ito (2008) colours, colour-blind safe (BGR): interior bluish green, wall blue, bottom
// orange, wall and bottom reddish purple, cut vermillion; the fitted wall sky blue.
const cv::Scalar kInterior{115, 158, 0}, kWall{178, 114, 0}, kBottom{0, 159, 230}, kWallBottom{167, 121, 204},
    kCut{0, 94, 213}, kFit{233, 180, 86};

cv::Scalar flag_colour(uint32_t f) {
  if (f & kFlagCut) return kCut;
  if ((f & kFlagWall) && (f & kFlagBottom)) return kWallBottom;
  if (f & kFlagWall) return kWall;
  if (f & kFlagBottom) return kBottom;
  return kInterior;
}

// Legend (bottom left) and scale bar (bottom right) of a slice image: `px` image pixels per voxel,
// `vs` the voxel size in `unit`.
void legend_and_scale(cv::Mat& img, double px, double vs, const std::string& unit) {
  const std::pair<const char*, cv::Scalar> items[] = {{"interior", kInterior}, {"wall", kWall}, {"bottom", kBottom},
                                                      {"wall+bottom", kWallBottom}, {"cut", kCut}, {"container fit", kFit}};
  int y = img.rows - 8 - 14 * 5;
  for (const auto& [name, colour] : items) {
    cv::rectangle(img, {4, y - 9}, {112, y + 4}, {0, 0, 0}, cv::FILLED);
    cv::circle(img, {11, y - 3}, 4, colour, 2, cv::LINE_AA);
    cv::putText(img, name, {20, y}, cv::FONT_HERSHEY_SIMPLEX, 0.38, {255, 255, 255}, 1, cv::LINE_AA);
    y += 14;
  }
  // A round length near a fifth of the width: 1, 2 or 5 x 10^k in the volume's unit.
  const double want = img.cols / 5.0 / px * vs;
  const double p10 = std::pow(10.0, std::floor(std::log10(want)));
  const double len = want / p10 >= 5 ? 5 * p10 : (want / p10 >= 2 ? 2 * p10 : p10);
  const int bar = static_cast<int>(std::lround(len / vs * px));
  const int x1 = img.cols - 10, x0 = x1 - bar, yb = img.rows - 12;
  char text[64];
  std::snprintf(text, sizeof text, "%g %s", len, unit.c_str());
  cv::rectangle(img, {x0 - 4, yb - 18}, {x1 + 4, yb + 6}, {0, 0, 0}, cv::FILLED);
  cv::line(img, {x0, yb}, {x1, yb}, {255, 255, 255}, 3);
  cv::putText(img, text, {x0, yb - 6}, cv::FONT_HERSHEY_SIMPLEX, 0.4, {255, 255, 255}, 1, cv::LINE_AA);
}

// axis: 2 = xy slice at z = pos, 1 = xz at y = pos, 0 = yz at x = pos.
cv::Mat slice_image(const Volume& v, int axis, int pos, float lo, float hi, int scale) {
  const int w = axis == 0 ? v.ny : v.nx;
  const int h = axis == 2 ? v.ny : v.nz;
  cv::Mat g(h, w, CV_8UC1);
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c) {
      float x = axis == 2 ? v.at(c, r, pos) : axis == 1 ? v.at(c, pos, r) : v.at(pos, c, r);
      g.at<uint8_t>(r, c) = uint8_t(std::clamp((x - lo) / (hi - lo) * 255.f, 0.f, 255.f));
    }
  cv::Mat big, col;
  cv::resize(g, big, cv::Size(w * scale, h * scale), 0, 0, cv::INTER_NEAREST);
  cv::cvtColor(big, col, cv::COLOR_GRAY2BGR);
  return col;
}

}  // namespace

std::vector<std::string> write_qa_images(const std::string& folder, const Volume& v, const std::vector<Bead>& beads,
                                         const ContainerFit& cf, double vs, const std::string& unit) {
  std::error_code ec;
  std::filesystem::create_directories(folder, ec);
  if (ec) throw Error(folder + ": cannot create the QA folder (" + ec.message() + ")");
  std::vector<float> sample;
  for (std::size_t q = 0; q < v.data.size(); q += std::max<std::size_t>(1, v.data.size() / 200000)) sample.push_back(v.data[q]);
  std::sort(sample.begin(), sample.end());
  const float lo = sample[sample.size() / 200], hi = std::max(lo + 1e-3f, sample[sample.size() - 1 - sample.size() / 200]);
  const int scale = std::max(1, 800 / std::max({v.nx, v.ny, v.nz}));
  std::vector<std::string> written;
  auto save = [&](const std::string& name, const cv::Mat& m) {
    const std::string p = (std::filesystem::path(folder) / name).string();
    // Encoded in memory and written by us: libpng prints its own errors to stderr, and the file
    // appears whole or not at all.
    std::vector<unsigned char> png;
    if (!cv::imencode(".png", m, png)) throw Error(p + ": cannot encode PNG");
    write_whole_file(p, std::string(png.begin(), png.end()));
    written.push_back(p);
  };
  auto draw = [&](cv::Mat& img, int axis, int pos) {
    const double s = scale;
    auto P = [&](double a, double b) { return cv::Point(int(std::lround((a + 0.5) * s)), int(std::lround((b + 0.5) * s))); };
    for (const Bead& b : beads) {
      Vec3 c = b.fit.centre;
      c.z() -= v.z0;
      const double d = axis == 2 ? c.z() - pos : axis == 1 ? c.y() - pos : c.x() - pos;
      if (std::abs(d) >= b.fit.radius) continue;
      const double rr = std::sqrt(b.fit.radius * b.fit.radius - d * d);
      cv::Point p = axis == 2 ? P(c.x(), c.y()) : axis == 1 ? P(c.x(), c.z()) : P(c.y(), c.z());
      cv::circle(img, p, std::max(1, int(std::lround(rr * s))), flag_colour(b.flags), 1, cv::LINE_AA);
      if (std::abs(d) < 0.5) cv::drawMarker(img, p, flag_colour(b.flags), cv::MARKER_CROSS, 5, 1);
    }
    if (axis == 2 && cf.r_inner > 0) {
      const double zf = pos + v.z0;
      const Vec3 a = cf.axis_point + cf.axis_dir * (zf / cf.axis_dir.z());
      cv::circle(img, P(a.x(), a.y()), int(std::lround(cf.r_inner * s)), kFit, 1, cv::LINE_AA);
    }
    if (axis != 2) cv::flip(img, img, 0);  // vertical sections: z (the container axis) points up
    char label[128];
    std::snprintf(label, sizeof label, "%s=%d  voxel %.4g %s", axis == 2 ? "z" : axis == 1 ? "y" : "x", axis == 2 ? pos + v.z0 : pos, vs, unit.c_str());
    cv::putText(img, label, {5, 15}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {0, 255, 255}, 1, cv::LINE_AA);
    legend_and_scale(img, s, vs, unit);
  };
  const int zs[5] = {v.nz / 2, v.nz / 8, v.nz / 4, 3 * v.nz / 4, 7 * v.nz / 8};
  for (int z : zs) {
    cv::Mat img = slice_image(v, 2, z, lo, hi, scale);
    draw(img, 2, z);
    char name[64];
    std::snprintf(name, sizeof name, "xy_z%04d.png", z + v.z0);
    save(name, img);
  }
  {
    cv::Mat img = slice_image(v, 1, v.ny / 2, lo, hi, scale);
    draw(img, 1, v.ny / 2);
    save("xz_central.png", img);
  }
  {
    cv::Mat img = slice_image(v, 0, v.nx / 2, lo, hi, scale);
    draw(img, 0, v.nx / 2);
    save("yz_central.png", img);
  }
  // Diameter histogram.
  std::vector<double> d;
  for (const Bead& b : beads) if (!(b.flags & kFlagCut)) d.push_back(2 * b.fit.radius * vs);
  if (d.empty()) for (const Bead& b : beads) d.push_back(2 * b.fit.radius * vs);
  if (!d.empty()) {
    std::sort(d.begin(), d.end());
    const double a = d.front(), bmax = std::max(d.back(), a * 1.0001 + 1e-9);
    const int nb = 40, W = 640, H = 360, m = 40;
    std::vector<int> h(nb, 0);
    for (double x : d) h[std::clamp(int((x - a) / (bmax - a) * nb), 0, nb - 1)]++;
    const int hm = *std::max_element(h.begin(), h.end());
    cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
    for (int i = 0; i < nb; ++i) {
      const int x0 = m + i * (W - 2 * m) / nb, x1 = m + (i + 1) * (W - 2 * m) / nb - 1;
      const int y = H - m - int(double(h[i]) / hm * (H - 2 * m));
      cv::rectangle(img, {x0, y}, {x1, H - m}, {180, 120, 40}, cv::FILLED);
    }
    cv::line(img, {m, H - m}, {W - m, H - m}, {0, 0, 0});
    char t[160];
    std::snprintf(t, sizeof t, "diameter (%s): %zu beads, median %.4g, range %.4g - %.4g", unit.c_str(), d.size(), d[d.size() / 2], a, bmax);
    cv::putText(img, t, {m, 25}, cv::FONT_HERSHEY_SIMPLEX, 0.5, {0, 0, 0}, 1, cv::LINE_AA);
    std::snprintf(t, sizeof t, "%.4g", a);
    cv::putText(img, t, {m, H - m + 18}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {0, 0, 0}, 1, cv::LINE_AA);
    std::snprintf(t, sizeof t, "%.4g", bmax);
    cv::putText(img, t, {W - m - 40, H - m + 18}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {0, 0, 0}, 1, cv::LINE_AA);
    save("diameter_histogram.png", img);
  }
  return written;
}

}  // namespace gx::seg
