#include "drag_path.hpp"

#include <cmath>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace stance::load {
namespace {

TEST(DragPath, StartsAtTheHandAndStaysOnTheCircle) {
  DragPath path;
  path.start = {-0.21, 0.83, 0.05};
  EXPECT_EQ(path.position(0), path.start);
  for (std::uint64_t k = 0; k < 240; ++k) {
    const Vec3 p = path.position(k);
    // Distance from the centre (start + radius forward) in the sagittal plane is the radius.
    const double dy = p[1] - path.start[1], dz = p[2] - (path.start[2] + path.radius);
    EXPECT_NEAR(std::hypot(dy, dz), path.radius, 1e-12);
    EXPECT_NEAR(p[0], path.start[0], 1e-6);  // the tag: nanometres
    EXPECT_GE(p[2], path.start[2] - 1e-12);  // never behind the start
  }
  // One revolution per period.
  const Vec3 back = path.position(static_cast<std::uint64_t>(path.rate * path.period));
  EXPECT_NEAR(back[1], path.start[1], 1e-12);
  EXPECT_NEAR(back[2], path.start[2], 1e-12);
}

TEST(DragPath, IndexOfInvertsPositionThroughJson) {
  DragPath path;
  path.start = {-0.2134567891234, 0.8312345, 0.0456};
  path.rate = 120;
  for (std::uint64_t k : {0ull, 1ull, 2ull, 119ull, 120ull, 121ull, 5000ull, 123456ull}) {
    // As the server would echo it: parsed from and written to JSON text.
    const auto echoed = nlohmann::json::parse(nlohmann::json(path.position(k)).dump());
    const Vec3 p{echoed[0].get<double>(), echoed[1].get<double>(), echoed[2].get<double>()};
    ASSERT_EQ(path.index_of(p), k);
  }
  // Positions that are not exactly a move's.
  Vec3 off = path.position(10);
  off[1] += 1e-12;
  EXPECT_EQ(path.index_of(off), std::nullopt);
  EXPECT_EQ(path.index_of({path.start[0] - 1e-6, path.start[1], path.start[2]}), std::nullopt);
}

}  // namespace
}  // namespace stance::load
