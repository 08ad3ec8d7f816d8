// model::cos_sin, the small-angle cos/sin pair every model function uses.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "model/dynamics.h"

namespace {

using recoil::model::cos_sin;

TEST(CosSin, AgreesWithTheLibraryToTwoUlpInsideTheSmallAngleRange) {
  const double eps = std::numeric_limits<double>::epsilon();
  for (int i = -5000; i <= 5000; ++i) {
    const double phi = 0.5 * i / 5000.0;
    const auto r = cos_sin(phi);
    EXPECT_LE(std::abs(r.c - std::cos(phi)), 2 * eps * std::abs(std::cos(phi))) << phi;
    EXPECT_LE(std::abs(r.s - std::sin(phi)), 2 * eps * std::abs(std::sin(phi)) + 1e-300) << phi;
  }
}

TEST(CosSin, IsTheLibraryFunctionOutsideTheSmallAngleRange) {
  for (double phi : {0.5000001, -0.75, 1.0, 3.0, -10.0, 1e6}) {
    EXPECT_EQ(cos_sin(phi).c, std::cos(phi));
    EXPECT_EQ(cos_sin(phi).s, std::sin(phi));
  }
  EXPECT_TRUE(std::isnan(cos_sin(std::nan("")).c));
}

TEST(CosSin, SatisfiesThePythagoreanIdentityAndIsOddEven) {
  for (double phi : {1e-9, 0.01, 0.1, 0.3, 0.4999}) {
    const auto a = cos_sin(phi), b = cos_sin(-phi);
    EXPECT_NEAR(a.c * a.c + a.s * a.s, 1.0, 4e-16);
    EXPECT_EQ(a.c, b.c);
    EXPECT_EQ(a.s, -b.s);
  }
}

}  // namespace
