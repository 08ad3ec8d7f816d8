#include "render/plot/ticks.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

namespace recoil::plot {
namespace {

// Every tick label is short, has no float noise and is never "-0".
void expect_clean(const Ticks& t) {
  ASSERT_EQ(t.values.size(), t.labels.size());
  ASSERT_GE(t.values.size(), 2u);
  for (const auto& l : t.labels) {
    EXPECT_LE(l.size(), 8u) << l;
    EXPECT_EQ(l.find("000000"), std::string::npos) << l;
    EXPECT_EQ(l.find("999999"), std::string::npos) << l;
    EXPECT_FALSE(l[0] == '-' && l.find_first_not_of("0.", 1) == std::string::npos) << l;
  }
  for (double v : t.values) {
    EXPECT_GE(v, t.lo - 1e-9 * t.step);
    EXPECT_LE(v, t.hi + 1e-9 * t.step);
  }
}

TEST(Ticks, UseOneTwoFiveStepsAndCoverTheRange) {
  const Ticks t = make_ticks(0.0, 9.3, 5);
  EXPECT_DOUBLE_EQ(t.step, 2.0);
  EXPECT_DOUBLE_EQ(t.lo, 0.0);
  EXPECT_DOUBLE_EQ(t.hi, 10.0);
  EXPECT_EQ(t.labels, (std::vector<std::string>{"0", "2", "4", "6", "8", "10"}));
}

TEST(Ticks, HaveNoFloatNoiseInTenthSteps) {
  const Ticks t = make_ticks(0.0, 1.0, 10);
  EXPECT_DOUBLE_EQ(t.step, 0.1);
  EXPECT_EQ(t.labels[3], "0.3");  // not 0.30000000000000004
  EXPECT_DOUBLE_EQ(t.values[3], 0.3);
  expect_clean(t);
}

TEST(Ticks, CrossingZeroHaveAPlainZeroNotMinusZero) {
  const Ticks t = make_ticks(-0.7, 0.45, 5);
  EXPECT_DOUBLE_EQ(t.step, 0.2);
  EXPECT_EQ(t.labels, (std::vector<std::string>{"-0.8", "-0.6", "-0.4", "-0.2", "0.0", "0.2", "0.4", "0.6"}));
  expect_clean(t);
}

TEST(Ticks, ForNegativeRangesAreOrdered) {
  const Ticks t = make_ticks(-310.0, -12.0, 5);
  EXPECT_DOUBLE_EQ(t.step, 50.0);
  EXPECT_EQ(t.labels.front(), "-350");
  EXPECT_EQ(t.labels.back(), "0");
  expect_clean(t);
}

TEST(Ticks, ForATinySpanUseScientificLabels) {
  const Ticks t = make_ticks(0.0, 3e-9, 5);
  EXPECT_NEAR(t.step, 5e-10, 1e-24);
  EXPECT_EQ(t.labels.front(), "0");
  EXPECT_EQ(t.labels[1], "5e-10");
  EXPECT_EQ(t.labels[2], "1e-9");
  EXPECT_EQ(t.labels[3], "1.5e-9");
  expect_clean(t);
}

TEST(Ticks, ForAHugeRangeUseScientificLabels) {
  const Ticks t = make_ticks(0.0, 4.2e9, 5);
  EXPECT_DOUBLE_EQ(t.step, 1e9);
  EXPECT_EQ(t.labels.back(), "5e9");
  expect_clean(t);
}

TEST(Ticks, ForAZeroWidthRangeWidenItAroundTheValue) {
  const Ticks t = make_ticks(5.0, 5.0, 5);
  EXPECT_LE(t.lo, 4.5);
  EXPECT_GE(t.hi, 5.5);
  expect_clean(t);
  const Ticks z = make_ticks(0.0, 0.0, 5);
  EXPECT_DOUBLE_EQ(z.lo, -1.0);
  EXPECT_DOUBLE_EQ(z.hi, 1.0);
  expect_clean(z);
}

TEST(Ticks, ForARangeTooNarrowForItsMagnitudeWidenIt) {
  const Ticks t = make_ticks(1000.0, 1000.0 + 1e-12, 5);
  EXPECT_LE(t.lo, 900.0);
  EXPECT_GE(t.hi, 1100.0);
  expect_clean(t);
}

TEST(Ticks, IgnoreNonFiniteEnds) {
  const Ticks both = make_ticks(NAN, NAN, 5);
  EXPECT_DOUBLE_EQ(both.lo, 0.0);
  EXPECT_DOUBLE_EQ(both.hi, 1.0);
  const Ticks one = make_ticks(NAN, 2.0, 5);
  EXPECT_LE(one.lo, 2.0);
  EXPECT_GE(one.hi, 2.0);
  expect_clean(one);
}

TEST(Ticks, WithoutExpandStayInsideTheRange) {
  const Ticks t = make_ticks(0.013, 0.0471, 5, false);
  EXPECT_DOUBLE_EQ(t.lo, 0.013);
  EXPECT_DOUBLE_EQ(t.hi, 0.0471);
  EXPECT_EQ(t.labels.front(), "0.015");
  expect_clean(t);
}

TEST(Extent, IgnoresNaNAndInfinity) {
  Extent e;
  EXPECT_TRUE(e.empty());
  for (double v : std::initializer_list<double>{NAN, 3.0, INFINITY, -1.0, -INFINITY}) e.add(v);
  EXPECT_DOUBLE_EQ(e.lo, -1.0);
  EXPECT_DOUBLE_EQ(e.hi, 3.0);
}

TEST(FormatFixed, NeverWritesMinusZero) {
  EXPECT_EQ(format_fixed(-0.001, 2), "0.00");
  EXPECT_EQ(format_fixed(-0.0, 0), "0");
  EXPECT_EQ(format_fixed(-0.25, 2), "-0.25");
}

}  // namespace
}  // namespace recoil::plot
