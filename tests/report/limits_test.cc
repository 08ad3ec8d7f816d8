// Design limits as data: the checks, the status and the JUnit file that CI reads.
#include <gtest/gtest.h>

#include "results/junit.h"
#include "results/limits.h"

using namespace recoil::results;

namespace {

Metrics metrics() {
  Metrics m;
  m.phi_max = 0.1;      // rad
  m.F_h_max = 650.0;    // N
  m.t_battery.reset();  // the slide never came back
  return m;
}

size_t count(const std::string& s, const std::string& what) {
  size_t n = 0;
  for (size_t at = s.find(what); at != std::string::npos; at = s.find(what, at + 1)) ++n;
  return n;
}

}  // namespace

TEST(Limits, AMaxLimitHoldsAtOrBelowItAndAMinLimitAtOrAboveIt) {
  const auto c = check_limits(metrics(), {{"phi_max", 0.1, LimitKind::Max},
                                          {"phi_max", 0.099, LimitKind::Max},
                                          {"F_h_max", 650.0, LimitKind::Min},
                                          {"F_h_max", 651.0, LimitKind::Min}});
  ASSERT_EQ(c.size(), 4u);
  EXPECT_TRUE(c[0].pass);
  EXPECT_FALSE(c[1].pass);
  EXPECT_TRUE(c[2].pass);
  EXPECT_FALSE(c[3].pass);
  EXPECT_EQ(c[0].dim, recoil::units::Dim::Angle);
}

TEST(Limits, AMetricWithoutAValueFailsItsLimit) {
  const auto c = check_limits(metrics(), {{"t_battery", 0.03, LimitKind::Max}});
  ASSERT_EQ(c.size(), 1u);
  EXPECT_FALSE(c[0].value.has_value());
  EXPECT_FALSE(c[0].pass);
}

TEST(Limits, AnUnknownMetricIsRefused) {
  EXPECT_THROW(check_limits(metrics(), {{"phi_maxx", 1.0, LimitKind::Max}}), std::invalid_argument);
}

TEST(Limits, TheStatusIsNoLimitsPassFailOrFailedRun) {
  EXPECT_EQ(assess(metrics(), {}).status, Status::NoLimits);
  EXPECT_EQ(assess(metrics(), {{"phi_max", 0.2, LimitKind::Max}}).status, Status::Pass);
  EXPECT_EQ(assess(metrics(), {{"phi_max", 0.2, LimitKind::Max}, {"F_h_max", 600.0, LimitKind::Max}}).status,
            Status::Fail);
  EXPECT_EQ(assess(metrics(), {{"phi_max", 0.2, LimitKind::Max}}, "out of battery").status, Status::FailedRun);
  EXPECT_EQ(status_name(Status::FailedRun), "failed_run");
  EXPECT_EQ(status_name(Status::NoLimits), "no_limits");
}

TEST(Junit, OneFailurePerFailedLimitWithValueLimitAndUnit) {
  const auto a =
      assess(metrics(), {{"phi_max", 5.0 * M_PI / 180.0, LimitKind::Max}, {"F_h_max", 1000.0, LimitKind::Max}});
  const std::string xml = junit_xml({{"heavy", "heavy.toml", a, 1.5}});
  EXPECT_EQ(xml.rfind("<?xml version=\"1.0\" encoding=\"UTF-8\"?>", 0), 0u);
  EXPECT_EQ(count(xml, "<testsuite "), 1u);
  EXPECT_EQ(count(xml, "<testcase "), 3u);  // simulation + two limits
  EXPECT_EQ(count(xml, "<failure "), 1u);
  EXPECT_NE(xml.find("phi_max = 5.73 deg, limit 5 deg (max)"), std::string::npos) << xml;
  EXPECT_NE(xml.find("name=\"F_h_max &lt;= 1000 N\""), std::string::npos) << xml;
  EXPECT_NE(xml.find("failures=\"1\" errors=\"0\""), std::string::npos) << xml;
}

TEST(Junit, AFailedRunIsAnErrorAndItsLimitsAreSkipped) {
  const auto a = assess(metrics(), {{"phi_max", 1.0, LimitKind::Max}}, "out of battery at shot 2 of 4 & <more>");
  const std::string xml = junit_xml({{"weak", "", a, 0.2}});
  EXPECT_EQ(count(xml, "<error "), 1u);
  EXPECT_EQ(count(xml, "<failure "), 0u);
  EXPECT_EQ(count(xml, "<skipped "), 1u);
  EXPECT_NE(xml.find("out of battery at shot 2 of 4 &amp; &lt;more&gt;"), std::string::npos) << xml;
  EXPECT_EQ(xml.find("<more>"), std::string::npos);
}
