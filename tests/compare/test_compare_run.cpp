// The comparison end to end in memory: known-answer matching on a synthetic trajectory, stored
// metrics reuse, cut exclusions, outside-range handling, bad input, figures and reports.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "gx/ana/order_analysis.hpp"
#include "gx/cmp/compare_run.hpp"
#include "gx/cmp/figures.hpp"
#include "gx/cmp/report.hpp"
#include "gx/cmp/side_metrics.hpp"
#include "gx/cmp/synthetic.hpp"
#include "gx/errors.hpp"
#include "gx/h5md.hpp"

using namespace gx::cmp;
namespace fs = std::filesystem;

namespace {

SyntheticOptions small_options() {
  SyntheticOptions o;
  o.particles = 1200;
  o.frames = 12;
  o.sigma_first = 0.10;
  o.sigma_last = 0.02;
  o.seed = 7;
  return o;
}

SideLoader load_traj(gx::Trajectory t, const std::string& name) {
  SideLoader s;
  s.load(std::move(t), name);
  return s;
}

gx::Trajectory one_frame(gx::Packing p) {
  gx::Trajectory t;
  t.frames.push_back(std::move(p));
  return t;
}

CompareOptions fast_options() {
  CompareOptions o;
  o.bootstrap.replicates = 20;
  o.permutation.permutations = 20;
  o.per_frame_permutations = 20;
  o.best_fit.replicates = 20;
  o.noise_splits = 6;
  return o;
}

fs::path scratch(const std::string& name) {
  fs::path p = fs::path(GX_BINARY_DIR) / "tests" / "compare_scratch" / name;
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

}  // namespace

TEST(Synthetic, F6RisesAsNoiseFalls) {
  const SyntheticOptions o = small_options();
  SideLoader sim = load_traj(make_synthetic_trajectory(o), "synthetic");
  ASSERT_EQ(sim.frames().size(), o.frames);
  EXPECT_LT(sim.frames().front().F6, 0.5);
  EXPECT_GT(sim.frames().back().F6, 0.9);  // FCC with 2 % noise: F6 near 1 (fixture fcc_noise01: 0.946 at 1 %)
  for (std::size_t k = 2; k < o.frames; ++k) EXPECT_GT(sim.frames()[k].F6, sim.frames()[k - 2].F6);
  EXPECT_FALSE(sim.info().metrics_reused);
  EXPECT_GT(sim.frames().front().F6_cw, -1.0);  // regions are populated (CW ring exists)
  EXPECT_TRUE(std::isfinite(sim.frames().front().F6_bw));
}

TEST(CompareRun, KnownAnswerMatchesTheSourceFrame) {
  const SyntheticOptions o = small_options();
  const std::size_t k = 6;
  // Experiment: frame k's state re-drawn with independent noise of the same sigma.
  SideLoader exp = load_traj(one_frame(make_synthetic_frame(o, k, synthetic_sigma(o, k), 99991)), "exp");
  SideLoader sim = load_traj(make_synthetic_trajectory(o), "sim");
  CompareRun run(fast_options());
  run.compute(exp, sim);
  const CompareResult& r = run.result();
  ASSERT_FALSE(r.match.outside);
  ASSERT_EQ(r.matched.size(), 1u);
  const MatchedState& m = r.matched[0];
  // F6 per frame differs by ~0.02-0.03 between neighbouring frames here, and an independent
  // realisation's F6 scatters by ~0.01 (1200 particles): the match must be frame k or a neighbour.
  EXPECT_LE(std::abs(static_cast<long>(m.frame) - static_cast<long>(k)), 1) << "matched frame " << m.frame;
  EXPECT_LT(std::fabs(m.F6 - r.f6_exp.F6), 0.03);
  // Distances at the noise floor: two independent full-size samples sit at about floor / sqrt(2);
  // allow floor + 3 sd. The first frame (sigma 0.10) must be far above it (the test can fail).
  EXPECT_LT(m.d.w1_s6, r.nf_w1_s6.mean + 3 * r.nf_w1_s6.sd + 0.05);
  EXPECT_LT(m.d.ks_s6, r.nf_ks_s6.mean + 3 * r.nf_ks_s6.sd + 0.02);
  EXPECT_LT(m.d.energy_q6w4, r.nf_energy_q6w4.mean + 3 * r.nf_energy_q6w4.sd + 0.002);
  EXPECT_LT(m.d.js_q6w4, r.nf_js_q6w4.mean + 3 * r.nf_js_q6w4.sd + 0.02);
  EXPECT_GT(r.per_frame.front().w1_s6, 5 * r.nf_w1_s6.mean);
  EXPECT_GT(r.per_frame.front().js_q6w4, 3 * r.nf_js_q6w4.mean);
  // Bootstrap interval: a proper interval. (Near zero a distance's percentile interval need not
  // contain the estimate: resamples with repeated particles are farther apart, so the bootstrap
  // distribution of W1 is shifted up; see report.md's note.)
  EXPECT_LT(m.w1_s6.lo, m.w1_s6.hi);
  EXPECT_GT(m.w1_s6.se, 0.0);
  // Per-frame curve: one entry per frame, minimum near k.
  ASSERT_EQ(r.per_frame.size(), o.frames);
  std::size_t best = 0;
  for (std::size_t f = 1; f < o.frames; ++f)
    if (r.per_frame[f].w1_s6 < r.per_frame[best].w1_s6) best = f;
  EXPECT_LE(std::abs(static_cast<long>(best) - static_cast<long>(k)), 1);
  // Periods from the stored vibration frequency (50 Hz).
  EXPECT_NEAR(m.crossing.periods, m.crossing.time * 50.0, 1e-9);
  // Identical experiment frame: exact zero distances.
  SideLoader same = load_traj(one_frame(make_synthetic_frame(o, k, synthetic_sigma(o, k), o.seed + k)), "exp_same");
  CompareOptions nob = fast_options();
  nob.bootstrap.replicates = 0;
  nob.match.pick = Pick::nearest;
  CompareRun run2(nob);
  run2.compute(same, sim);
  ASSERT_EQ(run2.result().matched.size(), 1u);
  EXPECT_EQ(run2.result().matched[0].frame, k);
  EXPECT_EQ(run2.result().matched[0].d.w1_s6, 0.0);
  EXPECT_EQ(run2.result().matched[0].d.ks_s6, 0.0);
  EXPECT_NEAR(run2.result().matched[0].d.js_q6w4, 0.0, 1e-12);
  EXPECT_NEAR(run2.result().matched[0].d.energy_q6w4, 0.0, 1e-12);
}

TEST(CompareRun, OutsideRangeIsNoMatchUnlessAllowed) {
  SyntheticOptions o = small_options();
  o.frames = 4;
  o.sigma_first = 0.10;
  o.sigma_last = 0.07;  // F6 stays low
  SideLoader sim = load_traj(make_synthetic_trajectory(o), "sim");
  SideLoader exp = load_traj(one_frame(make_synthetic_frame(o, 0, 0.01, 5)), "exp");  // F6 near 1
  CompareRun strict(fast_options());
  EXPECT_THROW(strict.compute(exp, sim), gx::NoMatchError);
  CompareOptions allow = fast_options();
  allow.allow_outside = true;
  CompareRun lax(allow);
  lax.compute(exp, sim);
  ASSERT_EQ(lax.result().matched.size(), 1u);
  EXPECT_TRUE(lax.result().matched[0].outside);
  EXPECT_EQ(lax.result().matched[0].frame, lax.result().match.closest_frame);
  EXPECT_FALSE(lax.result().warnings.empty());
}

TEST(SideLoader, ReusesStoredMetricsAndHonoursCuts) {
  const SyntheticOptions o = small_options();
  gx::Packing p = make_synthetic_frame(o, 8, 0.03, 11);
  gx::ana::OrderAnalysis oa;
  oa.compute(p);
  oa.attach_to(p);
  SideLoader stored = load_traj(one_frame(p), "stored");
  EXPECT_TRUE(stored.info().metrics_reused);
  EXPECT_NEAR(stored.frames()[0].F6, oa.result().F6, 1e-12);
  // Reused values are taken as they are: change one stored f6 and see it.
  gx::Packing q = p;
  q.fields["f6"][0] += 0.5;
  SideLoader changed = load_traj(one_frame(q), "changed");
  EXPECT_NEAR(changed.frames()[0].F6 - stored.frames()[0].F6, 0.5 / p.size(), 1e-12);
  // Cut particles: excluded from the sample, still neighbours (the others' metrics unchanged).
  gx::Packing c = make_synthetic_frame(o, 8, 0.03, 11);
  c.flags.assign(c.size(), 0u);
  double sum = 0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (i % 5 == 0) c.flags[i] |= gx::kFlagCut;
    else sum += oa.result().f6[i], ++n;
  }
  SideLoader cut = load_traj(one_frame(c), "cut");
  EXPECT_FALSE(cut.info().metrics_reused);
  EXPECT_EQ(cut.frames()[0].size(), n);
  EXPECT_NEAR(cut.frames()[0].F6, sum / n, 1e-12);
}

TEST(SideLoader, BadInput) {
  SideLoader s;
  EXPECT_THROW(s.load(gx::Trajectory{}, "empty.h5"), gx::InputError);
  gx::Packing p = make_synthetic_frame(small_options(), 0, 0.05, 1);
  p.position[17].x() = std::nan("");
  EXPECT_THROW(s.load(one_frame(p), "nan.h5"), gx::InputError);
  try {
    s.load(one_frame(p), "nan.h5");
  } catch (const gx::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("nan.h5"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("non-finite"), std::string::npos);
  }
  gx::Packing none;
  none.radius.assign(20, 0.5);
  EXPECT_THROW(s.load(one_frame(none), "nopos.h5"), gx::InputError);
  // Stored metrics with a NaN.
  gx::Packing m = make_synthetic_frame(small_options(), 0, 0.05, 1);
  gx::ana::OrderAnalysis oa;
  oa.compute(m);
  oa.attach_to(m);
  m.fields["s6"][3] = std::nan("");
  EXPECT_THROW(s.load(one_frame(m), "nanmetric.h5"), gx::InputError);
}

TEST(CompareRun, UnitsAndDiameters) {
  SyntheticOptions o = small_options();
  o.frames = 5;
  o.particles = 500;
  SideLoader sim = load_traj(make_synthetic_trajectory(o), "sim");
  // Physical unit on one side, dimensionless on the other: bad input unless --units-d.
  gx::Packing e = make_synthetic_frame(o, 2, synthetic_sigma(o, 2), 3);
  e.length_unit = "mm";
  SideLoader exp = load_traj(one_frame(e), "exp_mm");
  CompareRun run(fast_options());
  EXPECT_THROW(run.compute(exp, sim), gx::InputError);
  CompareOptions ud = fast_options();
  ud.units_d = true;
  CompareRun ok(ud);
  EXPECT_NO_THROW(ok.compute(exp, sim));
  // Same units, diameters 3 % apart: warning, continue (metrics are scale-free).
  SyntheticOptions o2 = o;
  o2.diameter = 1.03;
  SideLoader exp2 = load_traj(one_frame(make_synthetic_frame(o2, 2, synthetic_sigma(o2, 2), 3)), "exp_d");
  CompareRun warn(fast_options());
  warn.compute(exp2, sim);
  bool found = false;
  for (const auto& w : warn.result().warnings) found = found || w.find("diameters differ") != std::string::npos;
  EXPECT_TRUE(found);
  // Diameters a factor 1000 apart in the same unit: mismatched units.
  SyntheticOptions o3 = o;
  o3.diameter = 1e-3;
  SideLoader exp3 = load_traj(one_frame(make_synthetic_frame(o3, 2, synthetic_sigma(o3, 2), 3)), "exp_m");
  CompareRun bad(fast_options());
  EXPECT_THROW(bad.compute(exp3, sim), gx::InputError);
}

TEST(Report, FiguresAndReportsAreWritten) {
  SyntheticOptions o = small_options();
  o.frames = 6;
  const fs::path dir = scratch("report");
  gx::write_h5md((dir / "sim.h5").string(), make_synthetic_trajectory(o));
  SideLoader sim;
  sim.load((dir / "sim.h5").string());  // H5MD round trip through the importer
  ASSERT_EQ(sim.frames().size(), 6u);
  SideLoader exp = load_traj(one_frame(make_synthetic_frame(o, 3, synthetic_sigma(o, 3), 1234)), "exp");
  CompareRun run(fast_options());
  run.compute(exp, sim);
  const fs::path out = dir / "out";
  fs::create_directories(out);
  FigureWriter fw;
  fw.write(run.result(), exp, sim, out.string());
  ReportContext ctx;
  ctx.command_line = "test";
  ctx.created = "2026-01-01T00:00:00Z";
  write_reports(run.result(), fw.figures(), ctx, out.string());
  std::ifstream js(out / "report.json");
  const nlohmann::json j = nlohmann::json::parse(js);
  EXPECT_EQ(j["schema_version"], kReportSchemaVersion);
  EXPECT_EQ(j["per_frame"]["w1_s6"].size(), 6u);
  EXPECT_TRUE(j["matched"][0]["distances"]["w1_s6"].contains("ci_lo"));
  EXPECT_FALSE(j["inputs"]["simulation"]["sha256"].get<std::string>().empty());
  for (const char* name : {"fig1_f6_time", "fig2_s6_hist", "fig3_q6w4_density", "fig5_classes", "fig7_distance_time"}) {
    EXPECT_TRUE(fs::exists(out / (std::string(name) + ".gp"))) << name;
    EXPECT_TRUE(fs::exists(out / (std::string(name) + ".png"))) << name << " not rendered";
    EXPECT_TRUE(fs::exists(out / (std::string(name) + ".pdf"))) << name << " no pdf";
  }
  std::ifstream html(out / "report.html");
  std::stringstream ss;
  ss << html.rdbuf();
  EXPECT_NE(ss.str().find("data:image/png;base64,"), std::string::npos);
  EXPECT_TRUE(fs::exists(out / "report.md"));
}

TEST(Report, Base64) {
  EXPECT_EQ(base64_encode(""), "");
  EXPECT_EQ(base64_encode("f"), "Zg==");
  EXPECT_EQ(base64_encode("fo"), "Zm8=");
  EXPECT_EQ(base64_encode("foo"), "Zm9v");
  EXPECT_EQ(base64_encode("foobar"), "Zm9vYmFy");  // RFC 4648 test vectors
}

TEST(CompareRun, ParsersAndClassFractions) {
  EXPECT_EQ(parse_match_region("core"), MatchRegion::core);
  EXPECT_THROW(parse_match_region("top"), gx::UsageError);
  EXPECT_EQ(parse_palette("cb"), Palette::colour_blind);
  EXPECT_THROW(parse_palette("jet"), gx::UsageError);
  using namespace gx::ana;
  const ClassFractions f = class_fractions({kClassHCP, kClassFCC, kClassFCC, kClassSurfaceHexagon, kClassBCC,
                                            kClassOther, kClassDistortedHCP, kClassRupture});
  EXPECT_DOUBLE_EQ(f[0], 1.0 / 8);  // HCP
  EXPECT_DOUBLE_EQ(f[1], 2.0 / 8);  // FCC
  EXPECT_DOUBLE_EQ(f[2], 1.0 / 8);  // surface hexagon
  EXPECT_DOUBLE_EQ(f[3], 1.0 / 8);  // BCC
  EXPECT_DOUBLE_EQ(f[4], 3.0 / 8);  // other (Fig. 6 classes count as other here)
}

TEST(CompareRun, RegionMatchAndPickAll) {
  SyntheticOptions o = small_options();
  o.particles = 800;
  o.frames = 8;
  SideLoader sim = load_traj(make_synthetic_trajectory(o), "sim");
  SideLoader exp = load_traj(one_frame(make_synthetic_frame(o, 4, synthetic_sigma(o, 4), 4242)), "exp");
  CompareOptions co = fast_options();
  co.bootstrap.replicates = 0;
  co.spatial = false;
  co.match_region = MatchRegion::core;
  co.match.pick = Pick::all;
  co.allow_outside = true;  // the core's F6 may saturate
  CompareRun run(co);
  run.compute(exp, sim);
  const CompareResult& r = run.result();
  EXPECT_EQ(r.region_match.region, MatchRegion::core);
  EXPECT_DOUBLE_EQ(r.region_match.target, exp.frames()[0].F6_core);
  if (!r.match.outside) EXPECT_EQ(r.matched.size(), r.match.crossings.size());
  // Region series really is the core's.
  EXPECT_DOUBLE_EQ(r.F6_core[3], sim.frames()[3].F6_core);
}

TEST(CompareRun, StepsAsTimeAxisForDumps) {
  SyntheticOptions o = small_options();
  o.particles = 600;
  o.frames = 6;
  gx::Trajectory t = make_synthetic_trajectory(o);
  for (auto& f : t.frames) f.time = 0.0;  // a dump: steps only
  SideLoader sim = load_traj(t, "sim.dump");
  SideLoader exp = load_traj(one_frame(make_synthetic_frame(o, 3, synthetic_sigma(o, 3), 77)), "exp");
  CompareOptions co = fast_options();
  co.bootstrap.replicates = 0;
  co.spatial = false;
  co.allow_outside = true;
  CompareRun run(co);
  run.compute(exp, sim);
  EXPECT_EQ(run.result().time_axis, "step");
  EXPECT_DOUBLE_EQ(run.result().time[2], 2000.0);  // step = 1000 * frame in the generator
  EXPECT_EQ(run.result().frequency, 0.0);
  co.timestep = 1e-4;
  CompareRun dt(co);
  dt.compute(exp, sim);
  EXPECT_EQ(dt.result().time_axis, "step * timestep");
  EXPECT_NEAR(dt.result().time[2], 0.2, 1e-12);
}
