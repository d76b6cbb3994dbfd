// Fixed-range histograms and the (W-hat4, Q6) kernel density (analysis/gx/ana/histogram.hpp).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numeric>
#include <random>

#include "gx/ana/histogram.hpp"
#include "gx/errors.hpp"

using gx::ana::Density2D;
using gx::ana::Histogram1D;

TEST(Histogram1D, FixedViewsAndNormalisation) {
  Histogram1D full = Histogram1D::s6_full(), paper = Histogram1D::s6_paper();
  EXPECT_EQ(full.bins(), 48);
  EXPECT_DOUBLE_EQ(full.width(), 0.5);
  EXPECT_DOUBLE_EQ(paper.lo(), 0.0);
  EXPECT_DOUBLE_EQ(paper.hi(), 12.0);
  std::vector<double> v{-3.2, -0.1, 0.0, 0.49, 0.5, 11.99, 12.0, 12.5, std::nan("")};
  full.add(v);
  paper.add(v);
  EXPECT_DOUBLE_EQ(full.total(), 7);
  EXPECT_DOUBLE_EQ(full.overflow(), 1);
  EXPECT_DOUBLE_EQ(full.nan_count(), 1);
  EXPECT_DOUBLE_EQ(paper.underflow(), 2);  // negative S6 is outside the paper's view
  EXPECT_DOUBLE_EQ(paper.total(), 5);
  EXPECT_DOUBLE_EQ(paper.counts()[0], 2);   // 0.0, 0.49
  EXPECT_DOUBLE_EQ(paper.counts()[1], 1);   // 0.5
  EXPECT_DOUBLE_EQ(paper.counts()[23], 2);  // 11.99 and 12.0 (hi goes to the last bin)
  const auto d = paper.density();
  EXPECT_NEAR(std::accumulate(d.begin(), d.end(), 0.0) * paper.width(), 1.0, 1e-15);
  const auto pr = full.probability();
  EXPECT_NEAR(std::accumulate(pr.begin(), pr.end(), 0.0), 1.0, 1e-15);
  Histogram1D phi = Histogram1D::voronoi_phi();
  EXPECT_NEAR(phi.width(), 0.005, 1e-15);
  phi.add({0.7412, 0.7404, 0.3}, {1, 1, 1});
  EXPECT_DOUBLE_EQ(phi.counts()[48], 2);
  EXPECT_DOUBLE_EQ(phi.underflow(), 1);
  EXPECT_THROW(Histogram1D(1, 1, 3), gx::UsageError);
}

TEST(Density2D, IntegratesToOneAndMatchesTheKernel) {
  Density2D k = Density2D::w4_q6();
  EXPECT_EQ(k.nx(), 100);
  EXPECT_EQ(k.ny(), 140);
  EXPECT_NEAR(k.cell_area(), 0.005 * 0.005, 1e-18);
  // One sample far from the window edges: all its mass (to 5 sigma) falls on the grid.
  k.add(-0.159, 0.5745);
  EXPECT_NEAR(k.mass_in_window(), std::pow(std::erf(5 / std::sqrt(2.0)), 2), 1e-6);
  auto d = k.density();
  double s = 0;
  for (double v : d) s += v * k.cell_area();
  EXPECT_NEAR(s, 1.0, 1e-12);
  // Peak cell: the one containing the sample; its density is about the Gaussian peak
  // 1 / (2 pi hx hy) averaged over the cell.
  const int i = static_cast<int>((-0.159 + 0.25) / 0.005), j = static_cast<int>(0.5745 / 0.005);
  const double peak = d[i * 140 + j];
  EXPECT_EQ(std::max_element(d.begin(), d.end()) - d.begin(), i * 140 + j);
  // Exact cell mass of the kernel: product of erf differences over the cell bounds.
  auto cell_mass = [](double mu, double lo, double hi, double h) {
    return 0.5 * (std::erf((hi - mu) / (h * std::sqrt(2.0))) - std::erf((lo - mu) / (h * std::sqrt(2.0))));
  };
  const double mxp = cell_mass(-0.159, -0.25 + i * 0.005, -0.25 + (i + 1) * 0.005, 0.01);
  const double myp = cell_mass(0.5745, j * 0.005, (j + 1) * 0.005, 0.01);
  EXPECT_NEAR(peak, mxp * myp / (k.mass_in_window() * k.cell_area()), 1e-9 * peak);
  EXPECT_NEAR(peak, 1.0 / (2 * M_PI * 1e-4), 0.1 / (2 * M_PI * 1e-4));  // near the Gaussian peak
  // Many samples: mean of the density equals the sample mean (symmetric kernel, far from edges).
  Density2D m = Density2D::w4_q6();
  std::mt19937_64 rng(1);
  std::normal_distribution<double> gx(0.0, 0.03), gy(0.35, 0.05);
  double sx = 0, sy = 0;
  for (int n = 0; n < 2000; ++n) {
    const double x = gx(rng), y = gy(rng);
    m.add(x, y);
    sx += x;
    sy += y;
  }
  const auto dm = m.density();
  double mx = 0, my = 0;
  for (int a = 0; a < m.nx(); ++a)
    for (int b = 0; b < m.ny(); ++b) {
      mx += dm[a * m.ny() + b] * m.cell_area() * m.x_centre(a);
      my += dm[a * m.ny() + b] * m.cell_area() * m.y_centre(b);
    }
  EXPECT_NEAR(mx, sx / 2000, 1e-4);
  EXPECT_NEAR(my, sy / 2000, 1e-4);
  // Non-finite samples are ignored.
  m.add(std::nan(""), 0.3);
  EXPECT_DOUBLE_EQ(m.samples(), 2000);
}
