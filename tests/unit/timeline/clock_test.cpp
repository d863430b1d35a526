// The clock's transitions: frozen vs running, play/pause, seek, rate, loop, step.
#include "timeline/clock.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "common/check.hpp"

namespace stance {
namespace {

TEST(Clock, FrozenTimeStandsStill) {
  Clock c = seek(Clock{}, 2.0);
  EXPECT_EQ(c.mode, ClockMode::kFrozen);
  c = advance(c, 0.5, 10.0);
  EXPECT_EQ(c.t, 2.0);
  // A step chooses the point from which time will run, and keeps the clock frozen.
  c = step(c, 0.25, 10.0);
  EXPECT_EQ(c.t, 2.25);
  EXPECT_EQ(c.mode, ClockMode::kFrozen);
}

TEST(Clock, RunningFromAPointAdvancesByRateTimesWallTime) {
  Clock c = run_from(Clock{}, 1.0);
  EXPECT_EQ(c.mode, ClockMode::kRunning);
  EXPECT_TRUE(c.playing);
  c = advance(c, 0.5, 10.0);
  EXPECT_DOUBLE_EQ(c.t, 1.5);
  c = set_rate(c, 2.0);
  c = advance(c, 0.5, 10.0);
  EXPECT_DOUBLE_EQ(c.t, 2.5);
  c = pause(c);
  c = advance(c, 1.0, 10.0);
  EXPECT_DOUBLE_EQ(c.t, 2.5);
  c = play(c);
  c = set_rate(c, -1.0);
  c = advance(c, 0.5, 10.0);
  EXPECT_DOUBLE_EQ(c.t, 2.0);
  c = freeze(c);
  EXPECT_FALSE(c.playing);
  EXPECT_EQ(c.mode, ClockMode::kFrozen);
  c = play(c);  // a frozen clock starts running from where it stood
  EXPECT_EQ(c.mode, ClockMode::kRunning);
  EXPECT_DOUBLE_EQ(c.t, 2.0);
}

TEST(Clock, WithoutLoopPlaybackStopsAtTheEnds) {
  Clock c = run_from(Clock{}, 9.5);
  c = advance(c, 1.0, 10.0);
  EXPECT_EQ(c.t, 10.0);
  EXPECT_FALSE(c.playing);
  c = play(set_rate(seek(c, 0.25), -1.0));
  c = advance(c, 1.0, 10.0);
  EXPECT_EQ(c.t, 0.0);
  EXPECT_FALSE(c.playing);
}

TEST(Clock, LoopWrapsInsideItsRangeBothWays) {
  Clock c = set_loop(run_from(Clock{}, 1.5), true, 1.0, 2.0);
  c = advance(c, 0.75, 10.0);
  EXPECT_NEAR(c.t, 1.25, 1e-12);
  EXPECT_TRUE(c.playing);
  c = advance(c, 3.5, 10.0);  // many laps at once
  EXPECT_NEAR(c.t, 1.75, 1e-12);
  c = set_rate(c, -1.0);
  c = advance(c, 1.0, 10.0);
  EXPECT_NEAR(c.t, 1.75, 1e-12);
  c = step(c, -0.8, 10.0);
  EXPECT_NEAR(c.t, 1.95, 1e-12);
  c = set_loop(c, false, 0, 0);
  EXPECT_FALSE(c.loop);
}

TEST(Clock, BadArgumentsThrowAndTheClockIsUnchanged) {
  const Clock c = run_from(Clock{}, 1.0);
  auto expect_field = [](auto f, const std::string& field) {
    try {
      f();
      ADD_FAILURE() << "accepted";
    } catch (const FieldError& e) {
      EXPECT_EQ(e.field(), field);
    }
  };
  expect_field([&] { seek(c, -1.0); }, "t");
  expect_field([&] { seek(c, NAN); }, "t");
  expect_field([&] { run_from(c, INFINITY); }, "t");
  expect_field([&] { set_rate(c, 17.0); }, "rate");
  expect_field([&] { set_rate(c, NAN); }, "rate");
  expect_field([&] { set_loop(c, true, 2.0, 2.0); }, "loop_end");
  expect_field([&] { set_loop(c, true, -1.0, 2.0); }, "loop_begin");
  expect_field([&] { advance(c, -0.1, 10.0); }, "wall_dt");
  expect_field([&] { step(c, NAN, 10.0); }, "dt");
  EXPECT_EQ(c.t, 1.0);
}

}  // namespace
}  // namespace stance
