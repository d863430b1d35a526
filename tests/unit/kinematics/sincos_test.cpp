#include "kinematics/sincos.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

namespace stance {
namespace {

TEST(SinCos, MatchesLibmToTwoUlpOverJointRanges) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> angle(-8.0 * M_PI, 8.0 * M_PI);
  double worst = 0.0;
  for (int i = 0; i < 200000; ++i) {
    const double x = i < 1000 ? (i - 500) * M_PI / 8.0 : angle(rng);  // octant edges too
    double s, c;
    sin_cos(x, s, c);
    worst = std::max({worst, std::abs(s - std::sin(x)), std::abs(c - std::cos(x))});
  }
  EXPECT_LE(worst, 4.5e-16);
}

TEST(SinCos, ExactAtZeroAndPassesNonFiniteThrough) {
  double s, c;
  sin_cos(0.0, s, c);
  EXPECT_EQ(s, 0.0);
  EXPECT_EQ(c, 1.0);
  sin_cos(std::numeric_limits<double>::quiet_NaN(), s, c);
  EXPECT_TRUE(std::isnan(s) && std::isnan(c));
  sin_cos(1e7, s, c);
  EXPECT_EQ(s, std::sin(1e7));
}

}  // namespace
}  // namespace stance
