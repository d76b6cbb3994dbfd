// The Fig. 2 phase rule (phase_rule.hpp) on constructed F6 series with known phases.
#include <gtest/gtest.h>

#include <cmath>

#include "gx/errors.hpp"
#include "gx/study/phase_rule.hpp"

using namespace gx::study;

namespace {
std::vector<int> stages(std::size_t n) {  // settled, vibrating..., relaxed
  std::vector<int> s(n, 1);
  s.front() = 0;
  s.back() = 2;
  return s;
}
}  // namespace

TEST(PhaseRule, BothLayersTogetherIsDualMode) {
  const std::vector<double> c = {0.1, 0.2, 0.3, 0.35, 0.4, 0.4}, b = {0.1, 0.18, 0.27, 0.33, 0.36, 0.37};
  for (int p : classify_phases(c, b, stages(c.size()))) EXPECT_EQ(p, kPhaseDual);
}

TEST(PhaseRule, ContrastMakesSingleModeWithItsLeader) {
  // The cylindrical layer pulls ahead by 0.2 from the fourth frame on.
  const std::vector<double> c = {0.1, 0.2, 0.3, 0.45, 0.55, 0.6, 0.6, 0.6}, b = {0.1, 0.15, 0.2, 0.25, 0.3, 0.32, 0.33, 0.33};
  std::vector<int> lead;
  const auto p = classify_phases(c, b, stages(c.size()), {}, &lead);
  EXPECT_EQ(p[0], kPhaseDual);  // the settled state
  EXPECT_EQ(p[1], kPhaseDual);
  EXPECT_EQ(p[5], kPhaseSingle);
  EXPECT_EQ(lead[5], +1);
  EXPECT_EQ(p[7], p[6]);  // the relaxed frame keeps the last phase
}

TEST(PhaseRule, AFallingLayerBelowTheOtherIsSoleMode) {
  // The bottom layer orders first, then is wiped out while the cylindrical one keeps ordering.
  const std::vector<double> c = {0.1, 0.2, 0.3, 0.4, 0.5, 0.55, 0.6, 0.6, 0.6};
  const std::vector<double> b = {0.1, 0.3, 0.4, 0.4, 0.3, 0.2, 0.15, 0.12, 0.12};
  std::vector<int> lead;
  const auto p = classify_phases(c, b, stages(c.size()), {}, &lead);
  EXPECT_EQ(p[6], kPhaseSole);
  EXPECT_EQ(lead[6], +1);  // the cylindrical mode dictates
  // A layer that is only behind (never fell from a peak) is single-mode, not sole-mode.
  const std::vector<double> b2 = {0.1, 0.12, 0.14, 0.16, 0.18, 0.2, 0.2, 0.2, 0.2};
  const auto p2 = classify_phases(c, b2, stages(c.size()));
  EXPECT_EQ(p2[6], kPhaseSingle);
}

TEST(PhaseRule, SmoothingIgnoresOneFrameSpikes) {
  const std::vector<double> c = {0.2, 0.2, 0.2, 0.6, 0.2, 0.2, 0.2}, b = {0.2, 0.2, 0.2, 0.2, 0.2, 0.2, 0.2};
  const auto p = classify_phases(c, b, stages(c.size()));
  EXPECT_EQ(p[3], kPhaseSingle);  // (0.2 + 0.6 + 0.2) / 3 = 0.333: contrast 0.133
  EXPECT_EQ(p[1], kPhaseDual);    // the spike is outside frame 1's window
  PhaseRule wide;
  wide.smooth = 5;  // (0.2 * 4 + 0.6) / 5 = 0.28: below the contrast
  EXPECT_EQ(classify_phases(c, b, stages(c.size()), wide)[3], kPhaseDual);
}

TEST(PhaseRule, EmptyLayerIsDualAndSizesMustAgree) {
  const std::vector<double> c = {NAN, NAN, NAN}, b = {0.1, 0.5, 0.5};
  for (int p : classify_phases(c, b, stages(3))) EXPECT_EQ(p, kPhaseDual);
  EXPECT_THROW(classify_phases({0.1}, {0.1, 0.2}, {1, 1}), gx::Error);
}
