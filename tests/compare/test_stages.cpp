// Stages and the matching window (gx/cmp/stages.hpp): windows per stage choice, periods from the
// vibration's start, --vibration-start for dumps, and compare's match restricted to the vibration
// (a trajectory that reaches F6_exp only in its relaxation is no match unless --stage any).
#include <gtest/gtest.h>

#include <cmath>

#include "gx/cmp/compare_run.hpp"
#include "gx/cmp/stages.hpp"
#include "gx/cmp/synthetic.hpp"
#include "gx/errors.hpp"

using namespace gx::cmp;

namespace {

TimeAxis axis_of(std::vector<double> t, std::vector<int64_t> step = {}) {
  TimeAxis a;
  a.t = std::move(t);
  a.step = step.empty() ? std::vector<int64_t>(a.t.size(), 0) : std::move(step);
  return a;
}

StageTimeline build(StageChoice c, const TimeAxis& a, const std::vector<int>& st, double f = 50.0,
                    VibrationStart vs = {}) {
  StageTimelineBuilder b(c, vs, f);
  b.compute(a, st);
  return b.result();
}

}  // namespace

TEST(Stages, WindowsOfADemsimTrajectory) {
  // settled at t = 0.5 s (after 0.5 s of settling), vibrating 4 frames, relaxed 1 frame.
  const TimeAxis a = axis_of({0.5, 0.58, 0.66, 0.74, 0.82, 1.30});
  const std::vector<int> st = {0, 1, 1, 1, 1, 2};
  const StageTimeline v = build(StageChoice::vibrating, a, st);
  EXPECT_EQ(v.source, "file");
  ASSERT_FALSE(v.empty);
  EXPECT_EQ(v.first, 0u);  // the settled frame is period 0 of the vibration
  EXPECT_EQ(v.last, 4u);
  // Periods from the vibration's start (t = 0.5 s), not t * f: 0.82 s is 16 periods, not 41.
  EXPECT_NEAR(v.periods[0], 0.0, 1e-12);
  EXPECT_NEAR(v.periods[4], 16.0, 1e-9);
  EXPECT_NEAR(v.periods[5], 40.0, 1e-9);
  const StageTimeline r = build(StageChoice::relaxed, a, st);
  EXPECT_EQ(r.first, 4u);  // from the last vibrating frame
  EXPECT_EQ(r.last, 5u);
  const StageTimeline any = build(StageChoice::any, a, st);
  EXPECT_EQ(any.first, 0u);
  EXPECT_EQ(any.last, 5u);
  // No relaxed frames: the relaxed window is empty.
  EXPECT_TRUE(build(StageChoice::relaxed, axis_of({0, 1, 2}), {0, 1, 1}).empty);
  // Unknown frequency: no periods.
  EXPECT_TRUE(std::isnan(build(StageChoice::vibrating, a, st, 0.0).periods[3]));
}

TEST(Stages, VibrationStartForDumps) {
  // A dump: steps only (the axis is the step number).
  TimeAxis a = axis_of({0, 1000, 2000, 3000, 4000}, {0, 1000, 2000, 3000, 4000});
  a.is_step = true;
  StageTimelineBuilder none(StageChoice::vibrating, {}, 0.0);
  none.compute(a, {-1, -1, -1, -1, -1});
  EXPECT_EQ(none.result().source, "none");
  EXPECT_EQ(none.result().first, 0u);
  EXPECT_EQ(none.result().last, 4u);
  ASSERT_EQ(none.warnings().size(), 1u);
  EXPECT_NE(none.warnings()[0].find("--vibration-start"), std::string::npos);

  const StageTimeline s = build(StageChoice::vibrating, a, {-1, -1, -1, -1, -1}, 0.0, parse_vibration_start("1500"));
  EXPECT_EQ(s.source, "--vibration-start");
  EXPECT_EQ(s.stage, (std::vector<int>{0, 0, 1, 1, 1}));
  EXPECT_EQ(s.first, 1u);  // the last frame before the start is the settled state
  EXPECT_EQ(s.last, 4u);
  EXPECT_DOUBLE_EQ(s.vibration_start, 1500.0);
  // A time on a step axis is a usage error; with a timestep it is placed.
  EXPECT_THROW(build(StageChoice::vibrating, a, {-1, -1, -1, -1, -1}, 0.0, parse_vibration_start("0.25s")), gx::UsageError);
  TimeAxis timed = axis_of({0.0, 0.1, 0.2, 0.3}, {0, 1000, 2000, 3000});
  const StageTimeline t = build(StageChoice::vibrating, timed, {-1, -1, -1, -1}, 50.0, parse_vibration_start("2000"));
  EXPECT_NEAR(t.vibration_start, 0.2, 1e-12);  // the step placed on the time axis
  EXPECT_NEAR(t.periods[3], 5.0, 1e-9);
}

TEST(Stages, Parsers) {
  EXPECT_EQ(parse_stage_choice("vibrating"), StageChoice::vibrating);
  EXPECT_EQ(parse_stage_choice("relaxed"), StageChoice::relaxed);
  EXPECT_EQ(parse_stage_choice("any"), StageChoice::any);
  EXPECT_THROW(parse_stage_choice("vibrate"), gx::UsageError);
  EXPECT_EQ(parse_vibration_start("120000").kind, VibrationStart::Kind::step);
  EXPECT_EQ(parse_vibration_start("0.25s").kind, VibrationStart::Kind::time);
  EXPECT_DOUBLE_EQ(parse_vibration_start("0.25s").value, 0.25);
  for (const char* bad : {"0.25", "-5", "-1s", "abc", "", "s", "1e3", "nans", "infs"})
    EXPECT_THROW(parse_vibration_start(bad), gx::UsageError) << bad;
}

namespace {

// A synthetic trajectory (F6 rises as the noise falls) labelled like demsim's: frame 0 settled,
// frames 1..7 vibrating, 8..11 relaxed.
gx::Trajectory staged_trajectory(const SyntheticOptions& o) {
  gx::Trajectory t = make_synthetic_trajectory(o);
  for (std::size_t k = 0; k < t.frames.size(); ++k) t.frames[k].observables["stage"] = k == 0 ? 0 : (k <= 7 ? 1 : 2);
  return t;
}

gx::Trajectory one_frame(gx::Packing p) {
  gx::Trajectory t;
  t.frames.push_back(std::move(p));
  return t;
}

SideLoader loaded(gx::Trajectory t, const std::string& name) {
  SideLoader s;
  s.load(std::move(t), name);
  return s;
}

}  // namespace

TEST(Stages, CompareMatchesOnlyWhileVibrating) {
  SyntheticOptions o;
  o.particles = 1000;
  o.frames = 12;
  o.seed = 11;
  CompareOptions co;
  co.bootstrap.replicates = 0;
  co.permutation.permutations = 0;
  co.per_frame_permutations = 0;
  co.best_fit.replicates = 0;
  co.noise_splits = 2;
  SideLoader sim = loaded(staged_trajectory(o), "sim.h5");
  // The experiment is frame 10's state: reached only after the vibration stopped.
  SideLoader exp = loaded(one_frame(make_synthetic_frame(o, 10, synthetic_sigma(o, 10), 4242)), "exp.h5");
  try {
    CompareRun(co).compute(exp, sim);
    FAIL() << "matched in the relaxation";
  } catch (const gx::NoMatchError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("not reached in the vibrating stage"), std::string::npos) << m;
    EXPECT_NE(m.find("closest vibrating frame is frame 7"), std::string::npos) << m;
    EXPECT_NE(m.find("relaxed"), std::string::npos) << m;
    EXPECT_NE(m.find("--stage any"), std::string::npos) << m;
  }
  // --stage any matches in the relaxation and says so first.
  co.stage = StageChoice::any;
  CompareRun any(co);
  any.compute(exp, sim);
  ASSERT_EQ(any.result().matched.size(), 1u);
  EXPECT_GE(any.result().matched[0].frame, 8u);
  ASSERT_FALSE(any.result().warnings.empty());
  EXPECT_NE(any.result().warnings.front().find("relaxed stage, not while vibrating"), std::string::npos);
  // --allow-outside: the closest vibrating frame, with the reason at the top of the warnings.
  co.stage = StageChoice::vibrating;
  co.allow_outside = true;
  CompareRun out(co);
  out.compute(exp, sim);
  ASSERT_EQ(out.result().matched.size(), 1u);
  EXPECT_EQ(out.result().matched[0].frame, 7u);
  EXPECT_EQ(out.result().warnings.front().rfind("NO MATCH: ", 0), 0u);
  // The experiment at frame 4's state matches inside the vibration, near frame 4.
  SideLoader mid = loaded(one_frame(make_synthetic_frame(o, 4, synthetic_sigma(o, 4), 4243)), "mid.h5");
  co.allow_outside = false;
  CompareRun in(co);
  in.compute(mid, sim);
  EXPECT_LE(std::abs(static_cast<long>(in.result().matched[0].frame) - 4), 1);
  EXPECT_EQ(in.result().crossings_outside_stage, 0u);
}
