// Voronoi cells bounded by the container (analysis/gx/ana/voronoi.hpp).
// Oracles: analytic lattice cells (simple cubic a^3, FCC rhombic dodecahedron a^3/4 with
// phi = pi/(3 sqrt 2)), the exact tiling identity (cell volumes sum to the container volume),
// a brute-force clip of every cell against ALL other points (and all periodic images / all wall
// planes), and a Monte-Carlo nearest-centre estimate that shares no code with the clipper.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <cstdio>
#include <random>
#include <set>

#include "gx/ana/voronoi.hpp"
#include "gx/errors.hpp"

using gx::Container;
using gx::Vec3;
using gx::Vec3List;
using gx::ana::CellStatus;
using gx::ana::ConvexCell;
using gx::ana::VoronoiCells;
using gx::ana::VoronoiOptions;

namespace {
constexpr double kPi = 3.14159265358979323846;
const std::array<int64_t, 6> kLabels{-5, -5, -5, -5, -5, -5};

Vec3List fcc(int n, double a) {
  Vec3List p;
  const Vec3 basis[4] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k)
        for (const auto& b : basis) p.push_back(a * (Vec3(i, j, k) + b));
  return p;
}

// Random points with a minimum separation (a dilute "packing") in [lo, hi].
Vec3List random_points(std::size_t n, const Vec3& lo, const Vec3& hi, double min_sep, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  Vec3List p;
  int tries = 0;
  while (p.size() < n && tries < 20000) {
    ++tries;
    Vec3 x(lo.x() + u(rng) * (hi.x() - lo.x()), lo.y() + u(rng) * (hi.y() - lo.y()),
           lo.z() + u(rng) * (hi.z() - lo.z()));
    bool ok = true;
    for (const auto& q : p)
      if ((q - x).norm() < min_sep) {
        ok = false;
        break;
      }
    if (ok) p.push_back(x);
  }
  return p;
}

// Brute force: clip the box cell of i by the bisector of every other point (and images).
double brute_cell(const Vec3List& p, std::size_t i, const Vec3& lo, const Vec3& hi, std::array<bool, 3> per) {
  ConvexCell c;
  Vec3 l = lo - p[i], h = hi - p[i];
  const Vec3 e = hi - lo;
  for (int a = 0; a < 3; ++a)
    if (per[a]) {
      l[a] = -e[a];
      h[a] = e[a];
    }
  c.init_box(l, h, kLabels, 1e-12);
  for (int ix = -1; ix <= 1; ++ix)
    for (int iy = -1; iy <= 1; ++iy)
      for (int iz = -1; iz <= 1; ++iz) {
        const int im[3] = {ix, iy, iz};
        bool skip = false;
        Vec3 s = Vec3::Zero();
        for (int a = 0; a < 3; ++a) {
          if (!per[a] && im[a] != 0) skip = true;
          s[a] = im[a] * e[a];
        }
        if (skip) continue;
        for (std::size_t j = 0; j < p.size(); ++j) {
          if (j == i && s.isZero()) continue;
          const Vec3 d = p[j] + s - p[i];
          c.clip(d, 0.5 * d.squaredNorm(), static_cast<int64_t>(j));
        }
      }
  EXPECT_FALSE(c.failed());
  return c.volume();
}
}  // namespace

TEST(ConvexCell, CubeCutsAndDegeneratePlanes) {
  ConvexCell c;
  c.init_box(Vec3(-1, -1, -1), Vec3(1, 1, 1), kLabels, 1e-12);
  EXPECT_NEAR(c.volume(), 8.0, 1e-14);
  // A plane through two opposite edges (coincident with 4 vertices): half the cube.
  EXPECT_TRUE(c.clip(Vec3(1, 1, 0), 0.0, 1));
  EXPECT_NEAR(c.volume(), 4.0, 1e-14);
  EXPECT_EQ(c.num_faces(), 5);  // the two touched cube faces became triangles... 4 kept + new
  // A plane touching only a vertex does not cut.
  EXPECT_FALSE(c.clip(Vec3(-1, -1, -1), 3.0, 2));
  // Corner cut through three vertices (x + y + z <= 1 against the remaining prism).
  ConvexCell d;
  d.init_box(Vec3(0, 0, 0), Vec3(1, 1, 1), kLabels, 1e-12);
  EXPECT_TRUE(d.clip(Vec3(1, 1, 1), 1.0, 3));
  EXPECT_NEAR(d.volume(), 1.0 / 6.0, 1e-15);  // the tetrahedron
  EXPECT_EQ(d.num_faces(), 4);
  // Empty result when the reference point is cut away.
  ConvexCell e;
  e.init_box(Vec3(-1, -1, -1), Vec3(1, 1, 1), kLabels, 1e-12);
  e.clip(Vec3(1, 0, 0), -2.0, 4);
  EXPECT_TRUE(e.empty());
}

TEST(Voronoi, SimpleCubicCellsAreCubes) {
  const double a = 1.3;
  Vec3List p;
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 5; ++j)
      for (int k = 0; k < 5; ++k) p.push_back(a * Vec3(i + 0.5, j + 0.5, k + 0.5));
  std::vector<double> r(p.size(), 0.5);
  for (auto per : {std::array<bool, 3>{true, true, true}, std::array<bool, 3>{false, false, false}}) {
    VoronoiCells v;
    v.compute(p, r, Container::make_box(Vec3::Zero(), Vec3::Constant(5 * a), per));
    for (std::size_t i = 0; i < p.size(); ++i) {
      ASSERT_EQ(v.status()[i], CellStatus::ok);
      EXPECT_NEAR(v.volume()[i], a * a * a, 1e-12 * a * a * a);
      EXPECT_EQ(v.num_faces()[i], per[0] ? 6 : v.num_faces()[i]);
    }
  }
}

TEST(Voronoi, FccBulkPackingFraction) {
  // Perfect FCC in a periodic box, spheres touching: every cell is the rhombic dodecahedron
  // a^3/4 and phi = pi / (3 sqrt 2) = 0.74048 (exact to rounding: tolerance 1e-10).
  const double a = 2.0;
  const int n = 4;
  Vec3List p = fcc(n, a);
  // Shift off the box faces so wrapping is exercised.
  for (auto& x : p) x += Vec3(0.1, 0.2, 0.3);
  std::vector<double> r(p.size(), a / (2 * std::sqrt(2.0)));
  VoronoiOptions opt;
  opt.store_neighbours = true;
  VoronoiCells v(opt);
  v.compute(p, r, Container::make_box(Vec3::Zero(), Vec3::Constant(n * a), {true, true, true}));
  const double phi_fcc = kPi / (3 * std::sqrt(2.0));
  double sum = 0;
  const double face_area = std::sqrt(2.0) * a * a / 8.0;  // rhombus of the dodecahedron
  for (std::size_t i = 0; i < p.size(); ++i) {
    ASSERT_EQ(v.status()[i], CellStatus::ok);
    EXPECT_NEAR(v.packing_fraction()[i], phi_fcc, 1e-10);
    EXPECT_NEAR(v.volume()[i], a * a * a / 4, 1e-12);
    EXPECT_EQ(v.num_faces()[i], 12);
    ASSERT_EQ(v.neighbour_offsets()[i + 1] - v.neighbour_offsets()[i], 12);
    for (int64_t k = v.neighbour_offsets()[i]; k < v.neighbour_offsets()[i + 1]; ++k) {
      EXPECT_GE(v.neighbour_labels()[k], 0);
      EXPECT_NEAR(v.face_areas()[k], face_area, 1e-12);
    }
    sum += v.volume()[i];
  }
  EXPECT_NEAR(sum / std::pow(n * a, 3), 1.0, 1e-12);
  std::printf("FCC: %zu of %zu cells redone by the face-list clipper\n", v.robust_fallbacks(), p.size());
}

TEST(Voronoi, RandomBoxMatchesBruteForceAndTiles) {
  const Vec3 lo(0, 0, 0), hi(5, 4, 6);
  Vec3List p = random_points(220, lo, hi, 0.45, 7);
  ASSERT_GE(p.size(), 200u);
  std::vector<double> r(p.size(), 0.2);
  for (auto per : {std::array<bool, 3>{false, false, false}, std::array<bool, 3>{true, false, true},
                   std::array<bool, 3>{true, true, true}})
  for (bool face_clipper : {false, true}) {
    VoronoiOptions opt;
    opt.store_neighbours = true;
    opt.face_clipper = face_clipper;  // both clippers against the brute force
    VoronoiCells v(opt);
    v.compute(p, r, Container::make_box(lo, hi, per));
    double sum = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      ASSERT_EQ(v.status()[i], CellStatus::ok) << i;
      const double vb = brute_cell(p, i, lo, hi, per);
      EXPECT_NEAR(v.volume()[i], vb, 1e-10 * vb) << i;
      sum += v.volume()[i];
    }
    EXPECT_NEAR(sum / (5.0 * 4.0 * 6.0), 1.0, 1e-10);
    EXPECT_EQ(v.robust_fallbacks(), 0u);  // generic points: the fast clipper never gives up
    // Face neighbours are mutual (non-periodic case: no image ambiguity).
    if (!per[0]) {
      std::set<std::pair<int64_t, int64_t>> faces;
      for (std::size_t i = 0; i < p.size(); ++i)
        for (int64_t k = v.neighbour_offsets()[i]; k < v.neighbour_offsets()[i + 1]; ++k)
          if (v.neighbour_labels()[k] >= 0) faces.insert({static_cast<int64_t>(i), v.neighbour_labels()[k]});
      for (const auto& f : faces) EXPECT_TRUE(faces.count({f.second, f.first})) << f.first << " " << f.second;
    }
  }
}

TEST(Voronoi, RandomBoxMatchesMonteCarlo) {
  // Independent of the clipper: the volume of cell i is the box volume times the fraction of
  // uniform samples whose nearest centre is i. 4e5 samples; per-cell bound 5 binomial sigmas.
  const Vec3 lo(0, 0, 0), hi(3, 3, 3);
  Vec3List p = random_points(60, lo, hi, 0.4, 11);
  std::vector<double> r(p.size(), 0.1);
  VoronoiCells v;
  v.compute(p, r, Container::make_box(lo, hi, {false, false, false}));
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0, 3);
  const int m = 400000;
  std::vector<int> hits(p.size(), 0);
  for (int s = 0; s < m; ++s) {
    const Vec3 x(u(rng), u(rng), u(rng));
    std::size_t best = 0;
    double bd = 1e300;
    for (std::size_t j = 0; j < p.size(); ++j) {
      const double d = (p[j] - x).squaredNorm();
      if (d < bd) {
        bd = d;
        best = j;
      }
    }
    ++hits[best];
  }
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double frac = v.volume()[i] / 27.0;
    const double sigma = std::sqrt(frac * (1 - frac) / m);
    EXPECT_NEAR(static_cast<double>(hits[i]) / m, frac, 5 * sigma + 1e-12) << i;
  }
}

TEST(Voronoi, CylinderTilesTangentPolygonAndMatchesBruteForce) {
  const double R = 3.0, H = 4.0;
  Vec3List cand = random_points(2000, Vec3(-R, -R, 0.3), Vec3(R, R, H - 0.3), 0.6, 5);
  Vec3List p;
  for (const auto& x : cand)
    if (std::hypot(x.x(), x.y()) < R - 0.3) p.push_back(x);
  ASSERT_GE(p.size(), 150u);
  std::vector<double> r(p.size(), 0.3);
  Container c = Container::make_cylinder(R);
  c.cylinder.lid_z = H;
  VoronoiCells v;
  v.compute(p, r, c);
  {
    VoronoiOptions fo;
    fo.face_clipper = true;
    VoronoiCells vf(fo);
    vf.compute(p, r, c);
    for (std::size_t i = 0; i < p.size(); ++i) EXPECT_NEAR(vf.volume()[i], v.volume()[i], 1e-10 * v.volume()[i]);
  }
  const int nseg = v.cylinder_segments();
  ASSERT_GT(nseg, 0);
  ASSERT_EQ(nseg % 1024, 0);
  // The polygon's gap to the circle must respect the option: R (1/cos(pi/N) - 1) <= 1e-6 d.
  EXPECT_LE(R * (1 / std::cos(kPi / nseg) - 1), 1e-6 * 0.6 * (1 + 1e-9));
  double sum = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    ASSERT_EQ(v.status()[i], CellStatus::ok);
    sum += v.volume()[i];
  }
  const double poly = nseg * R * R * std::tan(kPi / nseg) * H;
  EXPECT_NEAR(sum / poly, 1.0, 1e-10);
  // Against the true cylinder: the documented excess pi^2 / (3 N^2).
  const double cyl = kPi * R * R * H;
  EXPECT_NEAR(sum / cyl - 1.0, kPi * kPi / (3.0 * nseg * nseg), 1e-10);
  EXPECT_LT(sum / cyl - 1.0, 1e-6);
  std::printf("cylinder: %zu of %zu cells redone by the face-list clipper\n", v.robust_fallbacks(), p.size());
  // Brute force for some cells: all other points, the plates, and every tangent plane.
  for (std::size_t i = 0; i < p.size(); i += 7) {
    ConvexCell cell;
    cell.init_box(Vec3(-R, -R, 0) - p[i], Vec3(R, R, H) - p[i], kLabels, 1e-12);
    for (std::size_t j = 0; j < p.size(); ++j)
      if (j != i) {
        const Vec3 d = p[j] - p[i];
        cell.clip(d, 0.5 * d.squaredNorm(), static_cast<int64_t>(j));
      }
    for (int k = 0; k < nseg; ++k) {
      const Vec3 nrm(std::cos(2 * kPi * k / nseg), std::sin(2 * kPi * k / nseg), 0);
      const double h = R - nrm.dot(p[i]);
      if (cell.cuts(nrm, h)) cell.clip(nrm, h, -4);
    }
    EXPECT_NEAR(v.volume()[i], cell.volume(), 1e-10 * cell.volume()) << i;
  }
}

TEST(Voronoi, EstimatedTopAndOutsideParticles) {
  const double R = 2.5;
  Vec3List cand = random_points(600, Vec3(-R, -R, 0.3), Vec3(R, R, 3.0), 0.6, 9);
  Vec3List p;
  for (const auto& x : cand)
    if (std::hypot(x.x(), x.y()) < R - 0.3) p.push_back(x);
  std::vector<double> r(p.size(), 0.3);
  p.push_back(Vec3(R + 0.1, 0, 1.0));  // centre outside the wall
  r.push_back(0.3);
  VoronoiCells v;
  v.compute(p, r, Container::make_cylinder(R));
  double top = 0;
  for (std::size_t i = 0; i < p.size(); ++i) top = std::max(top, p[i].z() + r[i]);
  EXPECT_DOUBLE_EQ(v.top_plane_z(), top);
  EXPECT_EQ(v.status().back(), CellStatus::failed);
  EXPECT_TRUE(std::isnan(v.volume().back()));
  std::size_t n_est = 0;
  for (std::size_t i = 0; i + 1 < p.size(); ++i) {
    ASSERT_NE(v.status()[i], CellStatus::failed);
    ASSERT_NE(v.status()[i], CellStatus::cut_unknown);
    if (v.status()[i] == CellStatus::estimated_boundary) {
      ++n_est;
      EXPECT_GT(p[i].z(), 1.0);  // only top cells touch the estimated surface
    }
    EXPECT_TRUE(std::isfinite(v.volume()[i]));
  }
  EXPECT_GT(n_est, 5u);
  EXPECT_EQ(v.count(CellStatus::failed), 1u);
}

TEST(Voronoi, NoContainerMarksOpenCellsInsteadOfInventingVolumes) {
  // FCC block without a container: every hull particle's cell is unbounded -> cut_unknown, NaN.
  // Interior cells (more than one lattice constant inside) are exact dodecahedra.
  const double a = 1.5;
  const int n = 5;
  Vec3List p = fcc(n, a);
  std::vector<double> r(p.size(), a / (2 * std::sqrt(2.0)));
  VoronoiCells v;
  v.compute(p, r, Container{});
  const double hi = (n - 1) * a + 0.5 * a;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec3& x = p[i];
    const bool on_hull = (x.array() < 1e-9).any() || (x.array() > hi - 1e-9).any();
    const bool deep = (x.array() > a - 1e-9).all() && (x.array() < hi - a + 1e-9).all();
    if (on_hull) {
      EXPECT_EQ(v.status()[i], CellStatus::cut_unknown) << i;
      EXPECT_TRUE(std::isnan(v.volume()[i]));
      EXPECT_TRUE(std::isnan(v.packing_fraction()[i]));
    }
    if (deep) {
      ASSERT_EQ(v.status()[i], CellStatus::ok) << i;
      EXPECT_NEAR(v.packing_fraction()[i], kPi / (3 * std::sqrt(2.0)), 1e-10);
    }
    if (v.status()[i] == CellStatus::ok) EXPECT_NEAR(v.volume()[i], a * a * a / 4, 1e-10);
  }
}

TEST(Voronoi, BadInput) {
  VoronoiCells v;
  Vec3List p{Vec3(0, 0, 1)};
  EXPECT_THROW(v.compute(p, {0.5, 0.5}, Container::make_cylinder(2.0)), gx::InputError);
  EXPECT_THROW(v.compute(p, {-0.5}, Container::make_cylinder(2.0)), gx::InputError);
  EXPECT_THROW(v.compute(p, {0.5}, Container::make_cylinder(-1.0)), gx::InputError);
  EXPECT_THROW(v.compute(p, {0.5}, Container::make_box(Vec3(0, 0, 0), Vec3(1, 0, 1), {false, false, false})),
               gx::InputError);
  // A single particle in a closed cylinder owns the whole (polygonal) container.
  Container c = Container::make_cylinder(2.0);
  c.cylinder.lid_z = 3.0;
  v.compute(p, {0.5}, c);
  ASSERT_EQ(v.status()[0], CellStatus::ok);
  const int ns = v.cylinder_segments();
  EXPECT_NEAR(v.volume()[0], ns * 4.0 * std::tan(kPi / ns) * 3.0, 1e-10 * v.volume()[0]);
}

TEST(Voronoi, NearDegenerateLatticeStillTiles) {
  // FCC with noise around the snapping tolerance (1e-10 of the block size): vertices of degree 4
  // split into nearly coincident ones. No cell may fail and the tiling identity must hold.
  const double a = std::sqrt(2.0);
  for (double noise : {1e-13, 1e-11, 1e-9}) {
    std::mt19937_64 rng(4);
    std::normal_distribution<double> g(0, 1);
    Vec3List p = fcc(4, a);
    for (auto& x : p) x += Vec3(0.05, 0.05, 0.05) + noise * Vec3(g(rng), g(rng), g(rng));
    std::vector<double> r(p.size(), 0.5);
    VoronoiCells v;
    v.compute(p, r, Container::make_box(Vec3::Zero(), Vec3::Constant(4 * a), {true, true, true}));
    double sum = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      ASSERT_EQ(v.status()[i], CellStatus::ok);
      sum += v.volume()[i];
    }
    EXPECT_NEAR(sum / std::pow(4 * a, 3), 1.0, 1e-10) << noise;
  }
}

namespace {
// Dense random packing (random sequential addition on a grid of trial points, then jitter):
// many cells, quick to build, generic positions.
Vec3List dense_random(const Vec3& lo, const Vec3& hi, double spacing, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-0.35, 0.35);
  Vec3List p;
  for (double z = lo.z() + 0.5 * spacing; z < hi.z(); z += spacing)
    for (double y = lo.y() + 0.5 * spacing; y < hi.y(); y += spacing)
      for (double x = lo.x() + 0.5 * spacing; x < hi.x(); x += spacing)
        p.push_back(Vec3(x + u(rng) * spacing, y + u(rng) * spacing, z + u(rng) * spacing));
  return p;
}
}  // namespace

TEST(Voronoi, FastClipperMatchesFaceClipperOnDenseRandomPackings) {
  // The fast path (FastCell, two-stage candidates) against the face-list ConvexCell by shells
  // (option face_clipper; an independent clipper and neighbour search): volumes to 1e-10
  // relative (both exact up to rounding, ~1e-14 seen), identical face counts, and the tiling
  // identity (sum of cells = box volume, 1e-10 relative). ~2000 cells per geometry.
  const Vec3 lo(0, 0, 0), hi(13, 12, 11);
  const Vec3List p = dense_random(lo, hi, 0.85, 21);
  ASSERT_GT(p.size(), 2000u);
  std::vector<double> r(p.size(), 0.3);
  for (auto per : {std::array<bool, 3>{false, false, false}, std::array<bool, 3>{true, true, true},
                   std::array<bool, 3>{false, true, false}}) {
    const Container c = Container::make_box(lo, hi, per);
    VoronoiCells fast;
    fast.compute(p, r, c);
    VoronoiOptions fo;
    fo.face_clipper = true;
    VoronoiCells ref(fo);
    ref.compute(p, r, c);
    double sum = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      ASSERT_EQ(fast.status()[i], CellStatus::ok) << i;
      ASSERT_EQ(ref.status()[i], CellStatus::ok) << i;
      EXPECT_NEAR(fast.volume()[i], ref.volume()[i], 1e-10 * ref.volume()[i]) << i;
      EXPECT_EQ(fast.num_faces()[i], ref.num_faces()[i]) << i;
      sum += fast.volume()[i];
    }
    EXPECT_NEAR(sum / (13.0 * 12.0 * 11.0), 1.0, 1e-10);
    EXPECT_EQ(fast.robust_fallbacks(), 0u);
  }
  // Cylinder with lid and with an estimated top.
  const double R = 5.5;
  Vec3List q;
  for (const auto& x : dense_random(Vec3(-R, -R, 0), Vec3(R, R, 9), 0.85, 22))
    if (std::hypot(x.x(), x.y()) < R - 0.2 && x.z() > 0.1 && x.z() < 8.9) q.push_back(x);
  std::vector<double> rq(q.size(), 0.3);
  for (bool lid : {true, false}) {
    Container c = Container::make_cylinder(R);
    if (lid) c.cylinder.lid_z = 9.0;
    VoronoiCells fast;
    fast.compute(q, rq, c);
    VoronoiOptions fo;
    fo.face_clipper = true;
    VoronoiCells ref(fo);
    ref.compute(q, rq, c);
    double sum = 0;
    for (std::size_t i = 0; i < q.size(); ++i) {
      ASSERT_EQ(fast.status()[i], ref.status()[i]) << i;
      EXPECT_NEAR(fast.volume()[i], ref.volume()[i], 1e-10 * ref.volume()[i]) << i;
      EXPECT_EQ(fast.num_faces()[i], ref.num_faces()[i]) << i;
      sum += fast.volume()[i];
    }
    const int ns = fast.cylinder_segments();
    const double prism = ns * R * R * std::tan(kPi / ns) * fast.top_plane_z();
    EXPECT_NEAR(sum / prism, 1.0, 1e-10) << lid;
  }
}

TEST(Voronoi, FaceCountsAndStatusDoNotDependOnStoringFaceLists) {
  // Without store_neighbours the fast path takes status and face counts straight from the cell
  // (FastCell::summary); with it, from the face list. Both must agree exactly, and the stored
  // list of a cell has num_faces entries (walls merged per label). Cylinder with an estimated
  // top (estimated_boundary cells, several wall labels) and a periodic box.
  const double R = 3.5;
  Vec3List q;
  for (const auto& x : dense_random(Vec3(-R, -R, 0), Vec3(R, R, 5), 0.85, 31))
    if (std::hypot(x.x(), x.y()) < R - 0.2 && x.z() > 0.1 && x.z() < 4.9) q.push_back(x);
  std::vector<double> rq(q.size(), 0.3);
  Container cyl = Container::make_cylinder(R);
  const Container box = Container::make_box(Vec3(-R, -R, 0), Vec3(R, R, 5), {true, false, true});
  for (const Container& c : {cyl, box}) {
    VoronoiCells plain;
    plain.compute(q, rq, c);
    VoronoiOptions so;
    so.store_neighbours = true;
    VoronoiCells stored(so);
    stored.compute(q, rq, c);
    std::size_t estimated = 0;
    for (std::size_t i = 0; i < q.size(); ++i) {
      ASSERT_EQ(plain.status()[i], stored.status()[i]) << i;
      EXPECT_EQ(plain.num_faces()[i], stored.num_faces()[i]) << i;
      EXPECT_EQ(plain.num_faces()[i], stored.neighbour_offsets()[i + 1] - stored.neighbour_offsets()[i]) << i;
      if (std::isfinite(plain.volume()[i])) EXPECT_EQ(plain.volume()[i], stored.volume()[i]) << i;
      estimated += plain.status()[i] == CellStatus::estimated_boundary ? 1 : 0;
    }
    if (c.kind == Container::Kind::cylinder) EXPECT_GT(estimated, 0u);
    EXPECT_EQ(plain.count(CellStatus::failed), 0u);
  }
}

TEST(Voronoi, SparseRegionsAndIsolatedPointsMatchBruteForce) {
  // A dense slab plus a few isolated points far above it: their cells (and the slab's top
  // cells) reach far beyond the first candidate radius, so the shells of the second stage
  // do the work. Brute force: every bisector.
  const Vec3 lo(0, 0, 0), hi(8, 8, 30);
  Vec3List p = dense_random(lo, Vec3(8, 8, 4), 0.8, 23);
  p.push_back(Vec3(4, 4, 20));
  p.push_back(Vec3(1, 7, 27));
  p.push_back(Vec3(6.5, 0.5, 12));
  std::vector<double> r(p.size(), 0.3);
  for (auto per : {std::array<bool, 3>{false, false, false}, std::array<bool, 3>{true, true, false}}) {
    VoronoiCells v;
    v.compute(p, r, Container::make_box(lo, hi, per));
    double sum = 0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      ASSERT_EQ(v.status()[i], CellStatus::ok) << i;
      sum += v.volume()[i];
      if (i % 5 == 0 || i + 3 >= p.size()) {
        const double vb = brute_cell(p, i, lo, hi, per);
        EXPECT_NEAR(v.volume()[i], vb, 1e-10 * vb) << i;
      }
    }
    EXPECT_NEAR(sum / (8.0 * 8.0 * 30.0), 1.0, 1e-10);
  }
}

TEST(Voronoi, CoincidentParticlesFailOnlyThemselves) {
  // Two particles at one position have no bisector: both cells fail (NaN volume), every other
  // cell is exact. Guards the fast path's handling of d = 0 (the particle itself is in its own
  // candidate list and must be skipped, a coincident one must not). Oracle: brute force.
  const Vec3 lo(0, 0, 0), hi(5, 4, 6);
  Vec3List p = random_points(220, lo, hi, 0.45, 11);
  ASSERT_GE(p.size(), 200u);
  const std::size_t a = 10, b = p.size();
  p.push_back(p[a]);
  std::vector<double> r(p.size(), 0.2);
  for (auto per : {std::array<bool, 3>{false, false, false}, std::array<bool, 3>{true, true, true}}) {
    VoronoiCells v;
    v.compute(p, r, Container::make_box(lo, hi, per));
    EXPECT_EQ(v.status()[a], CellStatus::failed);
    EXPECT_EQ(v.status()[b], CellStatus::failed);
    EXPECT_TRUE(std::isnan(v.volume()[a]) && std::isnan(v.volume()[b]));
    EXPECT_EQ(v.count(CellStatus::failed), 2u);
    EXPECT_EQ(v.robust_fallbacks(), 2u);  // the fast clipper gave up on exactly those two
    for (std::size_t i = 0; i < p.size(); ++i) {
      if (i == a || i == b) continue;
      ASSERT_EQ(v.status()[i], CellStatus::ok) << i;
      if (i % 7 == 0) {
        const double vb = brute_cell(p, i, lo, hi, per);
        EXPECT_NEAR(v.volume()[i], vb, 1e-10 * vb) << i;
      }
    }
  }
}
