#include "timeline/clock.hpp"

#include <algorithm>
#include <cmath>

#include "common/check.hpp"

namespace stance {
namespace {

void check_time(double t, const char* field) {
  if (!std::isfinite(t) || t < 0.0) throw FieldError(field, "must be a finite time >= 0 s");
}

// Moves t by dt: wrapped inside the loop range when looping, else clamped to [0, duration];
// `stopped` says whether the clamp was reached.
double moved(const Clock& c, double dt, double duration, bool& stopped) {
  stopped = false;
  double t = c.t + dt;
  if (c.loop) {
    const double length = c.loop_end - c.loop_begin;
    if (t >= c.loop_end || (dt < 0.0 && t < c.loop_begin)) {
      t = c.loop_begin + std::fmod(std::fmod(t - c.loop_begin, length) + length, length);
    }
    return std::max(0.0, t);
  }
  const double end = std::max(0.0, duration);
  if (t >= end && dt > 0.0) {
    stopped = true;
    return end;
  }
  if (t <= 0.0 && dt < 0.0) {
    stopped = true;
    return 0.0;
  }
  return std::clamp(t, 0.0, std::max(end, c.t));
}

}  // namespace

Clock freeze(Clock c) {
  c.mode = ClockMode::kFrozen;
  c.playing = false;
  return c;
}

Clock run_from(Clock c, double t) {
  check_time(t, "t");
  c.mode = ClockMode::kRunning;
  c.t = t;
  c.playing = true;
  return c;
}

Clock play(Clock c) {
  c.mode = ClockMode::kRunning;
  c.playing = true;
  return c;
}

Clock pause(Clock c) {
  c.playing = false;
  return c;
}

Clock seek(Clock c, double t) {
  check_time(t, "t");
  c.t = t;
  return c;
}

Clock set_rate(Clock c, double rate) {
  if (!std::isfinite(rate) || rate < -16.0 || rate > 16.0) {
    throw FieldError("rate", "must be between -16 and 16");
  }
  c.rate = rate;
  return c;
}

Clock set_loop(Clock c, bool loop, double begin, double end) {
  if (loop) {
    check_time(begin, "loop_begin");
    if (!std::isfinite(end) || !(end > begin)) throw FieldError("loop_end", "must be after begin");
    c.loop_begin = begin;
    c.loop_end = end;
  }
  c.loop = loop;
  return c;
}

Clock advance(Clock c, double wall_dt, double duration) {
  if (!std::isfinite(wall_dt) || wall_dt < 0.0) {
    throw FieldError("wall_dt", "must be a finite duration >= 0 s");
  }
  if (c.mode != ClockMode::kRunning || !c.playing) return c;
  bool stopped = false;
  c.t = moved(c, c.rate * wall_dt, duration, stopped);
  if (stopped) c.playing = false;
  return c;
}

Clock step(Clock c, double dt, double duration) {
  if (!std::isfinite(dt)) throw FieldError("dt", "not a finite number");
  bool stopped = false;
  c.t = moved(c, dt, duration, stopped);
  return c;
}

}  // namespace stance
