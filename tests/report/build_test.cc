// The report's building blocks (report/build.h): a channel's panel and series by name.
#include "report/build.h"

#include <gtest/gtest.h>

#include "common/error.h"

namespace recoil::report {
namespace {

TEST(ReportBuild, AChannelPanelTakesTheChannelsDimension) {
  EXPECT_EQ(channel_panel("climb", "phi", 0.0, 0.1).y.dim, units::Dim::Angle);
  EXPECT_EQ(channel_panel("travel", "x_r", 0.0, 0.1).y.dim, units::Dim::Length);
  EXPECT_EQ(channel_panel("breech", "P_s", 0.0, 0.1).y.dim, units::Dim::Force);
}

TEST(ReportBuild, AnUnknownChannelIsAnErrorNamingTheKnownOnes) {
  try {
    channel_panel("nothing", "no_such_channel", 0.0, 0.1);
    FAIL() << "an unknown channel must not draw another one";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("no_such_channel"), std::string::npos) << what;
    EXPECT_NE(what.find("phi"), std::string::npos) << what;
  }
  const sim::Result empty;
  EXPECT_THROW(channel_series(model::Params{}, empty, "no_such_channel", 0.0, 0.1, "x"), InputError);
}

}  // namespace
}  // namespace recoil::report
