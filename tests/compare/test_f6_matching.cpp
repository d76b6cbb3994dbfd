#include <gtest/gtest.h>

#include <cmath>

#include "gx/cmp/f6_matching.hpp"
#include "gx/errors.hpp"

using namespace gx::cmp;

TEST(F6Matching, MonotoneLinearInterpolation) {
  std::vector<double> t, f;
  for (int k = 0; k < 10; ++k) {
    t.push_back(0.5 * k);
    f.push_back(0.1 + 0.01 * k);
  }
  MatchOptions o;
  o.frequency = 50.0;
  F6Matcher m(o);
  m.compute(t, f, 0.153);
  const auto& r = m.result();
  ASSERT_EQ(r.crossings.size(), 1u);
  const Crossing& c = r.crossings[0];
  EXPECT_EQ(c.frame_before, 5u);
  EXPECT_EQ(c.frame_after, 6u);
  EXPECT_NEAR(c.fraction, 0.3, 1e-12);
  EXPECT_NEAR(c.time, 2.65, 1e-12);       // 2.5 + 0.3 * 0.5
  EXPECT_NEAR(c.periods, 132.5, 1e-9);    // 2.65 s * 50 Hz
  EXPECT_EQ(c.nearest_frame, 5u);
  EXPECT_NEAR(c.f6_offset, -0.003, 1e-12);
  EXPECT_TRUE(c.rising);
  EXPECT_FALSE(r.outside);
  ASSERT_EQ(r.picked.size(), 1u);
}

TEST(F6Matching, PickRules) {
  const std::vector<double> t{0, 1, 2, 3, 4};
  const std::vector<double> f{0.1, 0.3, 0.2, 0.27, 0.4};
  const double target = 0.26;
  MatchOptions o;
  o.pick = Pick::first;
  F6Matcher first(o);
  first.compute(t, f, target);
  ASSERT_EQ(first.result().crossings.size(), 3u);  // up 0-1, down 1-2, up 2-3
  EXPECT_EQ(first.result().picked, std::vector<std::size_t>{0});
  EXPECT_NEAR(first.result().crossings[0].time, 0.8, 1e-12);  // (0.26-0.1)/0.2
  EXPECT_NEAR(first.result().crossings[1].time, 1.4, 1e-12);  // 1 + 0.04/0.1
  EXPECT_FALSE(first.result().crossings[1].rising);
  EXPECT_NEAR(first.result().crossings[2].time, 2 + 0.06 / 0.07, 1e-12);
  o.pick = Pick::nearest;
  F6Matcher nearest(o);
  nearest.compute(t, f, target);
  EXPECT_EQ(nearest.result().picked, std::vector<std::size_t>{2});  // frame 3, |0.27-0.26| = 0.01
  EXPECT_EQ(nearest.result().crossings[2].nearest_frame, 3u);
  o.pick = Pick::all;
  F6Matcher all(o);
  all.compute(t, f, target);
  EXPECT_EQ(all.result().picked.size(), 3u);
  EXPECT_TRUE(std::isnan(all.result().crossings[0].periods));  // no frequency
}

TEST(F6Matching, ExactHitIsOneCrossing) {
  F6Matcher m;
  m.compute({0, 1, 2}, {0.1, 0.2, 0.3}, 0.2);
  ASSERT_EQ(m.result().crossings.size(), 1u);
  EXPECT_EQ(m.result().crossings[0].nearest_frame, 1u);
  EXPECT_EQ(m.result().crossings[0].time, 1.0);
  EXPECT_EQ(m.result().crossings[0].f6_offset, 0.0);
}

TEST(F6Matching, OutsideRange) {
  F6Matcher m;
  m.compute({0, 1, 2}, {0.1, 0.3, 0.2}, 0.5);
  EXPECT_TRUE(m.result().outside);
  EXPECT_TRUE(m.result().picked.empty());
  EXPECT_EQ(m.result().closest_frame, 1u);
  EXPECT_DOUBLE_EQ(m.result().f6_max, 0.3);
  EXPECT_THROW(m.require_inside("F6"), gx::NoMatchError);
  F6Matcher in;
  in.compute({0, 1}, {0.1, 0.3}, 0.2);
  EXPECT_NO_THROW(in.require_inside("F6"));
}

TEST(F6Matching, BadInput) {
  F6Matcher m;
  EXPECT_THROW(m.compute({}, {}, 0.2), gx::Error);
  EXPECT_THROW(m.compute({0, 1}, {0.1}, 0.2), gx::Error);
  EXPECT_THROW(m.compute({0, 1}, {0.1, NAN}, 0.2), gx::Error);
  EXPECT_THROW(m.compute({1, 0}, {0.1, 0.2}, 0.2), gx::Error);
  EXPECT_THROW(parse_pick("last"), gx::UsageError);
}
