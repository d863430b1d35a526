#pragma once
/// The scene clock as plain data with pure transition functions (each takes a Clock and returns
/// the next one; a bad argument throws FieldError and the caller keeps its clock unchanged).
///
/// Two modes. Frozen: time stands still at t and the figure is posed interactively (each
/// manipulation is one posture solve, outside the timeline); advance() does nothing, seek and
/// step only choose the point from which time will run. Running: the posture shown is the
/// timeline's at t (playback.hpp), and t moves by rate * wall time while playing, wrapping inside
/// the loop range when looping, else stopping (playing = false) at 0 or at the timeline's end.

namespace stance {

enum class ClockMode { kFrozen, kRunning };

struct Clock {
  ClockMode mode = ClockMode::kFrozen;  ///< frozen (interactive posing) or running (timeline)
  double t = 0.0;                       ///< s, >= 0: the current time
  double rate = 1.0;                    ///< timeline seconds per wall second, [-16, 16]
  bool playing = false;                 ///< running mode: t advances with wall time
  bool loop = false;                    ///< wrap t inside [loop_begin, loop_end)
  double loop_begin = 0.0;              ///< s, >= 0
  double loop_end = 0.0;                ///< s, > loop_begin when loop
};

/// Frozen at the current t, not playing.
Clock freeze(Clock clock);
/// Running from time t, playing. FieldError("t") for a negative or non-finite t.
Clock run_from(Clock clock, double t);
/// Playing (a frozen clock starts running from its current t).
Clock play(Clock clock);
/// Not playing; t and mode kept.
Clock pause(Clock clock);
/// t = the given time (mode and playing kept). FieldError("t") when negative or not finite.
Clock seek(Clock clock, double t);
/// FieldError("rate") when not finite or outside [-16, 16]; 0 holds t while playing.
Clock set_rate(Clock clock, double rate);
/// Loop on over [begin, end) or off. FieldError("loop_begin" | "loop_end") for a bad range
/// (begin < 0, end <= begin, not finite) when turning it on.
Clock set_loop(Clock clock, bool loop, double begin, double end);
/// Running and playing: t += rate * wall_dt, then wrapped into the loop range (forward past
/// loop_end or backward before loop_begin), or, without a loop, clamped to [0, duration] and
/// stopped there. Otherwise unchanged. FieldError("wall_dt") when negative or not finite.
Clock advance(Clock clock, double wall_dt, double duration);
/// One explicit step by dt (s, either sign, e.g. one frame) in either mode, whether playing or
/// not, wrapped or clamped as advance does (without stopping). FieldError("dt") when not finite.
Clock step(Clock clock, double dt, double duration);

}  // namespace stance
