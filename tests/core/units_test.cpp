// π and the angle conversions: ilgm/core/units.hpp. The conversions are pinned to the exact
// expressions the code used before they were collected there (results are bit-identical).
#include "ilgm/core/units.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace ilgm {
namespace {

TEST(Units, PiIsTheNearestDouble) {
  EXPECT_EQ(kPi, M_PI);
  EXPECT_EQ(kTwoPi, 6.283185307179586476925286766559);
  EXPECT_EQ(kPi, std::acos(-1.0));
}

TEST(Units, EachConversionKeepsItsArithmetic) {
  // The two forms differ in the last bit for some angles; both must stay what they were.
  int differ = 0;
  for (double d = -360.0; d <= 360.0; d += 0.25) {
    volatile double x = d;  // no constant folding into another form
    EXPECT_EQ(deg_to_rad(x), x * (3.14159265358979323846 / 180.0)) << d;
    EXPECT_EQ(rad_to_deg(x), x * (180.0 / 3.14159265358979323846)) << d;
    EXPECT_EQ(deg_to_rad_muldiv(x), x * 3.14159265358979323846 / 180.0) << d;
    EXPECT_EQ(rad_to_deg_muldiv(x), x * 180.0 / 3.14159265358979323846) << d;
    differ += deg_to_rad(x) != deg_to_rad_muldiv(x);
  }
  EXPECT_GT(differ, 0) << "the two forms are not interchangeable";
  EXPECT_EQ(rad_to_deg(kPi), 180.0);
  EXPECT_EQ(deg_to_rad(180.0), kPi);
}

}  // namespace
}  // namespace ilgm
